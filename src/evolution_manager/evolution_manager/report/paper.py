"""The paper's claims beside this report's: the size banner and the "paper vs this report" table.

The paper (../shared/seeds, section "Results") ran 20 runs per method × 1000 generations in the bearing
experiment and 10 × 5000 in the no-bearing one, and claims:
- bearing, runs with at least one tested genome beating I-Bug on success and traj/A* mean (2-metric):
  NEAT 3/20, NEAT-GRU 10/20; on the median too (3-metric): NEAT 0/20, NEAT-GRU 2/20 (its table);
- no-bearing, runs that solved the task (all 5 headings in one generation): NEAT 0/10, NEAT-GRU 10/10;
- G89, a NEAT-GRU 3-metric winner: 196/209 mazes, traj/A* mean 1.9024, median 1.5459; G8, the 2-metric
  winner with the most successes: 203/209, mean 2.3499, median 2.0212;
- I-Bug 2 on the 209 test mazes: 93.3 % (195/209), traj/A* mean 2.4174, median 1.69.

`size_banner(runs)` says how large this report's campaigns are beside the paper's; `paper_table(...)` puts
each claim beside this report's number, both with Wilson 95 % intervals, and `what_runs_can_show(...)` is
the sentence on what that many runs can and cannot show (the widest interval, the smallest Fisher p the
run counts allow).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from evolution_manager.report.discovery import RunData, test_key
from evolution_manager.report.stats import fisher_exact, wilson_interval
from evolution_manager.report.tables import Table, beats

# experiment -> (runs per method, generations per run) of the paper
PAPER_SIZE = {"bearing": (20, 1000), "no-bearing": (10, 5000)}
PAPER_TEST_MAZES = 209


@dataclass(frozen=True)
class Count:
    """A claim counted over runs (or mazes): k of n."""

    k: int
    n: int


@dataclass(frozen=True)
class Genome:
    """A genome's figures on the test mazes: successes of mazes, traj/A* mean and median."""

    name: str
    successes: int
    mazes: int
    mean: float
    median: float


# (experiment, method, metrics) -> runs with a winner; metrics 2 or 3; "solved" for no-bearing
PAPER_WINNER_RUNS = {
    ("neat", 2): Count(3, 20),
    ("neat", 3): Count(0, 20),
    ("neat-gru", 2): Count(10, 20),
    ("neat-gru", 3): Count(2, 20),
}
PAPER_SOLVED_RUNS = {"neat": Count(0, 10), "neat-gru": Count(10, 10)}
PAPER_G89 = Genome("G89", 196, 209, 1.9024, 1.5459)  # NEAT-GRU, a 3-metric winner
PAPER_G8 = Genome("G8", 203, 209, 2.3499, 2.0212)  # NEAT-GRU, the 2-metric winner with most successes
PAPER_IBUG_SUCCESSES = Count(195, 209)  # 93.3 %


def interval_text(k: int, n: int) -> str:
    """'3/20 = 15 % [5.2, 36]': the count, its percentage and the Wilson 95 % interval in %."""
    if n == 0:
        return "no runs"
    low, high = wilson_interval(k, n)
    return f"{k}/{n} = {100 * k / n:.3g} % [{100 * low:.3g}, {100 * high:.3g}]"


def _size(runs: Sequence[RunData]) -> tuple[str, int, int]:
    """'3 runs per method × 20 generations' of one experiment's runs, the most runs per method and the
    most generations planned."""
    per_method: dict[str, int] = {}
    for run in runs:
        per_method[run.config.method] = per_method.get(run.config.method, 0) + 1
    counts = sorted(set(per_method.values()))
    planned = sorted({run.config.planned_generations for run in runs})
    n_runs = (
        f"{counts[0]} run{'s' if counts[0] != 1 else ''} per method"
        if len(counts) == 1
        else ", ".join(f"{m} {c} runs" for m, c in sorted(per_method.items()))
    )
    generations = f"{planned[0]}" if len(planned) == 1 else f"{planned[0]}–{planned[-1]}"
    return f"{n_runs} × {generations} generations", max(counts), max(planned)


