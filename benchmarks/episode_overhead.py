"""Fixed (per tick) and per-robot cost of the batched episode loop, single-threaded and with all threads.

    .venv/bin/python benchmarks/episode_overhead.py [--robots 10 150 750 1500] [--envs 10] [--ticks 300]

What an evaluator worker runs for a batch
(`evolution_manager.experiment.tasks.simulate_genomes`): N/envs genomes
(cycling over the shared bearing NEAT-GRU genomes g1..g5 and the bearing start genome) × `--envs` kim209
environments, at most `--ticks` ticks. For every N we time the episode loop (`run_episodes`) and, as the
baseline in the same run, the same loop written with the public per-tick API (`engine.step` returning a
new state, numpy input mapping `network_inputs_reference`, `NetworkBatch.activate`): that is what
`run_episodes` did before `EpisodeStepper`. Both give the same results (checked here). We fit time per
tick = intercept + slope·N (least squares) and report medians over `--repeats`. Each thread count runs in
its own subprocess, because NUMBA_NUM_THREADS must be set before numba starts. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

SHARED = Path(__file__).resolve().parents[2] / "shared"
GENOMES = [SHARED / f"genomes/bearing_neat_gru/g{i}" for i in range(1, 6)]


def _population(n_genomes: int) -> list[Any]:
    from neatgru_controller.formats import load_genome
    from neatgru_controller.population import start_genome

    pool = [load_genome(path) for path in GENOMES] + [start_genome(15, 2)]
    return [pool[g % len(pool)].copy() for g in range(n_genomes)]


def _reference_loop(
    worlds: Any, sensors: Any, params: Any, policy: Any, world_index: np.ndarray, start: np.ndarray
) -> np.ndarray:
    """The episode loop on the public per-tick API; returns the path lengths (to check agreement)."""
    from footbot_sim.engine import check_wheels, reset, step
    from neatgru_controller.policy import network_inputs_reference, wheel_speeds

    state, obs = reset(worlds, sensors, world_index, start)
    pstate = policy.reset(state.n)
    command = np.zeros((state.n, 2))
    while not state.done.all():
        state, obs = step(worlds, sensors, params, state, command)
        if state.done.all():
            break
        inputs = network_inputs_reference(obs, "bearing", policy.batch.n_inputs)
        outputs = policy.batch.activate(pstate, inputs, skip=np.asarray(obs.done, dtype=bool))
        command = check_wheels(wheel_speeds(outputs), state.n)
    return state.path_length


def _timed_loops(genomes: list[Any], trials: Any, ticks: int) -> dict[str, float]:
    """Seconds of the loop (`run_episodes`) and of the reference loop, setup excluded."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import EVOLVED_12
    from footbot_sim.world import WorldBatch
    from neatgru_controller.policy import GenomePolicy

    n_trials = trials.n_trials
    worlds = WorldBatch.from_environments(list(trials.environments))
    params = EpisodeParams(success_radius_m=0.1, time_limit_ticks=ticks)
    net_index = np.repeat(np.arange(len(genomes), dtype=np.int32), n_trials)
    world_index = np.tile(trials.world_index.astype(np.int32), len(genomes))
    start = np.tile(trials.start, (len(genomes), 1))
    policy = GenomePolicy.from_genomes(genomes, net_index, "bearing")
    sensors = EVOLVED_12
    started = time.perf_counter()
    results = run_episodes(worlds, sensors, params, policy, world_index, start=start)
    loop = time.perf_counter() - started
    started = time.perf_counter()
    reference_path = _reference_loop(worlds, sensors, params, policy, world_index, start)
    reference = time.perf_counter() - started
    if not np.array_equal(results.path_length_m, reference_path):
        raise AssertionError("run_episodes and the reference loop disagree")
    return {"loop_s": loop, "reference_s": reference, "ticks": int(results.steps.max())}


def _measure(robots: list[int], n_envs: int, ticks: int, repeats: int) -> dict[int, dict[str, Any]]:
    from evolution_manager.experiment.tasks import load_test_set

    trials = load_test_set(SHARED / "datasets/kim209/envs", limit=n_envs)
    rows = {}
    for n in robots:
        genomes = _population(max(1, n // n_envs))
        _timed_loops(genomes, trials, 5)  # compile / cache load
        runs = [_timed_loops(genomes, trials, ticks) for _ in range(repeats)]
        n_ticks = runs[0]["ticks"]
        loop = statistics.median(r["loop_s"] for r in runs) / n_ticks * 1e6
        reference = statistics.median(r["reference_s"] for r in runs) / n_ticks * 1e6
        rows[n] = {
            "us_per_tick": round(loop, 1),
            "reference_us_per_tick": round(reference, 1),
            "ratio_reference_vs_loop": round(reference / loop, 3),
        }
    return rows


def _fit(n: list[int], per_tick: list[float]) -> dict[str, float]:
    slope, intercept = np.polyfit(np.array(n, dtype=np.float64), np.array(per_tick), 1)
    return {"intercept_us_per_tick": round(float(intercept), 1), "slope_us_per_robot": round(float(slope), 4)}


def _child(args: argparse.Namespace) -> int:
    rows = _measure(args.robots, args.envs, args.ticks, args.repeats)
    robots = list(rows)
    fits = {
        "run_episodes": _fit(robots, [r["us_per_tick"] for r in rows.values()]),
        "reference": _fit(robots, [r["reference_us_per_tick"] for r in rows.values()]),
    }
    print(json.dumps({"rows": rows, "fit": fits}))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 150, 750, 1500])
    parser.add_argument("--envs", type=int, default=10, help="kim209 environments per genome")
    parser.add_argument("--ticks", type=int, default=300, help="episode time limit in ticks")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if min(args.robots) < 1 or args.envs < 1 or args.ticks < 1 or args.repeats < 1:
        raise ValueError("episode_overhead: --robots, --envs, --ticks and --repeats must be >= 1")
    if args.child:
        return _child(args)
    report: dict[str, Any] = {"envs": args.envs, "ticks": args.ticks, "repeats": args.repeats}
    for threads in args.threads:
        env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
        cmd = [
            sys.executable,
            __file__,
            "--child",
            "--envs",
            str(args.envs),
            "--ticks",
            str(args.ticks),
            "--repeats",
            str(args.repeats),
            "--robots",
            *map(str, args.robots),
        ]
        out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
        report[f"threads_{threads}"] = json.loads(out.strip().splitlines()[-1])
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
