"""The files of `neatnav bugs` from a `BugRuns`: per-maze CSV, summary JSON, a markdown table, figures and
the noise-free result set of each algorithm in the shared experiment format (footbot_sim.experiment_io).

    per_maze.csv        one row per robot (algorithm, noise, level, env, both ratios, ...)
    summary.json        per (algorithm, noise, level): success and ratio statistics in both conventions;
                        noise free: the study's figures beside ours; per sweep: logistic fits
    summary.md          the noise-free table and one success table per sweep
    success_vs_noise.png, ratio_boxplot.png, ratio_<kind>.png
    noise_free/<algorithm>/   summary.json, per_env.csv, trajectories/, grid.png (as `neatnav ibug` writes)
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ibug_controller.bugs import study
from ibug_controller.bugs.policy import ALGORITHMS, label
from ibug_controller.bugs.runner import NOISE_FREE, BugRuns

CSV_COLUMNS = (
    "algorithm",
    "noise",
    "level",
    "env",
    "success",
    "steps",
    "path_m",
    "astar_m",
    "ratio_study",
    "ratio_paper",
    "collided",
    "final_distance_m",
)


def _stats(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {"mean": math.nan, "median": math.nan, "q1": math.nan, "q3": math.nan}
    q1, median, q3 = np.percentile(values, [25, 50, 75])
    return {"mean": float(values.mean()), "median": float(median), "q1": float(q1), "q3": float(q3)}


def group(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str, float], list[dict[str, Any]]]:
    """Rows by (algorithm, noise, level), in first-seen order."""
    groups: dict[tuple[str, str, float], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["algorithm"], row["noise"], row["level"]), []).append(row)
    return groups


def summarize(runs: BugRuns) -> dict[str, Any]:
    """The summary.json content."""
    entries = []
    for (algorithm, noise, level), rows in group(runs.rows).items():
        success = np.array([r["success"] for r in rows], dtype=bool)
        entry: dict[str, Any] = {
            "algorithm": algorithm,
            "noise": noise,
            "level": level,
            "n": len(rows),
            "n_success": int(success.sum()),
            "success_rate": float(success.mean()),
            "n_collided": int(sum(r["collided"] for r in rows)),
            "ratio_study": _stats(np.array([r["ratio_study"] for r in rows])),
            "ratio_paper": _stats(np.array([r["ratio_paper"] for r in rows])),
            "ratio_study_success_only": _stats(np.array([r["ratio_study"] for r in rows if r["success"]])),
        }
        if noise == NOISE_FREE:
            entry.update(
                study.against_study(algorithm, entry["success_rate"], entry["ratio_study"]["median"])
            )
        entries.append(entry)
    fits = []
    for sweep in runs.sweeps:
        for algorithm in dict.fromkeys(r["algorithm"] for r in runs.rows if r["noise"] == sweep.kind):
            rows = _sweep_rows(runs.rows, algorithm, sweep.kind, sweep.levels)
            intercept, slope = study.logistic_fit([r["level"] for r in rows], [r["success"] for r in rows])
            curve = [
                {
                    "level": level,
                    "success_rate": float(np.mean([r["success"] for r in rows if r["level"] == level])),
                }
                for level in sorted({r["level"] for r in rows})
            ]
            fit: dict[str, Any] = {
                "algorithm": algorithm,
                "noise": sweep.kind,
                "intercept": intercept,
                "slope": slope,
                "curve": curve,
            }
            if sweep.kind == "odometry" and algorithm in study.ODOMETRY_LOGISTIC:
                fit["study_intercept"], fit["study_slope"] = study.ODOMETRY_LOGISTIC[algorithm]
            fits.append(fit)
    return {
        "n_envs": len({r["env"] for r in runs.rows}),
        "algorithms": list(dict.fromkeys(r["algorithm"] for r in runs.rows)),
        "wall_s": runs.wall_s,
        "robot_steps": runs.robot_steps,
        "episode_params": {
            "success_radius_m": runs.params.success_radius_m,
            "time_limit_ticks": runs.params.time_limit_ticks,
            "max_wheel_cm_s": runs.params.max_wheel_cm_s,
            "physics": runs.params.physics,
        },
        "bug_params": {
            "wall_distance_m": runs.bug_params.wall_distance_m,
            "follower_distance_m": runs.bug_params.follower.distance_m,
            "follower_corner_cap_m": runs.bug_params.follower.corner_cap_m,
            "after_reset": None
            if runs.bug_params.after_reset is None
            else [runs.bug_params.after_reset.distance_m, runs.bug_params.after_reset.corner_cap_m],
            "variants": list(runs.bug_params.variants),
        },
        "conventions": {
            "ratio_study": "path to the first arrival within the success radius / A* (McGuire et al.)",
            "ratio_paper": "(path + 1 m) / A* (the NEAT-GRU paper)",
            "astar": "the original C++ A* (or the lengths given); the study's own A* ran on a padded grid",
        },
        "noise_skipped": runs.skipped,
        "results": entries,
        "logistic_fits": fits,
    }


def _sweep_rows(
    rows: Sequence[dict[str, Any]], algorithm: str, kind: str, levels: Sequence[float]
) -> list[dict[str, Any]]:
    """A sweep's rows of one algorithm, with its noise-free runs as level 0 unless the sweep has a 0."""
    free = (
        []
        if 0.0 in levels
        else [{**r, "level": 0.0} for r in rows if r["algorithm"] == algorithm and r["noise"] == NOISE_FREE]
    )
    return free + [r for r in rows if r["algorithm"] == algorithm and r["noise"] == kind]


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _nan_to_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nan_to_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _cell(value: Any, column: str) -> str | int:
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float):
        return f"{value:g}" if column == "level" else f"{value:.6f}"
    return value


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """per_maze.csv: CSV_COLUMNS, flags as 0/1, the level as given, other floats to 6 decimals."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS)
        writer.writerows([_cell(r[column], column) for column in CSV_COLUMNS] for r in rows)


def _fmt(value: Any, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def markdown(summary: dict[str, Any]) -> str:
    """summary.md: the noise-free table beside the study's, then success per level of each sweep."""
    lines = [
        f"# Bug algorithms on {summary['n_envs']} mazes",
        "",
        "Ratios over all runs, failures included; study = path to the first arrival within 1 m / A*, "
        "paper = (path + 1 m) / A* (A*: the original C++ A*).",
        "",
        "| algorithm | success % | study % | Δ points | median (study conv.) | study median | Δ % "
        "| mean (study conv.) | median (paper conv.) | mean (paper conv.) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in summary["results"]:
        if e["noise"] != NOISE_FREE:
            continue
        rel = e.get("median_relative_delta")
        cells = [
            label(e["algorithm"]),
            f"{100 * e['success_rate']:.1f}",
            _fmt(e.get("study_success_percent"), ".1f"),
            _fmt(e.get("success_delta_points"), "+.1f"),
            f"{e['ratio_study']['median']:.2f}",
            _fmt(e.get("study_median_ratio"), ".2f"),
            _fmt(None if rel is None else 100 * rel, "+.0f"),
            f"{e['ratio_study']['mean']:.2f}",
            f"{e['ratio_paper']['median']:.2f}",
            f"{e['ratio_paper']['mean']:.2f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    for kind in dict.fromkeys(f["noise"] for f in summary["logistic_fits"]):
        fits = [f for f in summary["logistic_fits"] if f["noise"] == kind]
        levels = sorted({point["level"] for f in fits for point in f["curve"]})
        lines += [
            "",
            f"## Success % under {kind} noise (level 0 = the noise-free run)",
            "",
            "| algorithm | "
            + " | ".join(f"{level:g}" for level in levels)
            + " | logistic (a, b) | study (a, b) |",
            "|---|" + "---|" * (len(levels) + 2),
        ]
        for fit in fits:
            by_level = {point["level"]: point["success_rate"] for point in fit["curve"]}
            cells = [_fmt(100 * by_level[lv], ".1f") if lv in by_level else "-" for lv in levels]
            published = (
                f"{fit['study_intercept']:.3f}, {fit['study_slope']:.3f}" if "study_slope" in fit else "-"
            )
            lines.append(
                f"| {label(fit['algorithm'])} | "
                + " | ".join(cells)
                + f" | {_fmt(fit['intercept'], '.3f')}, {_fmt(fit['slope'], '.3f')} | {published} |"
            )
        skipped = summary["noise_skipped"].get(kind)
        if skipped:
            lines.append(f"\nNot reached by {kind} noise: {', '.join(label(a) for a in skipped)}.")
    return "\n".join(lines) + "\n"


def write_outputs(
    out_dir: str | Path,
    runs: BugRuns,
    *,
    render: bool = True,
    write_trajectories: bool = True,
) -> dict[str, Any]:
    """Write every file of the module docstring into out_dir; returns the summary."""
    from footbot_sim.experiment_io import write_experiment_files

    from ibug_controller.bugs import figures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(runs)
    (out / "summary.json").write_text(json.dumps(_nan_to_none(summary), indent=2, allow_nan=False) + "\n")
    write_csv(out / "per_maze.csv", runs.rows)
    (out / "summary.md").write_text(markdown(summary))
    for algorithm, rows in _noise_free_by_algorithm(runs.rows).items():
        outcomes = [
            {
                "success": r["success"],
                "steps": r["steps"],
                "path_m": r["path_m"],
                "astar_m": r["astar_m"],
                "ratio": r["ratio_paper"],
                "collided": r["collided"],
            }
            for r in rows
        ]
        write_experiment_files(
            out / "noise_free" / algorithm,
            runs.envs,
            outcomes,
            None if runs.trajectories is None else runs.trajectories.get(algorithm),
            label=algorithm,
            params=runs.params,
            write_trajectories=write_trajectories,
            render=render,
            grid_title=f"{label(algorithm)} (noise free), traj/A* = (path + 1 m)/A*",
        )
    if render:
        figures.draw_all(out, summary, runs.rows)
    return summary


def _noise_free_by_algorithm(rows: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    by: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        if r["noise"] == NOISE_FREE and r["algorithm"] in ALGORITHMS:  # the zoo's (a --genome ran elsewhere)
            by.setdefault(r["algorithm"], []).append(r)
    return by
