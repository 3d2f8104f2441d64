"""Report figures (PNG, each with a title, axis labels with units and a legend) and their CSV data.

Every function returns the files it wrote. `note` (when not empty) is added under the title: the report
passes the list of incomplete runs a figure includes, so no figure hides half-finished data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.report.controllers import Controller
from evolution_manager.report.discovery import RunData
from evolution_manager.report.files import naming
from evolution_manager.report.series import band, by_method, quartiles
from evolution_manager.report.tables import beats, write_csv

METHOD_COLORS = {"neat": "tab:blue", "neat-gru": "tab:orange"}
METHOD_MARKERS = {"neat": "o", "neat-gru": "^"}
MARKER_NAMES = {"o": "circles", "^": "triangles", "s": "squares"}


def method_legend(methods: Sequence[str]) -> str:
    """'neat blue circles, neat-gru orange triangles': how the scatter plots draw each method."""
    return ", ".join(
        f"{m} {METHOD_COLORS.get(m, 'tab:gray').removeprefix('tab:')} "
        f"{MARKER_NAMES[METHOD_MARKERS.get(m, 's')]}"
        for m in methods
    )


def fitness_units(experiment: str) -> str:
    """The fitness axis label of an experiment (`Experiment.fitness_units`)."""
    from evolution_manager.experiment.registry import get_experiment

    return get_experiment(experiment).fitness_units


def trials_per_generation(experiment: str) -> str:
    """What a generation's trials are: fresh mazes (bearing) or the same arena (no-bearing)."""
    from evolution_manager.experiment.registry import get_experiment

    spec = get_experiment(experiment)
    if spec.test_set:
        return f"{spec.trials_description}, new every generation"
    return f"{spec.trials_description}, the same every generation"


RATIO_LABEL = "trajectory length / A* length (ratio, 1 = A*)"