def size_banner(runs: Sequence[RunData]) -> str:
    """The report's size beside the paper's, per experiment, and whether it is a reduced run."""
    parts, reduced = [], False
    for experiment in sorted({r.config.experiment for r in runs}):
        text, n_runs, generations = _size([r for r in runs if r.config.experiment == experiment])
        if experiment in PAPER_SIZE:
            paper_runs, paper_generations = PAPER_SIZE[experiment]
            reduced = reduced or n_runs < paper_runs or generations < paper_generations
            text += f" (the paper: {paper_runs} × {paper_generations})"
        parts.append(f"{experiment} {text}")
    head = "Size of this report: " + "; ".join(parts) + "."
    if reduced:
        head += (
            " This is a reduced run, smaller than the paper's: its counts and medians are not findings, and "
            "the 'paper vs this report' table below says what so few runs can show."
        )
    return head


def _winner_count(group: Sequence[RunData], reference: dict[str, Any], metrics: int) -> Count:
    return Count(sum(any(beats(t, reference, metrics) for t in r.tests) for r in group), len(group))


def _solved_count(group: Sequence[RunData]) -> Count:
    solved = sum(any(g.get("solved") == "1" for g in r.generations) for r in group)
    return Count(solved, len(group))


def _genome_text(successes: int, mazes: int, mean: float, median: float) -> str:
    return f"{interval_text(successes, mazes)}, traj/A* mean {mean:.4f}, median {median:.4f}"


def _tested_genome(run: RunData, test: dict[str, str]) -> str:
    n = int(float(test.get("n_envs") or 0))
    k = int(float(test.get("finishes") or 0))
    if n <= 0:  # older tables without counts: the rate alone
        text = f"{100 * float(test['success_rate']):.3g} %"
        text += f", traj/A* mean {float(test['traj_astar_mean']):.4f}"
        text += f", median {float(test['traj_astar_median']):.4f}"
    else:
        text = _genome_text(k, n, float(test["traj_astar_mean"]), float(test["traj_astar_median"]))
    return f"{run.name}/{test.get('label', '?')}: {text}"


def _best_winner(group: Sequence[RunData], reference: dict[str, Any], metrics: int, order: str) -> str:
    """This report's counterpart of G89 (metrics 3, the lowest mean) or G8 (metrics 2, most successes)."""
    tested = [(r, t) for r in group for t in r.tests]
    if not tested:
        return "no tested genome"
    winners = [(r, t) for r, t in tested if beats(t, reference, metrics)]
    if winners:
        if order == "mean":
            run, test = min(winners, key=lambda rt: float(rt[1]["traj_astar_mean"]))
        else:
            run, test = max(winners, key=lambda rt: test_key(rt[1]))
        return _tested_genome(run, test)
    run, test = max(tested, key=lambda rt: test_key(rt[1]))
    return f"none of {len(tested)} tested genomes; the best tested: {_tested_genome(run, test)}"


