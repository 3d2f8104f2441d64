"""The demo (`neatnav demo --out DIR`): the main job in a few minutes on 2 cores.

1. a short NEAT-GRU bearing run (small population, few generations, short training episodes), tested on
   the first test environments (kim209 from ../shared when present, else freshly generated ones);
2. the report (evolution_manager.report) in DIR/report: the run's best genome, I-Bug 2 and, with
   ../shared, the authors' NEAT-GRU winners (labelled "paper genome") on the same test environments
   (300 s, 1 m radius), every figure and table, and demo.md with the comparison table (every row with
   its maze count; the best genome is selected on those same test mazes, which demo.md says, and it is
   the report's genomes/run_best.json).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class DemoSettings:
    """The demo's size (the `neatnav demo` options); times in s."""

    seed: int = 1
    generations: int = 50
    population: int = 100
    trials: int = 8  # training environments per generation
    time_limit_s: float = 300.0  # training episode limit
    test_envs: Path | None = None  # default kim209 from ../shared
    n_test: int = 48  # test environments used
    backend: str = "processes"


def _test_environments(settings: DemoSettings, out: Path) -> Path:
    """kim209 when available; otherwise generated environments saved as JSON into DIR/test_envs."""
    from evolution_manager.experiment.tasks import default_test_envs_dir

    if settings.test_envs is not None:
        return settings.test_envs.resolve()
    kim = default_test_envs_dir()
    if kim.is_dir():
        return kim
    from footbot_sim.environment import generate_environment, save_environment

    target = out / "test_envs"
    target.mkdir(parents=True, exist_ok=True)
    for number in range(1, settings.n_test + 1):
        save_environment(generate_environment(100_000 + number), target / f"gen_env_{number}.json")
    print(f"demo: {kim} not found; generated {settings.n_test} test envs in {target}", file=sys.stderr)
    return target


def _prepare_output(out: Path) -> None:
    """A previous demo output (marked by DEMO) is replaced; any other non-empty directory is refused."""
    import shutil

    if out.exists() and any(out.iterdir()):
        if not (out / "DEMO").exists():
            raise ValueError(f"{out}: directory is not empty and is not a demo output (choose another --out)")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "DEMO").write_text("written by `neatnav demo`; the next demo run replaces this directory\n")


def full_run_note(paper: bool) -> str:
    """What a full run reaches, in one sentence (`paper`: the paper's genomes are in the table)."""
    grew = "grew the 'paper genome' controllers above" if paper else "grew the paper's winners"
    return (
        f"A few dozen generations cannot grow a winner: the paper's runs (20 per method, 1000 generations "
        f"each) {grew}, and results/ in the repository holds our replication campaign at a reduced size "
        "(results/index.html), with the command for the full one."
    )


def selection_note(n_test: int) -> str:
    """How the demo's 'best' genome is chosen, said plainly: on the same mazes it is scored on."""
    return (
        f"'neat-gru best' is selected on the test set: of the genomes tested during the run, the one with "
        f"the most successes on these {n_test} test mazes, then scored on the same {n_test} mazes, so its "
        "row is optimistic (a fair score needs mazes it was not chosen on: `neatnav evaluate` on others). "
        "The paper's I-Bug row is its published figure on all 209 mazes (ARGoS), the other rows ran here."
    )


def best_genome_note(report: Path, run_name: str) -> str:
    """Which file of the report is the table's 'best' genome (genomes/<run>_best.json; the run's best by
    training fitness beside it when that is another genome)."""
    best = report / "genomes" / f"{run_name}_best.json"
    training = report / "genomes" / f"{run_name}_best_training.json"
    if not best.is_file():
        return "The run has no best genome file."
    text = f"That genome is {best.relative_to(report).as_posix()}"
    if training.is_file():
        text += f"; the run's best by training fitness is {training.relative_to(report).as_posix()}"
    return text + "."


