"""The demo (`neatnav demo --out DIR`): the main job in a few minutes on 2 cores.

1. a short NEAT-GRU bearing run (small population, few generations, short training episodes), tested on
   the first test environments (kim209 from ../shared when present, else freshly generated ones);
2. its best genome and I-Bug 2 on the same test environments (300 s, 1 m radius, same files);
3. the report folder (fitness curves, genomes vs I-Bug, tables, trajectory renders).
"""

from __future__ import annotations

import json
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


def run_demo(out: Path, settings: DemoSettings) -> None:
    """Run the three steps into `out` (replacing a previous demo output there)."""
    from evolution_manager.evaluation.showcase import run_genome, run_ibug
    from evolution_manager.experiment.tasks import load_test_set
    from evolution_manager.report.build import build_report
    from evolution_manager.report.discovery import best_genome_path, find_runs
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import start_run
    from neatgru_controller.formats import load_genome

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
        f"demo 1/3: NEAT-GRU bearing run, population {settings.population}, "
        f"{settings.generations} generations, {settings.trials} training envs x {settings.time_limit_s:g} s",
        file=sys.stderr,
    )
    run_dir = start_run(config, out / "run")
    print(f"demo 2/3: best genome and I-Bug 2 on {settings.n_test} test environments", file=sys.stderr)
    trials = load_test_set(test_dir, settings.n_test)
    # The best tested genome (most test successes, then shortest mean), as the paper picks its winners.
    best_path = best_genome_path(find_runs(run_dir)) or run_dir / "genomes" / "best.json"
    best = run_genome(
        load_genome(best_path),
        "bearing",
        trials,
        out / "best_genome",
        label="NEAT-GRU demo best",
    )
    ibug = run_ibug(trials, out / "ibug")
    print("demo 3/3: report", file=sys.stderr)
    build_report(run_dir, out / "report", ibug_dir=out / "ibug", test_envs=test_dir, render_envs=4)
    lines = ["| controller | success | traj/A* mean | traj/A* median |", "|---|---|---|---|"]
    for name, summary in (("NEAT-GRU demo best", best), ("I-Bug 2", ibug)):
        lines.append(
            f"| {name} | {100 * summary['success_rate']:.1f} % | {summary['traj_astar_mean']:.4f} | "
            f"{summary['traj_astar_median']:.4f} |"
        )
    table = "\n".join(lines) + "\n"
    (out / "report" / "demo.md").write_text(
        f"# neatnav demo\n\n{trials.n_trials} test environments from {test_dir}\n\n{table}\n"
        f"Run: {json.dumps({k: getattr(config, k) for k in ('population', 'generations', 'trials')})}\n"
    )
    print(table)
    print(f"demo finished in {time.perf_counter() - started:.0f} s; see {out / 'report'}")