def _runs(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


def _figure(width: float = 7.0, height: float = 4.5, ncols: int = 1) -> Any:
    from footbot_sim.render import new_figure

    figure = new_figure(1, ncols, panel_in=1.0)
    figure.set_size_inches(width, height)
    return figure


def integer_generations(ax: Any) -> None:
    """Generation axes show whole generations only."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def _save(figure: Any, path: Path, title: str, note: str) -> Path:
    figure.suptitle(title + (f"\n{note}" if note else ""), fontsize=11 if not note else 10)
    with naming(path):
        figure.savefig(path, dpi=100)
    return path


def _band_plot(
    ax: Any,
    runs: list[RunData],
    column: str,
    *,
    cumulative_max: bool = False,
    style: str = "-",
    suffix: str = "",
) -> list[list[Any]]:
    rows = []
    for method, group in by_method(runs).items():
        b = band(group, column, cumulative_max=cumulative_max)
        if b.generation.size == 0:
            continue
        color = METHOD_COLORS.get(method, "tab:gray")
        ax.plot(
            b.generation,
            b.median,
            style,
            color=color,
            lw=1.5,
            label=f"{method}{suffix}: median of {_runs(len(group))}",
        )
        ax.fill_between(
            b.generation,
            b.q25,
            b.q75,
            color=color,
            alpha=0.2,
            lw=0,
            label=f"{method}{suffix}: interquartile range",
        )
        rows += b.rows(method)
    return rows


def fitness_figure(runs: list[RunData], experiment: str, out: Path, note: str = "") -> list[Path]:
    """Generation best and population mean fitness: median and interquartile band over runs."""
    figure = _figure(11, 4.5)
    left, right = figure.subplots(1, 2)
    best_rows = _band_plot(left, runs, "best")
    mean_rows = _band_plot(right, runs, "mean")
    for ax, what in ((left, "best genome of the generation"), (right, "population mean")):
        ax.set_xlabel("generation")
        integer_generations(ax)
        ax.set_ylabel(fitness_units(experiment))
        ax.set_title(what, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    png = _save(
        figure,
        out / f"fitness_{experiment}.png",
        f"{experiment}: training fitness per generation ({trials_per_generation(experiment)})",
        note,
    )
    csv_path = out / f"fitness_{experiment}.csv"
    header = ["generation", "method", "runs", "median", "q25", "q75"]
    write_csv(
        csv_path,
        ["statistic", *header],
        [["best", *r] for r in best_rows] + [["mean", *r] for r in mean_rows],
    )
    return [png, csv_path]


def species_figure(runs: list[RunData], experiment: str, out: Path, note: str = "") -> list[Path]:
    """Species per generation: median and interquartile band over runs."""
    figure = _figure()
    ax = figure.subplots()
    rows = _band_plot(ax, runs, "species")
    ax.set_xlabel("generation")
    integer_generations(ax)
    ax.set_ylabel("species (count)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    png = _save(
        figure, out / f"species_{experiment}.png", f"{experiment}: number of species per generation", note
    )
    csv_path = out / f"species_{experiment}.csv"
    write_csv(csv_path, ["generation", "method", "runs", "median", "q25", "q75"], rows)
    return [png, csv_path]


def max_so_far_figure(runs: list[RunData], out: Path, note: str, experiment: str) -> list[Path]:
    """An experiment without a test set (no-bearing): each run's maximum fitness so far (one line per
    run), solved runs marked."""
    figure = _figure()
    ax = figure.subplots()
    rows = []
    labelled: set[str] = set()
    for run in runs:
        if not run.generations:
            continue
        method = run.config.method
        so_far = np.maximum.accumulate(run.column("best"))
        generations = np.arange(1, so_far.size + 1)
        color = METHOD_COLORS.get(method, "tab:gray")
        label = (
            f"{method} ({_runs(sum(r.config.method == method for r in runs))})"
            if method not in labelled
            else None
        )
        labelled.add(method)
        ax.plot(generations, so_far, color=color, lw=1.0, alpha=0.8, label=label)
        solved = [int(g["generation"]) for g in run.generations if g.get("solved") == "1"]
        if solved:
            ax.plot(solved[0], so_far[solved[0] - 1], marker="*", ms=11, color=color, mec="k", ls="")
        rows += [[run.name, method, int(g), float(v)] for g, v in zip(generations, so_far, strict=True)]
    from evolution_manager.experiment.registry import get_experiment

    n = get_experiment(experiment).trials_per_generation
    solved_label = f"first generation solved ({n}/{n} trials)"
    ax.plot([], [], marker="*", ms=11, color="white", mec="k", ls="", label=solved_label)
    ax.set_xlabel("generation")
    integer_generations(ax)
    ax.set_ylabel(fitness_units(experiment).replace("fitness", "maximum fitness so far"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    png = _save(
        figure, out / f"max_so_far_{experiment}.png", f"{experiment}: maximum fitness so far, per run", note
    )
    csv_path = out / f"max_so_far_{experiment}.csv"
    write_csv(csv_path, ["run", "method", "generation", "max_fitness_so_far"], rows)
    return [png, csv_path]


def test_success_figure(
    success: dict[int, dict[str, float]],
    methods: dict[str, list[str]],
    ibug: Controller | dict[str, Any],
    out: Path,
    note: str = "",
) -> list[Path]:
    """Test success per test generation: median and interquartile band over runs, I-Bug as a line.

    `success`: {generation: {run name: best success 0..1}}; `methods`: {method: [run names]}.
    """
    figure = _figure()
    ax = figure.subplots()
    rows = []
    for method, names in methods.items():
        gens, med, lo, hi = [], [], [], []
        for generation, per_run in success.items():
            values = [100 * per_run[n] for n in names if n in per_run]
            if values:
                q25, median, q75 = quartiles(values)
                gens.append(generation)
                med.append(median)
                lo.append(q25)
                hi.append(q75)
                rows.append([generation, method, len(values), median, q25, q75])
        if not gens:
            continue
        color = METHOD_COLORS.get(method, "tab:gray")
        ax.plot(gens, med, "-o", ms=3, color=color, label=f"{method}: median of {_runs(len(names))}")
        ax.fill_between(gens, lo, hi, color=color, alpha=0.2, lw=0, label=f"{method}: interquartile range")
    label, rate = _ibug_rate(ibug)
    ax.axhline(100 * rate, color="black", ls="--", lw=1.0, label=f"{label}: {100 * rate:.1f} %")
    gaps = sorted({b - a for a, b in zip(list(success), list(success)[1:], strict=False)})
    ax.set_xlabel(f"generation (a test every {gaps[0]} generations)" if gaps else "generation")
    integer_generations(ax)
    ax.set_ylabel("success rate on the test mazes (%)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    png = _save(
        figure,
        out / "test_success_bearing.png",
        "bearing: test success of the best genome tested at each test generation",
        note,
    )
    csv_path = out / "test_success_bearing.csv"
    write_csv(csv_path, ["generation", "method", "runs", "median_%", "q25_%", "q75_%"], rows)
    return [png, csv_path]


def _ibug_rate(ibug: Controller | dict[str, Any]) -> tuple[str, float]:
    if isinstance(ibug, Controller):
        return ibug.label, float(ibug.success.mean())
    return str(ibug["label"]), float(ibug["success_rate"])


def winner_class(test: dict[str, str], reference: dict[str, Any]) -> int:
    """3 when a tested genome beats I-Bug on all three metrics, 2 on success and mean only, else 0."""
    return 3 if beats(test, reference, 3) else 2 if beats(test, reference, 2) else 0


@dataclass(frozen=True)
class PaperPoint:
    """A genome of the paper on the scatter plots: `measured` ones ran on this report's test mazes (the
    authors' genome files), the others are the paper's published figures (ARGoS)."""

    label: str
    success_rate: float  # 0..1
    traj_astar_mean: float
    traj_astar_median: float
    measured: bool


WINNER_EDGES = {2: "tab:green", 3: "tab:purple"}  # 2-metric / 3-metric winners: edge colour


def scatter_figures(
    tests: dict[str, list[dict[str, str]]],
    reference: dict[str, Any],
    out: Path,
    note: str = "",
    paper: Sequence[PaperPoint] = (),
) -> list[Path]:
    """The paper's scatter plots: tested genomes, success vs traj/A* mean and vs median, I-Bug's lines.

    Each method has its colour and marker; winners are drawn larger with a green (2-metric) or purple
    (3-metric) edge; the paper's genomes are black: filled when run here, open for its published figures.
    """
    paths = []
    for metric, name in (("traj_astar_mean", "mean"), ("traj_astar_median", "median")):
        figure = _figure(7.5, 5.6)
        ax = figure.subplots()
        for method, rows in tests.items():
            marker = METHOD_MARKERS.get(method, "s")
            color = METHOD_COLORS.get(method, "tab:gray")
            for cls, what in ((0, "not a winner"), (2, "2-metric winner"), (3, "3-metric winner")):
                chosen = [t for t in rows if winner_class(t, reference) == cls]
                if chosen:
                    ax.scatter(
                        [100 * float(t["success_rate"]) for t in chosen],
                        [float(t[metric]) for t in chosen],
                        s=70 if cls else 20,
                        marker=marker,
                        color=color,
                        alpha=0.95 if cls else 0.55,
                        edgecolors=WINNER_EDGES.get(cls, "none"),
                        linewidths=2.0 if cls else 0.0,
                        zorder=3 if cls else 2,
                        label=f"{method} ({marker}), {what}: {len(chosen)}",
                    )
        for measured, marker, what in ((True, "P", "run here"), (False, "D", "the paper's figures, ARGoS")):
            points = [p for p in paper if p.measured == measured]
            if not points:
                continue
            values = [getattr(p, metric) for p in points]
            ax.scatter(
                [100 * p.success_rate for p in points],
                values,
                s=60,
                marker=marker,
                facecolors="black" if measured else "none",
                edgecolors="black",
                linewidths=1.2,
                zorder=4,
                label=f"paper genomes ({what}): {', '.join(p.label for p in points)}",
            )
            for p, value in zip(points, values, strict=True):
                ax.annotate(
                    p.label,
                    (100 * p.success_rate, value),
                    xytext=(4, 3),
                    textcoords="offset points",
                    fontsize=7,
                )
        ax.axvline(
            100 * reference["success_rate"],
            color="black",
            ls=":",
            lw=1.0,
            label=f"{reference['label']}: {100 * reference['success_rate']:.1f} %, "
            f"{name} {reference[metric]:.3f}",
        )
        ax.axhline(reference[metric], color="black", ls=":", lw=1.0)
        ax.axhline(1.0, color="tab:red", ls="-", lw=0.6, alpha=0.6, label="traj/A* = 1 (the A* path)")
        ax.set_xlabel("success rate on the test mazes (%)")
        ax.set_ylabel(f"traj/A* {name} over all test mazes (ratio)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
        title = f"tested genomes against I-Bug: success vs traj/A* {name} (winners: lower right of the lines)"
        paths.append(_save(figure, out / f"test_vs_ibug_{name}.png", title, note))
    return paths


def box_figure(controllers: Sequence[Controller], out: Path) -> list[Path]:
    """traj/A* per controller over its successful episodes only."""
    figure = _figure(max(7.0, 1.3 * len(controllers) + 2), 5)
    ax = figure.subplots()
    data = [c.ratio[c.success] for c in controllers]
    positions = np.arange(1, len(controllers) + 1)
    kept = [i for i, d in enumerate(data) if d.size]
    if kept:
        ax.boxplot(
            [data[i] for i in kept],
            positions=positions[kept],
            widths=0.6,
            showfliers=True,
            medianprops={"color": "tab:red"},
            showmeans=True,
            meanprops={"marker": "D", "markerfacecolor": "white", "markeredgecolor": "k", "ms": 5},
        )
    ax.set_xticks(
        positions,
        [f"{c.label}\n{int(c.success.sum())}/{c.success.size} succeeded" for c in controllers],
        fontsize=7,
        rotation=20,
        ha="right",
    )
    ax.set_ylabel(f"{RATIO_LABEL}, successes only")
    ax.grid(alpha=0.3, axis="y")
    from matplotlib.lines import Line2D

    ax.legend(
        handles=[
            Line2D([], [], color="tab:red", label="median"),
            Line2D([], [], marker="D", ls="", markerfacecolor="white", markeredgecolor="k", label="mean"),
            Line2D(
                [], [], marker="o", ls="", markerfacecolor="none", markeredgecolor="k", label="beyond 1.5 IQR"
            ),
        ],
        fontsize=8,
        loc="upper right",
    )
    png = _save(figure, out / "traj_astar_box.png", "traj/A* per controller over its successful episodes", "")
    csv_path = out / "traj_astar_box.csv"
    rows = [[c.label, r["env"], float(r["ratio"])] for c in controllers for r in c.rows if r["success"]]
    write_csv(csv_path, ["controller", "env", "traj_astar"], rows)
    return [png, csv_path]


HEAD_TO_HEAD = {  # outcome -> (colour, legend text)
    "genome": ("tab:green", "genome wins (only it succeeds, or a shorter path)"),
    "tie": ("#d8d8d8", "same traj/A*"),
    "ibug": ("tab:red", "I-Bug wins (only it succeeds, or a shorter path)"),
    "both_fail": ("#404040", "both fail"),
}


def head_to_head_outcome(genome: dict[str, Any], ibug: dict[str, Any]) -> str:
    """Who wins one maze: "genome", "ibug", "tie" (same traj/A*) or "both_fail"."""
    g_ok, i_ok = bool(genome["success"]), bool(ibug["success"])
    if not (g_ok or i_ok):
        return "both_fail"
    if g_ok != i_ok:
        return "genome" if g_ok else "ibug"
    g, i = float(genome["ratio"]), float(ibug["ratio"])
    return "tie" if g == i else "genome" if g < i else "ibug"


def head_to_head_figure(ibug: Controller, others: Sequence[Controller], out: Path) -> list[Path]:
    """Per maze: which of each genome and I-Bug wins (a strip per genome, mazes in test-set order)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    kinds = list(HEAD_TO_HEAD)
    outcomes = [[head_to_head_outcome(g, i) for g, i in zip(c.rows, ibug.rows, strict=True)] for c in others]
    n_mazes = len(ibug.rows)
    figure = _figure(11, 1.2 + 0.55 * len(others))
    ax = figure.subplots()
    matrix = np.array([[kinds.index(o) for o in row] for row in outcomes], dtype=float)
    ax.imshow(
        matrix,
        aspect="auto",
        interpolation="nearest",
        vmin=-0.5,
        vmax=len(kinds) - 0.5,
        cmap=ListedColormap([HEAD_TO_HEAD[k][0] for k in kinds]),
        extent=(0.5, n_mazes + 0.5, len(others) - 0.5, -0.5),
    )
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    labels = []
    for c, per_maze in zip(others, outcomes, strict=True):
        labels.append(f"{c.label}\n{per_maze.count('genome')} won, {per_maze.count('ibug')} lost")
    ax.set_yticks(range(len(others)), labels, fontsize=7)
    ax.set_xlabel(f"test maze (number in test-set order, 1..{n_mazes})")
    ax.legend(
        handles=[Patch(color=HEAD_TO_HEAD[k][0], label=HEAD_TO_HEAD[k][1]) for k in kinds],
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.35 if len(others) < 3 else -0.15),
        ncols=2,
    )
    png = _save(figure, out / "head_to_head.png", f"per maze: each genome against {ibug.label}", "")
    csv_path = out / "head_to_head.csv"
    header = ["env", "ibug_success", "ibug_traj_astar"]
    for c in others:
        header += [f"{c.label}: success", f"{c.label}: traj_astar", f"{c.label}: winner"]
    rows = []
    for m, base in enumerate(ibug.rows):
        row: list[Any] = [base["env"], int(bool(base["success"])), float(base["ratio"])]
        for c, outcome in zip(others, outcomes, strict=True):
            row += [int(bool(c.rows[m]["success"])), float(c.rows[m]["ratio"]), outcome[m]]
        rows.append(row)
    write_csv(csv_path, header, rows)
    return [png, csv_path]


def network_figure(genome_path: Path, title: str, out_png: Path) -> Path:
    """The genome's network drawing (outputs labelled left / right wheel)."""
    from neatgru_controller.formats import load_genome
    from neatgru_controller.render_genome import render_genome

    render_genome(load_genome(genome_path), out_png, title=title)
    return out_png
