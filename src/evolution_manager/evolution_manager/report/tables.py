"""Report tables: one row per run, per-method counts, and the CSV / Markdown writers."""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path
from typing import Any

from evolution_manager.report.discovery import RunData


def beats(test: dict[str, str], ibug: dict[str, Any], metrics: int) -> bool:
    """2 metrics: more successes and a lower mean traj/A*; 3 metrics: a lower median too."""
    better = float(test["success_rate"]) > float(ibug["success_rate"]) and float(
        test["traj_astar_mean"]
    ) < float(ibug["traj_astar_mean"])
    if metrics == 3:
        better = better and float(test["traj_astar_median"]) < float(ibug["traj_astar_median"])
    return better


def write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def run_rows(runs: list[RunData], ibug: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    header = [
        "experiment",
        "method",
        "seed",
        "generations",
        "best_fitness",
        "tested",
        "best_success_%",
        "best_traj_mean",
        "best_traj_median",
        "2_metric_winners",
        "3_metric_winners",
        "solved",
    ]
    rows = []
    for run in runs:
        best = float(run.column("best").max()) if run.generations else float("nan")
        solved_gen = next((int(r["generation"]) for r in run.generations if r.get("solved") == "1"), None)
        top = max(
            run.tests, key=lambda t: (float(t["success_rate"]), -float(t["traj_astar_mean"])), default=None
        )
        rows.append(
            [
                run.config.experiment,
                run.config.method,
                run.config.seed,
                len(run.generations),
                best,
                len(run.tests),
                100 * float(top["success_rate"]) if top else "",
                float(top["traj_astar_mean"]) if top else "",
                float(top["traj_astar_median"]) if top else "",
                sum(beats(t, ibug, 2) for t in run.tests),
                sum(beats(t, ibug, 3) for t in run.tests),
                "-" if run.config.experiment == "bearing" else (f"gen {solved_gen}" if solved_gen else "no"),
            ]
        )
    return header, rows


def summary_rows(runs: list[RunData], ibug: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    header = [
        "experiment",
        "method",
        "runs",
        "runs with a 2-metric winner",
        "runs with a 3-metric winner",
        "solved runs",
    ]
    groups: dict[tuple[str, str], list[RunData]] = defaultdict(list)
    for run in runs:
        groups[run.key].append(run)
    rows = []
    for (experiment, method), group in sorted(groups.items()):
        bearing = experiment == "bearing"
        rows.append(
            [
                experiment,
                method,
                len(group),
                sum(any(beats(t, ibug, 2) for t in r.tests) for r in group) if bearing else "-",
                sum(any(beats(t, ibug, 3) for t in r.tests) for r in group) if bearing else "-",
                "-" if bearing else sum(any(g.get("solved") == "1" for g in r.generations) for r in group),
            ]
        )
    return header, rows
