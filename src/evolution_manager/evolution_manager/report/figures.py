"""Report figures: fitness curves averaged over runs, tested genomes against I-Bug, trajectory renders."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.report.discovery import RunData, best_genome_path
from evolution_manager.report.tables import write_csv

METHOD_COLORS = {"neat": "tab:blue", "neat-gru": "tab:orange"}


def curves(runs: list[RunData], column: str, *, cumulative_max: bool = False) -> dict[str, np.ndarray]:
    """Per method: [generation, average over runs] of a column (runs of unequal length are aligned)."""
    by_method: dict[str, list[np.ndarray]] = defaultdict(list)
    for run in runs:
        values = run.column(column)
        by_method[run.config.method].append(np.maximum.accumulate(values) if cumulative_max else values)
    out = {}
    for method, series in sorted(by_method.items()):
        length = max(len(s) for s in series)
        padded = np.full((len(series), length), np.nan)
        for i, s in enumerate(series):
            padded[i, : len(s)] = s
        out[method] = np.nanmean(padded, axis=0)
    return out


def _plot_lines(path: Path, title: str, ylabel: str, lines: list[tuple[str, np.ndarray, str, str]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    for label, values, color, style in lines:
        ax.plot(np.arange(1, len(values) + 1), values, style, color=color, label=label, linewidth=1.4)
    ax.set_xlabel("generation")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def fitness_figure(runs: list[RunData], experiment: str, out: Path) -> list[Path]:
    mean_curves, max_curves = curves(runs, "mean"), curves(runs, "best")
    lines = []
    rows: list[list[Any]] = []
    for method in mean_curves:
        color = METHOD_COLORS.get(method, "tab:gray")
        n = sum(1 for r in runs if r.config.method == method)
        lines.append((f"{method} max (avg of {n} runs)", max_curves[method], color, "-"))
        lines.append((f"{method} mean (avg of {n} runs)", mean_curves[method], color, "--"))
        rows += [
            [g + 1, method, float(mean_curves[method][g]), float(max_curves[method][g]), n]
            for g in range(len(mean_curves[method]))
        ]
    png = out / f"fitness_{experiment}.png"
    _plot_lines(png, f"{experiment}: population fitness per generation", "fitness", lines)
    csv_path = out / f"fitness_{experiment}.csv"
    write_csv(csv_path, ["generation", "method", "avg_mean_fitness", "avg_max_fitness", "runs"], rows)
    return [png, csv_path]


def max_so_far_figure(runs: list[RunData], out: Path) -> list[Path]:
    best = curves(runs, "best", cumulative_max=True)
    lines = [
        (
            f"{m} (avg of {sum(1 for r in runs if r.config.method == m)} runs)",
            v,
            METHOD_COLORS.get(m, "tab:gray"),
            "-",
        )
        for m, v in best.items()
    ]
    png = out / "max_so_far_no-bearing.png"
    _plot_lines(png, "no-bearing: maximum fitness so far", "max fitness so far", lines)
    csv_path = out / "max_so_far_no-bearing.csv"
    rows = [[g + 1, m, float(v[g])] for m, v in best.items() for g in range(len(v))]
    write_csv(csv_path, ["generation", "method", "avg_max_fitness_so_far"], rows)
    return [png, csv_path]


def scatter_figures(runs: list[RunData], ibug: dict[str, Any], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for metric, name in (("traj_astar_mean", "mean"), ("traj_astar_median", "median")):
        fig, ax = plt.subplots(figsize=(6.5, 5), dpi=110)
        for method in sorted({r.config.method for r in runs}):
            tests = [t for r in runs if r.config.method == method for t in r.tests]
            if tests:
                ax.scatter(
                    [100 * float(t["success_rate"]) for t in tests],
                    [float(t[metric]) for t in tests],
                    s=14,
                    alpha=0.6,
                    color=METHOD_COLORS.get(method, "tab:gray"),
                    label=method,
                )
        ax.scatter(
            [100 * ibug["success_rate"]],
            [ibug[metric]],
            marker="*",
            s=220,
            color="black",
            label=f"I-Bug 2 ({ibug['label']})",
            zorder=5,
        )
        ax.axvline(100 * ibug["success_rate"], color="black", linestyle=":", linewidth=0.8)
        ax.axhline(ibug[metric], color="black", linestyle=":", linewidth=0.8)
        ax.set_xlabel("success rate on the test set (%)")
        ax.set_ylabel(f"trajectory / A* ({name})")
        ax.set_title(f"tested genomes vs I-Bug: success vs {name} (better = lower right)")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = out / f"test_vs_ibug_{name}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


# ---- trajectory renders ------------------------------------------------------------------------------------
def render_best(runs: list[RunData], out: Path, *, test_envs: Path | None, n_envs: int) -> list[Path]:
    """Each method's best genome on the first `n_envs` test environments (no-bearing: its 5 trials)."""
    from neatgru_controller.formats import load_genome

    from evolution_manager.evaluation.showcase import run_genome
    from evolution_manager.experiment.tasks import default_test_envs_dir, load_test_set, make_task

    groups: dict[tuple[str, str], list[RunData]] = defaultdict(list)
    for run in runs:
        groups[run.key].append(run)
    written = []
    for (experiment, method), group in sorted(groups.items()):
        genome_path = best_genome_path(group)
        if genome_path is None or n_envs <= 0:
            continue
        target = out / "renders" / f"{experiment}_{method}"
        label = f"{method} best ({genome_path.parent.parent.name}/{genome_path.name})"
        if experiment == "bearing":
            configured = group[0].config.test_envs
            directory = test_envs or (
                Path(configured) if configured and configured != "none" else default_test_envs_dir()
            )
            run_genome(
                load_genome(genome_path), experiment, load_test_set(directory, n_envs), target, label=label
            )
        else:
            task = make_task(experiment, group[0].config.seed)
            run_genome(
                load_genome(genome_path),
                experiment,
                task.trials(1),
                target,
                label=label,
                success_radius_m=task.success_radius_m,
                time_limit_ticks=task.time_limit_ticks,
            )
        (target / "genome.txt").write_text(f"{genome_path}\n")
        written.append(target / "grid.png")
    return written
