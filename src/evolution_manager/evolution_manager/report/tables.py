"""Report tables: winners with Fisher's test, test success with the U test, controllers, runs, solved runs.

A `Table` is written as CSV (numbers only, full precision) and shown in index.html and summary.md.
The statistics compare the first two methods found (neat and neat-gru); they use complete runs only
(the report says which runs it left out).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from evolution_manager.experiment.registry import get_experiment
from evolution_manager.report.discovery import RunData, test_key
from evolution_manager.report.files import naming
from evolution_manager.report.series import quartiles
from evolution_manager.report.stats import fisher_exact, mann_whitney_u, wilson_interval


@dataclass
class Table:
    """A report table: its CSV name, title, header, rows and a note shown under it."""

    name: str  # CSV file stem
    title: str
    header: list[str]
    rows: list[list[Any]]
    note: str = ""

    def write(self, out: Path) -> Path:
        """Write OUT/<name>.csv; returns its path."""
        path = Path(out) / f"{self.name}.csv"
        write_csv(path, self.header, self.rows)
        return path


def beats(test: dict[str, Any], ibug: dict[str, Any], metrics: int) -> bool:
    """2 metrics: more successes and a lower mean traj/A*; 3 metrics: a lower median too."""
    better = float(test["success_rate"]) > float(ibug["success_rate"]) and float(
        test["traj_astar_mean"]
    ) < float(ibug["traj_astar_mean"])
    if metrics == 3:
        better = better and float(test["traj_astar_median"]) < float(ibug["traj_astar_median"])
    return better


def write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    """A CSV file with a header row."""
    with naming(path), open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def cell(value: Any) -> str:
    """A table cell for people: 4 significant digits, '' for a missing number."""
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table (numbers to 4 significant digits)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _proportion(k: int, n: int) -> list[Any]:
    low, high = wilson_interval(k, n)
    return [k, 100 * k / n if n else math.nan, 100 * low, 100 * high]


def winners_table(groups: dict[str, list[RunData]], reference: dict[str, Any]) -> Table:
    """Runs with at least one 2-metric / 3-metric winner, per method; Fisher's test between methods."""
    header = ["method", "runs"]
    for m in ("2-metric", "3-metric"):
        header += [f"runs with a {m} winner", f"{m} %", f"{m} 95 % CI low %", f"{m} 95 % CI high %"]
    rows: list[list[Any]] = []
    counts: dict[str, tuple[int, int, int]] = {}
    for method, group in groups.items():
        n = len(group)
        k2 = sum(any(beats(t, reference, 2) for t in r.tests) for r in group)
        k3 = sum(any(beats(t, reference, 3) for t in r.tests) for r in group)
        counts[method] = (n, k2, k3)
        rows.append([method, n, *_proportion(k2, n), *_proportion(k3, n)])
    note = (
        f"A winner is a tested genome that beats {reference['label']} (success "
        f"{100 * reference['success_rate']:.1f} %, traj/A* mean {reference['traj_astar_mean']:.4f}, median "
        f"{reference['traj_astar_median']:.4f}) on success and mean (2-metric) or on all three (3-metric). "
        "95 % intervals: Wilson score."
    )
    if len(counts) >= 2:
        (m1, (n1, a2, a3)), (m2, (n2, b2, b3)) = list(counts.items())[:2]
        p2 = fisher_exact([[a2, n1 - a2], [b2, n2 - b2]])
        p3 = fisher_exact([[a3, n1 - a3], [b3, n2 - b3]])
        rows.append([f"Fisher exact test {m1} vs {m2}: two-sided p", "", p2, "", "", "", p3, "", "", ""])
        # the p-values sit in the count columns of the row above them; say so
        note += f" Last row: Fisher's exact test of {m1} against {m2} (p-value in the count column)."
    return Table("winners", "Runs with a winner against I-Bug, per method", header, rows, note)


