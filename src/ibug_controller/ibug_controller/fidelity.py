"""How close an I-Bug run on the 209 kim environments is to the paper's (ibug-facts §0, §6, §8).

Used by benchmarks/ibug_kim209.py and the slow fidelity test; pure numpy, no simulation.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

PAPER_SUCCESS_RATE = 195 / 209
PAPER_TRAJ_ASTAR_MEAN = 2.4174
PAPER_TRAJ_ASTAR_MEDIAN = 1.69
# 1-based kim environment numbers where the original I-Bug 2 timed out (facts §8).
ORIGINAL_FAILURES = frozenset({1, 12, 47, 81, 91, 103, 110, 115, 119, 129, 167, 185, 189, 192})


def env_number(name: str) -> int:
    """'rand_env_17' -> 17."""
    match = re.search(r"(\d+)$", name)
    if match is None:
        raise ValueError(f"environment name {name!r}: no trailing environment number")
    return int(match.group(1))


def read_ratios(path: str | Path) -> np.ndarray:
    """The original per-environment ratios (line N = environment N)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such ratios file")
    values = []
    for line_no, line in enumerate(path.read_text().splitlines(), start=1):
        if line.strip():
            try:
                values.append(float(line))
            except ValueError:
                raise ValueError(f"{path}: line {line_no}: not a number: {line.strip()!r}") from None
    return np.array(values)


def compare(rows: Sequence[dict[str, Any]], original_ratios: np.ndarray | None = None) -> dict[str, Any]:
    """Agreement of per-environment results (per_env rows of kim environments) with the original."""
    numbers = np.array([env_number(r["env"]) for r in rows])
    success = np.array([bool(r["success"]) for r in rows])
    ratios = np.array([float(r["ratio"]) for r in rows])
    original_success = np.array([n not in ORIGINAL_FAILURES for n in numbers])
    agree = success == original_success
    out: dict[str, Any] = {
        "n": int(len(rows)),
        "success_rate": float(success.mean()),
        "traj_astar_mean": float(ratios.mean()),
        "traj_astar_median": float(np.median(ratios)),
        "success_agreement": float(agree.mean()),
        "failed_here_only": sorted(int(n) for n in numbers[~success & original_success]),
        "failed_original_only": sorted(int(n) for n in numbers[success & ~original_success]),
        "failed_both": sorted(int(n) for n in numbers[~success & ~original_success]),
    }
    out["success_delta_points"] = 100 * (out["success_rate"] - PAPER_SUCCESS_RATE)
    out["mean_rel_error"] = out["traj_astar_mean"] / PAPER_TRAJ_ASTAR_MEAN - 1
    out["median_rel_error"] = out["traj_astar_median"] / PAPER_TRAJ_ASTAR_MEDIAN - 1
    if original_ratios is not None:
        theirs = np.asarray(original_ratios)[numbers - 1]
        rel = ratios / theirs - 1
        both = success & original_success
        out["ratio_rel_diff_median_abs"] = float(np.median(np.abs(rel)))
        out["ratio_within_10pct"] = float(np.mean(np.abs(rel) <= 0.10))
        both_ok = float(np.mean(np.abs(rel[both]) <= 0.10)) if both.any() else 0.0
        out["ratio_within_10pct_both_succeeded"] = both_ok
        out["ratio_spearman"] = _spearman(ratios, theirs)
        out["original_mean_same_envs"] = float(theirs.mean())
        out["original_median_same_envs"] = float(np.median(theirs))
    return out


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    return float(np.corrcoef(ra, rb)[0, 1]) if len(a) > 1 else float("nan")


def format_report(c: dict[str, Any]) -> str:
    """The `compare` figures as an aligned plain-text report, each next to the paper's value."""
    lines = [
        f"environments          {c['n']}",
        f"success               {100 * c['success_rate']:.1f} %  (paper {100 * PAPER_SUCCESS_RATE:.1f} %, "
        f"{c['success_delta_points']:+.1f} points)",
        f"traj/A* mean          {c['traj_astar_mean']:.4f}  (paper {PAPER_TRAJ_ASTAR_MEAN}, "
        f"{100 * c['mean_rel_error']:+.1f} %)",
        f"traj/A* median        {c['traj_astar_median']:.4f}  (paper {PAPER_TRAJ_ASTAR_MEDIAN}, "
        f"{100 * c['median_rel_error']:+.1f} %)",
        f"success agreement     {100 * c['success_agreement']:.1f} % of environments",
        f"failed here only      {c['failed_here_only']}",
        f"failed original only  {c['failed_original_only']}",
        f"failed both           {c['failed_both']}",
    ]
    if "ratio_spearman" in c:
        lines += [
            f"per-env ratio         median |rel diff| {100 * c['ratio_rel_diff_median_abs']:.1f} %, "
            f"within 10 %: {100 * c['ratio_within_10pct']:.1f} % of envs "
            f"({100 * c['ratio_within_10pct_both_succeeded']:.1f} % where both succeeded), "
            f"Spearman {c['ratio_spearman']:.3f}",
        ]
    return "\n".join(lines)
