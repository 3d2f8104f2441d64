"""The bug-algorithm zoo beside evolved controllers: one table and one scatter plot (issue 21).

Inputs are result directories in the shared experiment format (footbot_sim.experiment_io): a
`neatnav bugs --out DIR` directory contributes `DIR/noise_free/<algorithm>/` for each algorithm, and any
other directory with a summary.json (a genome's `neatnav evaluate` slice, `neatnav ibug --out`) one row.
Every figure is the NEAT-GRU paper's convention: success over all mazes, traj/A* = (path + 1 m) / A*
(failures included), mean and median. The bugs run among the I-Bug build's walls, the genomes among each
maze's own, as in the rest of the report.

    rows = comparison_rows(bugs_dir=Path("runs/bugs209"), others=[Path("runs/eval/g1"), ...])
    write_comparison(rows, Path("out/bug_zoo"))   # bug_zoo.csv, bug_zoo.md, bug_zoo.png

`neatnav bugs --compare DIR ...` writes them beside a bug run; not yet wired into
`report.build.build_report` (a hook there would pass its controllers' directories).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from evolution_manager.report.discovery import load_ibug
from evolution_manager.report.files import naming

COLUMNS = ("label", "kind", "n", "success_rate", "traj_astar_mean", "traj_astar_median", "source")
BUG_ORDER = ("wf", "com", "com1", "bug2", "alg1", "alg2", "ibug2")
BUG_LABELS = {"wf": "WF", "com": "Com", "com1": "Com1", "bug2": "Bug2", "alg1": "Alg1", "alg2": "Alg2"}


def _summary_row(directory: Path, label: str | None = None, kind: str | None = None) -> dict[str, Any]:
    """A result directory's row; by default labelled with the directory's name, of kind "bug" when it ran
    with the bug bridge's unclamped wheels (`neatnav ibug`: params.max_wheel_cm_s null), else "evolved"."""
    # The same summary.json checks as the I-Bug row of the report (discovery.load_ibug), plus the count.
    data = load_ibug(directory)
    if not isinstance(data.get("n"), int):
        raise ValueError(f"{directory / 'summary.json'}: field 'n' is missing or not an integer")
    params = data.get("params")
    unclamped = isinstance(params, dict) and "max_wheel_cm_s" in params and params["max_wheel_cm_s"] is None
    label = label or directory.name
    kind = kind or ("bug" if unclamped else "evolved")
    return {"label": label, "kind": kind, "source": str(directory), **{k: data[k] for k in COLUMNS[2:6]}}


def comparison_rows(bugs_dir: Path | None = None, others: Sequence[Path] = ()) -> list[dict[str, Any]]:
    """The bug algorithms of `bugs_dir` (study order), then one row per directory of `others`."""
    rows = []
    if bugs_dir is not None:
        free = Path(bugs_dir) / "noise_free"
        if not free.is_dir():
            raise FileNotFoundError(
                f"bug zoo report: {free} not found (give a `neatnav bugs --out` directory)"
            )
        present = {p.name for p in free.iterdir() if p.is_dir()}
        for name in [n for n in BUG_ORDER if n in present] + sorted(present - set(BUG_ORDER)):
            kind = "ibug" if name == "ibug2" else "bug"
            rows.append(
                _summary_row(free / name, "I-Bug 2" if name == "ibug2" else BUG_LABELS.get(name, name), kind)
            )
    rows += [_summary_row(Path(directory)) for directory in others]
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The table: success %, traj/A* mean and median ((path + 1 m) / A*, failures included)."""
    lines = [
        "| controller | kind | mazes | success % | traj/A* mean | traj/A* median |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['label']} | {r['kind']} | {r['n']} | {100 * r['success_rate']:.1f} "
            f"| {r['traj_astar_mean']:.3f} | {r['traj_astar_median']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def scatter(rows: Sequence[dict[str, Any]], png: Path) -> Path:
    """Success % against traj/A* mean (left) and median (right), one point per controller."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2), dpi=110)
    FigureCanvasAgg(fig)
    markers = {"bug": ("o", "#1f77b4"), "ibug": ("s", "#8c564b"), "evolved": ("^", "#d62728")}
    for j, key in enumerate(("traj_astar_mean", "traj_astar_median")):
        ax = fig.add_subplot(1, 2, j + 1)
        for r in rows:
            marker, colour = markers.get(r["kind"], ("x", "#333333"))
            ax.scatter(r[key], 100 * r["success_rate"], marker=marker, color=colour, s=30)
            ax.annotate(
                r["label"],
                (r[key], 100 * r["success_rate"]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
        ax.set_xlabel(f"traj/A* {key.rsplit('_', 1)[1]} ((path + 1 m) / A*)")
        ax.set_ylabel("success %")
        ax.grid(alpha=0.3)
    fig.suptitle("bug algorithms (circles), I-Bug 2 (square), evolved genomes (triangles)", fontsize=9)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    with naming(png):
        fig.savefig(png)
    return png


def write_comparison(rows: Sequence[dict[str, Any]], out_dir: Path, *, render: bool = True) -> list[Path]:
    """bug_zoo.csv, bug_zoo.md and (with `render`) bug_zoo.png in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with naming(out / "bug_zoo.csv"), (out / "bug_zoo.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows({k: r[k] for k in COLUMNS} for r in rows)
    with naming(out / "bug_zoo.md"):
        (out / "bug_zoo.md").write_text(markdown(rows))
    files = [out / "bug_zoo.csv", out / "bug_zoo.md"]
    return files + [scatter(rows, out / "bug_zoo.png")] if render else files