def test_success_table(success: dict[int, dict[str, float]], methods: dict[str, list[str]]) -> Table:
    """Per test generation: each method's median [IQR] best test success over runs; U test between them."""
    names = list(methods)
    header = ["generation"]
    for m in names:
        header += [f"{m} runs", f"{m} median %", f"{m} q25 %", f"{m} q75 %"]
    compare = len(names) >= 2
    if compare:
        header += [f"U ({names[0]})", "Mann–Whitney p (two-sided)", "p method"]
    rows = []
    for generation, per_run in success.items():
        row: list[Any] = [generation]
        samples = []
        for m in names:
            values = [100 * per_run[n] for n in methods[m] if n in per_run]
            samples.append(values)
            if values:
                q25, med, q75 = quartiles(values)
                row += [len(values), med, q25, q75]
            else:
                row += [0, math.nan, math.nan, math.nan]
        if compare:
            if samples[0] and samples[1]:
                result = mann_whitney_u(samples[0], samples[1])
                row += [result.u, result.p_value, result.method]
            else:
                row += [math.nan, math.nan, ""]
        rows.append(row)
    note = (
        "Per run: the best success rate among the genomes tested at that generation (top genomes of the "
        "last 3 generations and the all-time best). Mann–Whitney U over runs; 'exact' = the permutation "
        "distribution counted exactly (ties by mid-ranks), 'normal' = normal approximation."
    )
    return Table("test_success", "Test success at each test generation, per method", header, rows, note)


def controllers_table(controllers: list[Any], description: str, paper_ibug: dict[str, Any]) -> Table:
    """Every controller on the test mazes, over all episodes and over successes only."""
    header = [
        "controller",
        "mazes",
        "successes",
        "success %",
        "traj/A* mean, all episodes (paper)",
        "traj/A* median, all episodes (paper)",
        "traj/A* mean, successes only",
        "traj/A* median, successes only",
        "source",
    ]
    rows: list[list[Any]] = []
    for c in controllers:
        s = c.summary()
        rows.append(
            [
                c.label,
                s["n"],
                s["n_success"],
                100 * s["success_rate"],
                s["traj_astar_mean"],
                s["traj_astar_median"],
                s["traj_astar_mean_success"],
                s["traj_astar_median_success"],
                c.source,
            ]
        )
    rows.append(
        [
            paper_ibug["label"],
            209,
            "",
            100 * paper_ibug["success_rate"],
            paper_ibug["traj_astar_mean"],
            paper_ibug["traj_astar_median"],
            math.nan,
            math.nan,
            "the paper (reference only, other simulator)",
        ]
    )
    note = (
        f"Every controller on the same {description} (1 m success radius, 300 s). 'All episodes' is the "
        "paper's convention: a failed episode counts with its own traj/A* (path + 1 m over A*), so a robot "
        "that barely moves scores a low mean while it never succeeds; 'successes only' leaves failures out."
    )
    return Table("controllers", "Controllers on the test mazes", header, rows, note)


def runs_table(runs: list[RunData], reference: dict[str, Any] | None) -> Table:
    """One row per run: its length, status, best fitness, best test and winners."""
    header = [
        "run",
        "experiment",
        "method",
        "seed",
        "generations",
        "planned",
        "status",
        "best fitness",
        "tested",
        "best success %",
        "its traj/A* mean",
        "its traj/A* median",
        "2-metric winners",
        "3-metric winners",
        "solved at generation",
    ]
    rows = []
    for run in runs:
        best = float(run.column("best").max()) if run.generations else math.nan
        solved = next((int(g["generation"]) for g in run.generations if g.get("solved") == "1"), None)
        top = max(run.tests, key=test_key, default=None)
        bearing = get_experiment(run.config.experiment).test_set  # winners against the reference
        rows.append(
            [
                run.name,
                run.config.experiment,
                run.config.method,
                run.config.seed,
                len(run.generations),
                run.config.planned_generations,
                run.status,
                best,
                len(run.tests),
                100 * float(top["success_rate"]) if top else math.nan,
                float(top["traj_astar_mean"]) if top else math.nan,
                float(top["traj_astar_median"]) if top else math.nan,
                sum(beats(t, reference, 2) for t in run.tests) if reference and bearing else "",
                sum(beats(t, reference, 3) for t in run.tests) if reference and bearing else "",
                "" if bearing else (solved if solved else "no"),
            ]
        )
    return Table(
        "runs", "One row per run: its length, status, best fitness, best test and winners", header, rows
    )


