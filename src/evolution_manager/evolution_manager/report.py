"""Reports of runs and campaigns: the paper's figures and tables from the run directories' CSVs.

`build_report(root, out)` finds every run under `root` (a directory holding config.toml and
generations.csv) and writes into `out`:
- `fitness_<experiment>.png/.csv`: average and maximum fitness per generation, averaged over runs;
- bearing: `test_genomes.csv`, `test_vs_ibug_mean.png`, `test_vs_ibug_median.png` (tested genomes
  against I-Bug: an `neatnav ibug` summary.json when given, else the paper's 93.3 % / 2.4174 / 1.69);
- `runs.csv` / `runs.md`: one row per run with its 2-metric and 3-metric winners (bearing) or whether
  it solved the task (no-bearing), and `summary.md` with the per-method counts;
- no-bearing: `max_so_far_no-bearing.png/.csv` (maximum fitness so far, averaged over runs);
- `renders/<method>/grid.png`: trajectories of each method's best genome on a few test environments.
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.csvlog import read_rows
from evolution_manager.runconfig import RunConfig

PAPER_IBUG = {"success_rate": 0.933, "traj_astar_mean": 2.4174, "traj_astar_median": 1.69, "label": "paper"}
METHOD_COLORS = {"neat": "tab:blue", "neat-gru": "tab:orange"}


@dataclass
class RunData:
    path: Path
    config: RunConfig
    generations: list[dict[str, str]]
    tests: list[dict[str, str]] = field(default_factory=list)

    @property
    def key(self) -> tuple[str, str]:
        return self.config.experiment, self.config.method

    def column(self, name: str) -> np.ndarray:
        return np.array([float(r[name]) for r in self.generations], dtype=np.float64)


def find_runs(root: Path) -> list[RunData]:
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"report: {root} is not a directory")
    runs = []
    for config_path in sorted(root.rglob("config.toml")):
        run_dir = config_path.parent
        if "report" in run_dir.relative_to(root).parts or not (run_dir / "generations.csv").exists():
            continue
        config = RunConfig.load(config_path)
        tests_path = run_dir / "test_evals.csv"
        runs.append(
            RunData(
                run_dir,
                config,
                read_rows(run_dir / "generations.csv"),
                read_rows(tests_path) if tests_path.exists() else [],
            )
        )
    if not runs:
        raise ValueError(f"report: no run directories (config.toml + generations.csv) under {root}")
    return runs


def load_ibug(ibug_dir: Path | None) -> dict[str, Any]:
    if ibug_dir is None:
        return dict(PAPER_IBUG)
    path = Path(ibug_dir) / "summary.json"
    if not path.exists():
        raise FileNotFoundError(f"report: {path} not found (give an `neatnav ibug --out` directory)")
    data = json.loads(path.read_text())
    for key in ("success_rate", "traj_astar_mean", "traj_astar_median"):
        if not isinstance(data.get(key), int | float):
            raise ValueError(f"{path}: field {key!r} is missing or not a number")
    return {**data, "label": Path(ibug_dir).name}


def beats(test: dict[str, str], ibug: dict[str, Any], metrics: int) -> bool:
    """2 metrics: more successes and a lower mean traj/A*; 3 metrics: a lower median too."""
    better = float(test["success_rate"]) > float(ibug["success_rate"]) and float(
        test["traj_astar_mean"]
    ) < float(ibug["traj_astar_mean"])
    if metrics == 3:
        better = better and float(test["traj_astar_median"]) < float(ibug["traj_astar_median"])
    return better


# ---- aggregation over runs -------------------------------------------------------------------------------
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


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def _markdown(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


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
    _write_csv(csv_path, ["generation", "method", "avg_mean_fitness", "avg_max_fitness", "runs"], rows)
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
    _write_csv(csv_path, ["generation", "method", "avg_max_fitness_so_far"], rows)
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


# ---- tables ----------------------------------------------------------------------------------------------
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


# ---- trajectory renders ------------------------------------------------------------------------------------
def best_genome_path(group: list[RunData]) -> Path | None:
    """The method's best tested genome (most successes, then lowest mean), else the best trained one."""
    tested = [(r, t) for r in group for t in r.tests if (r.path / t["genome_file"]).exists()]
    if tested:
        run, test = max(
            tested, key=lambda rt: (float(rt[1]["success_rate"]), -float(rt[1]["traj_astar_mean"]))
        )
        return run.path / test["genome_file"]
    best = max(group, key=lambda r: float(r.column("best").max()) if r.generations else -math.inf)
    path = best.path / "genomes" / "best.json"
    return path if path.exists() else None


def render_best(runs: list[RunData], out: Path, *, test_envs: Path | None, n_envs: int) -> list[Path]:
    """Each method's best genome on the first `n_envs` test environments (no-bearing: its 5 trials)."""
    from neatgru_controller.formats import load_genome

    from evolution_manager.showcase import run_genome
    from evolution_manager.tasks import default_test_envs_dir, load_test_set, make_task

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


# ---- the whole report ------------------------------------------------------------------------------------
def build_report(
    root: Path,
    out: Path,
    *,
    ibug_dir: Path | None = None,
    test_envs: Path | None = None,
    render_envs: int = 4,
) -> list[Path]:
    runs = find_runs(root)
    ibug = load_ibug(ibug_dir)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for experiment in sorted({r.config.experiment for r in runs}):
        subset = [r for r in runs if r.config.experiment == experiment]
        written += fitness_figure(subset, experiment, out)
        if experiment == "no-bearing":
            written += max_so_far_figure(subset, out)
        elif any(r.tests for r in subset):
            written += scatter_figures(subset, ibug, out)
            test_columns = (
                "generation",
                "label",
                "success_rate",
                "traj_astar_mean",
                "traj_astar_median",
                "genome_file",
            )
            rows = [
                [r.config.method, r.config.seed, *(t[c] for c in test_columns)]
                for r in subset
                for t in r.tests
            ]
            _write_csv(out / "test_genomes.csv", ["method", "seed", *test_columns], rows)
            written.append(out / "test_genomes.csv")
    header, rows = run_rows(runs, ibug)
    _write_csv(out / "runs.csv", header, rows)
    (out / "runs.md").write_text(_markdown(header, rows))
    s_header, s_rows = summary_rows(runs, ibug)
    ibug_line = (
        f"I-Bug 2 reference ({ibug['label']}): success {100 * ibug['success_rate']:.1f} %, "
        f"traj/A* mean {ibug['traj_astar_mean']:.4f}, median {ibug['traj_astar_median']:.4f}\n\n"
    )
    (out / "summary.md").write_text("# neatnav report\n\n" + ibug_line + _markdown(s_header, s_rows))
    written += [out / "runs.csv", out / "runs.md", out / "summary.md"]
    written += render_best(runs, out, test_envs=test_envs, n_envs=render_envs)
    return written
