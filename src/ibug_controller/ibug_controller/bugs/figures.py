"""The figures of `neatnav bugs`, after the study's (matplotlib, Agg canvas, imported only when drawing).

- `success_vs_noise.png`: success % against each swept noise, one line per algorithm, with its logistic fit;
- `ratio_boxplot.png`: noise-free path/A* boxes per algorithm in both conventions, the study's medians marked;
- `ratio_<kind>.png`: path/A* (study convention) boxes per algorithm and level of one sweep.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ibug_controller.bugs import study
from ibug_controller.bugs.policy import label
from ibug_controller.bugs.runner import NOISE_FREE

COLOURS = {
    "wf": "#7f7f7f",
    "com": "#1f77b4",
    "com1": "#ff7f0e",
    "bug2": "#2ca02c",
    "alg1": "#d62728",
    "alg2": "#9467bd",
    "ibug2": "#8c564b",
}
OTHER_COLOURS = ("#e377c2", "#bcbd22", "#17becf", "#000000", "#aec7e8", "#ffbb78")


def colour_of(name: str) -> str:
    """An algorithm's colour; another controller's from OTHER_COLOURS by a stable hash of its name."""
    return COLOURS.get(name) or OTHER_COLOURS[sum(name.encode()) % len(OTHER_COLOURS)]


UNITS = {"odometry": "odometry σ (m per tick)", "distance": "goal-distance σ (m)", "fn": "p_FN", "fp": "p_FP"}


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def draw_all(out: Path, summary: dict[str, Any], rows: Sequence[dict[str, Any]]) -> None:
    """Every figure of the module docstring into out."""
    kinds = list(dict.fromkeys(f["noise"] for f in summary["logistic_fits"]))
    if kinds:
        success_vs_noise(out / "success_vs_noise.png", summary, kinds)
        for kind in kinds:
            ratio_by_level(out / f"ratio_{kind}.png", rows, kind)
    ratio_boxplot(out / "ratio_boxplot.png", rows)


def success_vs_noise(path: Path, summary: dict[str, Any], kinds: Sequence[str]) -> None:
    """Success % against the level of each noise kind, with the logistic fits (dashed)."""
    fig = _figure(4.2 * len(kinds), 3.6)
    for j, kind in enumerate(kinds):
        ax = fig.add_subplot(1, len(kinds), j + 1)
        for fit in (f for f in summary["logistic_fits"] if f["noise"] == kind):
            xs = [point["level"] for point in fit["curve"]]
            ys = [100 * point["success_rate"] for point in fit["curve"]]
            colour = colour_of(fit["algorithm"])
            ax.plot(xs, ys, "o-", color=colour, label=label(fit["algorithm"]), lw=1.5, ms=4)
            if fit["slope"] is not None and np.isfinite(fit["slope"]):
                grid = np.linspace(min(xs), max(xs), 50)
                ax.plot(
                    grid,
                    100 / (1 + np.exp(-(fit["intercept"] + fit["slope"] * grid))),
                    "--",
                    color=colour,
                    lw=0.8,
                )
        ax.set_xlabel(UNITS.get(kind, kind))
        ax.set_ylabel("success %")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
        ax.set_title(f"{kind} noise (dashed: logistic fit)", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)


def ratio_boxplot(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Noise-free path/A* per algorithm, study and paper conventions; red bars = the study's medians."""
    free = [r for r in rows if r["noise"] == NOISE_FREE]
    algorithms = list(dict.fromkeys(r["algorithm"] for r in free))
    fig = _figure(max(7.0, 0.8 * len(algorithms) * 2), 4.0)
    for j, (key, title) in enumerate(
        (
            ("ratio_study", "path to first arrival / A* (the study's)"),
            ("ratio_paper", "(path + 1 m) / A* (NEAT-GRU paper's)"),
        )
    ):
        ax = fig.add_subplot(1, 2, j + 1)
        data = [[r[key] for r in free if r["algorithm"] == a] for a in algorithms]
        ax.boxplot(data, showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(algorithms) + 1), [label(a) for a in algorithms], fontsize=8)
        if key == "ratio_study":
            for k, a in enumerate(algorithms):
                if a in study.MEDIAN_RATIO:
                    ax.plot([k + 0.7, k + 1.3], [study.MEDIAN_RATIO[a]] * 2, color="#d62728", lw=2)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("ratio (failures included)")
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle("noise free; red: the study's medians", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)


def ratio_by_level(path: Path, rows: Sequence[dict[str, Any]], kind: str) -> None:
    """Boxes of path/A* (study convention) per algorithm, one per level of the `kind` sweep."""
    sel = [r for r in rows if r["noise"] == kind]
    algorithms = list(dict.fromkeys(r["algorithm"] for r in sel))
    levels = sorted(dict.fromkeys(r["level"] for r in sel))
    fig = _figure(max(6.0, 0.45 * len(algorithms) * len(levels) + 1.5), 4.0)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / max(len(levels), 1)
    for k, a in enumerate(algorithms):
        for j, level in enumerate(levels):
            data = [r["ratio_study"] for r in sel if r["algorithm"] == a and r["level"] == level]
            if not data:
                continue
            box = ax.boxplot(
                [data],
                positions=[k + 1 - 0.4 + width * (j + 0.5)],
                widths=width * 0.9,
                patch_artist=True,
                showfliers=False,
            )
            shade = 0.25 + 0.75 * (j + 1) / len(levels)
            for patch in box["boxes"]:
                patch.set_facecolor(colour_of(a))
                patch.set_alpha(shade)
    ax.set_xticks(range(1, len(algorithms) + 1), [label(a) for a in algorithms], fontsize=8)
    ax.set_ylabel("path / A* (study convention)")
    ax.set_title(
        f"{kind} noise, levels {', '.join(f'{lv:g}' for lv in levels)} (lighter = lower)", fontsize=9
    )
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path)
