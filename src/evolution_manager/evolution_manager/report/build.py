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

from pathlib import Path

from evolution_manager.report.discovery import find_runs, load_ibug
from evolution_manager.report.figures import fitness_figure, max_so_far_figure, render_best, scatter_figures
from evolution_manager.report.tables import markdown_table, run_rows, summary_rows, write_csv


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
            write_csv(out / "test_genomes.csv", ["method", "seed", *test_columns], rows)
            written.append(out / "test_genomes.csv")
    header, rows = run_rows(runs, ibug)
    write_csv(out / "runs.csv", header, rows)
    (out / "runs.md").write_text(markdown_table(header, rows))
    s_header, s_rows = summary_rows(runs, ibug)
    ibug_line = (
        f"I-Bug 2 reference ({ibug['label']}): success {100 * ibug['success_rate']:.1f} %, "
        f"traj/A* mean {ibug['traj_astar_mean']:.4f}, median {ibug['traj_astar_median']:.4f}\n\n"
    )
    (out / "summary.md").write_text("# neatnav report\n\n" + ibug_line + markdown_table(s_header, s_rows))
    written += [out / "runs.csv", out / "runs.md", out / "summary.md"]
    written += render_best(runs, out, test_envs=test_envs, n_envs=render_envs)
    return written