DEMO_FIGURES = (  # report figures that demo.md shows (file, alt text)
    ("test_success_bearing.png", "test success per test generation"),
    ("traj_astar_box.png", "traj/A* per controller over successes"),
    ("head_to_head.png", "per maze, each genome against I-Bug"),
    ("fitness_bearing.png", "training fitness"),
)


def demo_table(controllers_csv: Path) -> str:
    """The demo's table (Markdown) from the report's controllers.csv, every row with its maze count."""
    import csv

    lines = [
        "| controller | mazes | success | traj/A* mean (all episodes) | traj/A* median (all episodes) | "
        "traj/A* mean (successes) |",
        "|---|---|---|---|---|---|",
    ]
    with open(controllers_csv, newline="", encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            values = [
                row["traj/A* mean, all episodes (paper)"],
                row["traj/A* median, all episodes (paper)"],
                row["traj/A* mean, successes only"],
            ]
            cells = [f"{float(v):.4f}" if v not in ("", "nan") else "-" for v in values]
            success = f"{float(row['success %']):.1f} %"
            lines.append(f"| {row['controller']} | {row['mazes']} | {success} | {' | '.join(cells)} |")
    return "\n".join(lines) + "\n"


def run_demo(out: Path, settings: DemoSettings) -> None:
    """Run the two steps into `out` (replacing a previous demo output there)."""
    from evolution_manager.experiment.tasks import shared_dir
    from evolution_manager.report.build import build_report
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import start_run

    started = time.perf_counter()
    _prepare_output(out)
    test_dir = _test_environments(settings, out)
    half = max(1, settings.generations // 2)
    config = RunConfig(
        experiment="bearing",
        method="neat-gru",
        seed=settings.seed,
        generations=settings.generations,
        population=settings.population,
        backend=settings.backend,
        trials=settings.trials,
        time_limit_s=settings.time_limit_s,
        checkpoint_every=max(1, half // 2),
        test_every=half,
        test_envs=str(test_dir),
        test_limit=settings.n_test,
    )
    print(
        f"demo 1/2: NEAT-GRU bearing run, population {settings.population}, "
        f"{settings.generations} generations, {settings.trials} training envs x {settings.time_limit_s:g} s",
        file=sys.stderr,
    )
    run_dir = start_run(config, out / "run")
    shared = shared_dir() / "genomes" / "bearing_neat_gru"
    paper = shared if shared.is_dir() else None
    print(
        f"demo 2/2: report: the best genome{', the paper genomes' if paper else ''} and I-Bug 2 on "
        f"{settings.n_test} test environments",
        file=sys.stderr,
    )
    intro = [
        f"The demo: one NEAT-GRU run of {settings.generations} generations (population "
        f"{settings.population}, {settings.trials} training mazes per generation), its best tested genome"
        + (", the authors' NEAT-GRU winners (labelled 'paper genome')" if paper else "")
        + f" and I-Bug 2 on the same {settings.n_test} test mazes.",
        full_run_note(paper is not None),
        selection_note(settings.n_test),
    ]
    build_report(run_dir, out / "report", test_envs=test_dir, render_envs=4, paper_genomes=paper, intro=intro)
    table = demo_table(out / "report" / "controllers.csv")
    report = out / "report"
    best = best_genome_note(report, "run")
    figures = [(name, caption) for name, caption in DEMO_FIGURES if (report / name).exists()]
    figures += [
        (p.relative_to(report).as_posix(), f"trajectories: {p.parent.name.replace('_', ' ')}")
        for p in sorted(report.glob("renders/*/grid.png"))
    ]
    (report / "demo.md").write_text(
        f"# neatnav demo\n\n{intro[0]}\n\n{table}\n{intro[2]} {best}\n\n{intro[1]}\n\n"
        + "".join(f"![{caption}]({name})\n\n" for name, caption in figures)
        + "Every figure and table: [index.html](index.html) ([summary.md](summary.md)).\n"
    )
    print(table)
    print(f"{intro[2]} {best}")
    print(intro[1])
    print(f"demo finished in {time.perf_counter() - started:.0f} s; see {out / 'report'}")