def solved_table(groups: dict[str, list[RunData]], experiment: str) -> Table:
    """An experiment without a test set (no-bearing): runs that solved the task (all its trials reached
    in one generation), per method."""
    n_trials = get_experiment(experiment).trials_per_generation
    header = [
        "method",
        "runs",
        "solved runs",
        "solved %",
        "95 % CI low %",
        "95 % CI high %",
        "first solved generations",
        "max fitness per run",
    ]
    rows: list[list[Any]] = []
    counts = {}
    for method, group in groups.items():
        first = [
            next((int(g["generation"]) for g in r.generations if g.get("solved") == "1"), None) for r in group
        ]
        k = sum(f is not None for f in first)
        counts[method] = (len(group), k)
        best = [f"{float(r.column('best').max()):.0f}" if r.generations else "-" for r in group]
        rows.append(
            [
                method,
                len(group),
                *_proportion(k, len(group)),
                " ".join(str(f) for f in first if f is not None) or "-",
                " ".join(best),
            ]
        )
    note = (
        f"Solved = one genome reached the goal in all {n_trials} trials of a generation. "
        "95 % intervals: Wilson score."
    )
    if len(counts) >= 2:
        (m1, (n1, k1)), (m2, (n2, k2)) = list(counts.items())[:2]
        p = fisher_exact([[k1, n1 - k1], [k2, n2 - k2]])
        rows.append([f"Fisher exact test {m1} vs {m2}: two-sided p", "", p, "", "", "", "", ""])
        note += " Last row: Fisher's exact test (p-value in the count column)."
    title = f"{experiment[:1].upper()}{experiment[1:]}: solved runs per method"
    return Table(f"solved_{experiment}", title, header, rows, note)


def gru_usage(path: Path) -> tuple[int, int, int]:
    """(GRU nodes, GRU nodes with an enabled link in and out, other hidden nodes) of a genome file."""
    from neatgru_controller.formats import load_genome
    from neatgru_controller.genome import NodeKind

    genome = load_genome(path)
    enabled = [c for c in genome.connections if c.enabled]
    into = {c.out_id for c in enabled}
    out_of = {c.in_id for c in enabled}
    grus = [n.id for n in genome.gru_nodes]
    connected = sum(1 for n in grus if n in into and n in out_of)
    hidden = sum(1 for n in genome.nodes if n.kind is NodeKind.HIDDEN)
    return len(grus), connected, hidden


def gru_table(best: dict[tuple[str, str], list[tuple[str, Path]]]) -> Table:
    """Per (experiment, method): how many best genomes hold GRU nodes, and how many GRU nodes each.

    `best`: {(experiment, method or "paper genomes"): [(name, genome file)]}, one genome per run (the one
    the report calls the run's best) or per paper genome.
    """
    header = [
        "experiment",
        "method",
        "best genomes",
        "with a GRU node",
        "with a connected GRU node",
        "GRU nodes per genome",
        "connected GRU nodes per genome",
        "other hidden nodes per genome",
        "genomes",
    ]
    rows: list[list[Any]] = []
    for (experiment, method), genomes in best.items():
        usage = [gru_usage(path) for _, path in genomes]
        rows.append(
            [
                experiment,
                method,
                len(genomes),
                sum(u[0] > 0 for u in usage),
                sum(u[1] > 0 for u in usage),
                " ".join(str(u[0]) for u in usage),
                " ".join(str(u[1]) for u in usage),
                " ".join(str(u[2]) for u in usage),
                " ".join(name for name, _ in genomes),
            ]
        )
    note = (
        "One genome per run: the one this report calls the run's best (its best tested genome, else its "
        "best by training fitness; the files of genomes/). Connected: the GRU node has an enabled link in "
        "and one out. A method whose best genomes hold no connected GRU node behaves as a plain NEAT network "
        "there: a difference between the methods then comes from their NEAT presets, not from memory."
    )
    return Table("gru_nodes", "GRU nodes in the best genomes, per method", header, rows, note)