def paper_table(
    groups: dict[str, dict[str, list[RunData]]],
    reference: dict[str, Any] | None,
    ibug: Count | None,
) -> Table:
    """Every claim of the paper beside this report's number.

    `groups`: {experiment: {method: complete runs}}; `reference`: the I-Bug the bearing winners are
    counted against (None without a bearing experiment); `ibug`: its successes on the report's test mazes
    when I-Bug was run here.
    """
    header = ["claim", "method", "the paper", "this report", "this report's size"]
    rows: list[list[Any]] = []
    bearing = groups.get("bearing", {})
    no_bearing = groups.get("no-bearing", {})
    for metrics, what in ((2, "success and traj/A* mean"), (3, "success, traj/A* mean and median")):
        for method in ("neat", "neat-gru"):
            paper = PAPER_WINNER_RUNS[(method, metrics)]
            group = bearing.get(method, [])
            here = _winner_count(group, reference, metrics) if group and reference else None
            rows.append(
                [
                    f"bearing: runs with a {metrics}-metric winner "
                    f"(a tested genome beating I-Bug 2 on {what})",
                    method,
                    interval_text(paper.k, paper.n),
                    interval_text(here.k, here.n) if here else "not run",
                    _size(group)[0] if group else "",
                ]
            )
    for method in ("neat", "neat-gru"):
        paper = PAPER_SOLVED_RUNS[method]
        group = no_bearing.get(method, [])
        here = _solved_count(group) if group else None
        rows.append(
            [
                "no-bearing: runs that solved the task (all 5 headings reached in one generation)",
                method,
                interval_text(paper.k, paper.n),
                interval_text(here.k, here.n) if here else "not run",
                _size(group)[0] if group else "",
            ]
        )
    for paper_genome, metrics, order, what in (
        (PAPER_G89, 3, "mean", "the 3-metric winner with the lowest traj/A* mean"),
        (PAPER_G8, 2, "success", "the 2-metric winner with the most successes"),
    ):
        group = bearing.get("neat-gru", [])
        rows.append(
            [
                f"bearing: a {paper_genome.name}-like genome ({what})",
                "neat-gru",
                f"{paper_genome.name}: "
                + _genome_text(
                    paper_genome.successes, paper_genome.mazes, paper_genome.mean, paper_genome.median
                ),
                _best_winner(group, reference, metrics, order) if group and reference else "not run",
                _size(group)[0] if group else "",
            ]
        )
    if ibug is not None:
        rows.append(
            [
                "I-Bug 2 on the test mazes (the reference of every winner)",
                "",
                interval_text(PAPER_IBUG_SUCCESSES.k, PAPER_IBUG_SUCCESSES.n) + " (ARGoS)",
                interval_text(ibug.k, ibug.n) + " (neatnav)",
                f"{ibug.n} test mazes",
            ]
        )
    note = (
        "Counts with their percentage and Wilson score 95 % interval [low, high] in %. A winner is counted "
        "against I-Bug 2 on the same mazes: the paper's on the 209 mazes in ARGoS, this report's against "
        f"{reference['label'] if reference else 'no I-Bug (no bearing runs)'}. " + what_runs_can_show(groups)
    )
    return Table("paper_vs_report", "The paper vs this report", header, rows, note)


def smallest_fisher_p(n1: int, n2: int) -> float:
    """The smallest two-sided Fisher p that two groups of n1 and n2 runs can give (all against none)."""
    if n1 == 0 or n2 == 0:
        return 1.0
    return fisher_exact([[n1, 0], [0, n2]])


def what_runs_can_show(groups: dict[str, dict[str, list[RunData]]]) -> str:
    """One or two sentences on what this many runs can and cannot show, per experiment."""
    sentences = []
    for experiment, by_method in sorted(groups.items()):
        sizes = [len(g) for g in by_method.values() if g]
        if not sizes:
            continue
        n = min(sizes)
        high = wilson_interval(0, n)[1]
        width = max(wilson_interval(k, n)[1] - wilson_interval(k, n)[0] for k in range(n + 1))
        paper_runs, paper_generations = PAPER_SIZE.get(experiment, (0, 0))
        text = (
            f"{experiment}: with {n} run{'s' if n != 1 else ''} per method a run count is known to within a "
            f"95 % interval up to {100 * width:.0f} points wide (0/{n} still allows {100 * high:.0f} %)"
        )
        if len(sizes) >= 2:
            n2 = sorted(sizes)[1]
            p = smallest_fisher_p(n, n2)
            text += (
                f", and the two methods' counts cannot differ significantly: even all {n} against none of "
                f"{n2} gives Fisher p = {p:.2g}" + (" (at least 0.05)" if p >= 0.05 else "")
            )
        if paper_runs:
            text += (
                ". It can show that the pipeline runs the paper's protocol end to end and what runs of "
                f"this size reach, not whether the paper's counts over {paper_runs} runs of "
                f"{paper_generations} generations hold"
            )
        sentences.append(text + ".")
    if "bearing" in groups:
        paper = [PAPER_WINNER_RUNS[("neat", 2)], PAPER_WINNER_RUNS[("neat-gru", 2)]]
        p = fisher_exact([[c.k, c.n - c.k] for c in paper])
        sentences.append(
            "For scale: the paper's own 2-metric counts (3/20 against 10/20) give Fisher p = "
            f"{p:.2g}{'' if p < 0.05 else ', not significant at 0.05 either'}."
        )
    return " ".join(sentences) if sentences else ""
