"""`neatnav bench evolve`: seconds per generation of the bearing NEAT-GRU task, and a full-run projection.

Two population states are measured: `early` (generation-0 genomes: start topology, random weights) and
`complex` (genomes grown by structural mutations, without selection, to about --hidden hidden/GRU
nodes each). Each backend evaluates the same genomes on the same trials, on each episode path of `--path`
(`per-tick`: the engine's tick loop with the policy in Python between ticks; `episode`: the whole-episode
kernel); the first path on the first backend is the baseline measured in the same run, and the
per-path speed-up is printed per state and backend (both paths give bit-identical fitness). The
projection (per path) is
    generations x median s/gen (mean of the two states, best backend) + tests x one test evaluation,
with one test evaluation = 7 genomes x the 209 test environments every 25 generations.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from neatgru_controller.genome import Genome

from neatnav.parsers import add_time_limit_s

PATHS = ("per-tick", "episode")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from neatnav.argtypes import non_negative_int, positive_float, positive_int

    parser.add_argument(
        "--population", type=positive_int, default=150, metavar="N", help="genomes per generation"
    )
    parser.add_argument(
        "--trials", type=positive_int, default=10, metavar="N", help="training environments per generation"
    )
    add_time_limit_s(parser)
    parser.add_argument(
        "--repeats", type=positive_int, default=3, metavar="N", help="timed generations per state and backend"
    )
    parser.add_argument("--backends", default="inprocess,processes", help="comma-separated backends to time")
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=2,
        metavar="N",
        help="worker processes of the processes backend",
    )
    parser.add_argument(
        "--hidden",
        type=positive_float,
        default=10.0,
        metavar="N",
        help="mean hidden+GRU nodes of the complex state",
    )
    parser.add_argument(
        "--generations", type=positive_int, default=1000, metavar="N", help="generations of the projected run"
    )
    parser.add_argument(
        "--path",
        default="per-tick,episode",
        help="comma-separated episode paths to time, the first is the baseline (per-tick, episode)",
    )
    parser.add_argument("--no-test", action="store_true", help="skip timing a test-set evaluation")
    parser.add_argument("--seed", type=non_negative_int, default=1, metavar="N", help="seed of the genomes")


def grown_population(population: int, seed: int, target_hidden: float) -> tuple[list[Genome], float, float]:
    """Genomes with ~target_hidden hidden/GRU nodes: structural mutations only, random fitness."""
    from neatgru_controller.config import PRESETS
    from neatgru_controller.population import Population, start_genome

    config = PRESETS["ap_35"].replace(
        pop_size=population,
        mutate_add_node_prob=0.25,
        mutate_add_gru_node_prob=0.25,
        mutate_add_link_prob=0.3,
    )
    pop = Population(config, seed, start=start_genome(15, 2))
    rng = np.random.default_rng(seed)
    for _ in range(400):
        genomes = pop.ask()
        sizes = [sum(1 for n in g.nodes if n.kind.value in ("hidden", "gru")) for g in genomes]
        if np.mean(sizes) >= target_hidden:
            break
        pop.tell(rng.random(len(genomes)).tolist())
    genomes = pop.ask()
    hidden = float(np.mean([sum(1 for n in g.nodes if n.kind.value in ("hidden", "gru")) for g in genomes]))
    gru = float(np.mean([sum(1 for n in g.nodes if n.kind.value == "gru") for g in genomes]))
    return genomes, hidden, gru


def time_backend(backend: str, workers: int, genomes: list[Any], task: Any, repeats: int) -> dict[str, float]:
    from evolution_manager.evaluation.evaluator import make_evaluator

    seconds, steps = [], []
    with make_evaluator(backend, workers) as evaluator:
        evaluator.evaluate(genomes, task, generation=1)  # warm-up: kernels loaded, workers spawned
        for repeat in range(repeats):
            started = time.perf_counter()
            evaluation = evaluator.evaluate(genomes, task, generation=2 + repeat)
            seconds.append(time.perf_counter() - started)
            steps.append(evaluation.robot_steps)
    median = statistics.median(seconds)
    return {"s_per_gen": median, "steps_per_s": statistics.median(steps) / median, "min": min(seconds)}


def parse_paths(text: str) -> list[str]:
    """The `--path` list; ValueError naming the option for an unknown or empty entry."""
    paths = [p.strip() for p in text.split(",")]
    if not all(paths) or any(p not in PATHS for p in paths):
        raise ValueError(f"--path: expected a comma-separated list of {', '.join(PATHS)}, got {text!r}")
    return paths


@contextmanager
def episode_path(path: str) -> Iterator[None]:
    """Evaluations (and the worker processes started inside) take `path` (`$NEATNAV_EPISODE_PATH`)."""
    from neatgru_controller.episodes import EPISODE_PATH_ENV

    before = os.environ.get(EPISODE_PATH_ENV)
    os.environ[EPISODE_PATH_ENV] = path
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(EPISODE_PATH_ENV, None)
        else:
            os.environ[EPISODE_PATH_ENV] = before


def run(args: argparse.Namespace) -> int:
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.config import PRESETS
    from neatgru_controller.population import Population, start_genome

    paths = parse_paths(args.path)
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    task = make_task("bearing", args.seed, n_trials=args.trials, time_limit_s=args.time_limit)
    early_pop = Population(
        PRESETS["ap_35"].replace(pop_size=args.population), args.seed, start=start_genome(15, 2)
    )
    states = {"early": (early_pop.ask(), 0.0, 0.0)}
    states["complex"] = grown_population(args.population, args.seed, args.hidden)
    print(
        f"bench evolve: bearing NEAT-GRU, population {args.population} x {args.trials} envs x "
        f"{args.time_limit:g} s, median of {args.repeats} generations (after one warm-up), "
        f"paths {', '.join(paths)} (baseline {paths[0]} on {backends[0]})"
    )
    results: dict[tuple[str, str, str], dict[str, float]] = {}
    for state, (genomes, hidden, gru) in states.items():
        print(f"state {state}: mean hidden+GRU nodes {hidden:.1f} (GRU {gru:.1f})")
        for backend in backends:
            for path in paths:
                with episode_path(path):
                    r = time_backend(backend, args.workers, genomes, task, args.repeats)
                results[(state, backend, path)] = r
                base = results[(state, backends[0], paths[0])]
                same_backend = results[(state, backend, paths[0])]
                print(
                    f"  {backend:10s} {path:8s} {r['s_per_gen']:7.2f} s/gen (min {r['min']:.2f})  "
                    f"{r['steps_per_s']:.3g} robot-steps/s  "
                    f"vs {paths[0]} {same_backend['s_per_gen'] / r['s_per_gen']:.2f}x  "
                    f"vs baseline {base['s_per_gen'] / r['s_per_gen']:.2f}x"
                )
    # Reproduction (tell) cost per generation, outside the evaluation.
    tell_s = []
    rng = np.random.default_rng(0)
    for _ in range(3):
        genomes = early_pop.ask()
        started = time.perf_counter()
        early_pop.tell(rng.random(len(genomes)).tolist())
        tell_s.append(time.perf_counter() - started)
    print(f"reproduction (tell): {statistics.median(tell_s) * 1000:.0f} ms/gen")
    tests = args.generations // 25
    projections = {}
    for path in paths:

        def per_state(backend: str, path: str = path) -> float:
            return statistics.mean(results[(s, backend, path)]["s_per_gen"] for s in states)

        best_backend = min(backends, key=per_state)
        per_gen = per_state(best_backend) + statistics.median(tell_s)
        test_s = 0.0
        if not args.no_test:
            with episode_path(path):
                test_s = time_test_evaluation(best_backend, args.workers, states["complex"][0][:7], task)
            print(f"one test evaluation ({path}, 7 genomes x 209 envs, {best_backend}): {test_s:.1f} s")
        total = args.generations * per_gen + tests * test_s
        projections[path] = total
        print(
            f"projection, full run ({path}, {best_backend}): {args.generations} gens x {per_gen:.2f} s "
            f"+ {tests} x {test_s:.1f} s = {total / 60:.1f} min ({total / 3600:.2f} h)"
        )
    if len(paths) > 1:
        print(
            f"full-run speed-up, {paths[-1]} vs {paths[0]}: "
            f"{projections[paths[0]] / projections[paths[-1]]:.2f}x"
        )
    return 0


def time_test_evaluation(backend: str, workers: int, genomes: list[Any], task: Any) -> float:
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.experiment.tasks import (
        BEARING_TICKS,
        TEST_RADIUS_M,
        default_test_envs_dir,
        load_test_set,
    )

    trials = load_test_set(default_test_envs_dir())
    with make_evaluator(backend, workers) as evaluator:
        evaluator.run(genomes[:1], task, load_test_set(default_test_envs_dir(), 2))  # warm-up
        started = time.perf_counter()
        evaluator.run(genomes, task, trials, success_radius_m=TEST_RADIUS_M, time_limit_ticks=BEARING_TICKS)
        return time.perf_counter() - started
