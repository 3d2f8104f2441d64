"""`neatnav bench ros`: speed over ROS 2, each figure against a baseline measured in the same run.

1. Lockstep episode over topics: simulator and genome controller nodes in two processes, one kim
   environment; control steps per second (median of `--repeats`), the real-time factor (10 steps/s = 1x)
   and, as baseline, the same episode in process (`run_episodes`, n = 1).
2. Distributed evaluation: one manager (RosEvaluationClient) evaluating a population (every genome on the
   same trial set) through 1 and then 2 sim_worker_node processes with one numba thread each (the same
   thread budget per worker, so the ratio measures the distribution), and, for reference, 1 worker with
   all the cores' threads (what `workers=1` gets by default); seconds per evaluation (median) and the
   speed-ups of 2 workers against each.
Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from evolution_manager.experiment.tasks import shared_dir

    from neatnav.argtypes import positive_float, positive_int
    from neatnav.parsers import add_domain_id

    shared = shared_dir()
    parser.add_argument(
        "--env",
        type=Path,
        default=shared / "datasets/kim209/envs/rand_env_1.png",
        metavar="FILE",
        help="environment of the lockstep episodes",
    )
    parser.add_argument(
        "--genome",
        type=Path,
        default=shared / "genomes/bearing_neat_gru/g1",
        metavar="FILE",
        help="genome of the lockstep episodes and the evaluations",
    )
    parser.add_argument("--repeats", type=positive_int, default=5, metavar="N", help="timed repeats")
    parser.add_argument(
        "--population", type=positive_int, default=150, metavar="N", help="genomes per evaluation"
    )
    parser.add_argument("--trials", type=positive_int, default=4, metavar="N", help="environments per genome")
    parser.add_argument(
        "--time-limit-s",
        type=positive_float,
        default=60.0,
        metavar="S",
        help="episode limit of the evaluation in seconds",
    )
    parser.add_argument("--skip-workers", action="store_true", help="skip the 1 vs 2 worker-node evaluations")
    add_domain_id(parser, "the benchmark's nodes")


def _in_process_steps_per_s(env_path: Path, genome_path: Path, repeats: int) -> tuple[float, int]:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import EVOLVED_12
    from footbot_sim.world import WorldBatch
    from neatgru_controller.formats import load_genome
    from neatgru_controller.policy import GenomePolicy

    worlds = WorldBatch.from_environments([load_environment(env_path)])
    one = np.zeros(1, dtype=np.int32)
    policy = GenomePolicy.from_genomes([load_genome(genome_path)], one, "bearing")
    rates, steps = [], 0
    for _ in range(repeats + 1):  # the first run compiles
        started = time.perf_counter()
        result = run_episodes(worlds, EVOLVED_12, EpisodeParams(), policy, one)
        steps = int(result.steps[0])
        rates.append(steps / (time.perf_counter() - started))
    return statistics.median(rates[1:]), steps


def _lockstep_over_topics(
    env_path: Path, genome_path: Path, repeats: int, domain: int, sensor_source: str
) -> dict[str, Any]:
    from evolution_manager.ros.episode_watcher import ros_session, watch_episode
    from evolution_manager.ros.launch import params_file, simulator_params
    from evolution_manager.ros.processes import start_node, stop_node
    from footbot_sim.ros_config import GENOME_CONTROLLER, SIMULATOR

    # The parameter files of `neatnav launch`, so that the loop measured is the one it runs.
    sim = start_node(
        "footbot_sim.nodes.simulator_node",
        simulator_params(env_path, "evolved_12", True, 1.0, "bot0", True, 3000),
        domain,
        ros_args=params_file(SIMULATOR),
    )
    ctl = start_node(
        "neatgru_controller.nodes.genome_controller_node",
        {"genome": str(genome_path), "task_io": "bearing", "sensor_source": sensor_source},
        domain,
        ros_args=params_file(GENOME_CONTROLLER),
    )
    rates, ticks = [], 0
    try:
        with ros_session():
            for _ in range(repeats):
                outcome = watch_episode("bot0", None, timeout_s=300.0)
                if outcome.timed_out or outcome.status is None:
                    raise TimeoutError("lockstep episode did not finish within 300 s")
                ticks = int(outcome.status["tick"])
                rates.append(ticks / outcome.wall_s)
    finally:
        stop_node(sim)
        stop_node(ctl)
    return {
        "ticks": ticks,
        "steps_per_s_runs": [round(r, 1) for r in rates],
        "steps_per_s": round(statistics.median(rates), 1),
    }


def _evaluation_seconds(
    workers: int,
    threads: int,
    population: int,
    trials: int,
    time_limit_s: float,
    repeats: int,
    genome_path: Path,
) -> list[float]:
    from evolution_manager.evaluation.ros_backend import RosEvaluator
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.formats import load_genome

    task = make_task("bearing", seed=11, n_trials=trials, time_limit_s=time_limit_s)
    genome = load_genome(genome_path)
    genomes = [genome.copy() for _ in range(population)]
    # The generation's environments are built once, outside the timing: it measures the dispatch and the
    # simulation of the population, not the (manager-side, serial) environment generator.
    trial_set = task.trials(1)
    seconds = []
    with RosEvaluator(workers, threads=threads) as evaluator:
        evaluator.run(genomes, task, trial_set)  # workers up, kernels compiled
        for _ in range(repeats):
            started = time.perf_counter()
            evaluator.run(genomes, task, trial_set)
            seconds.append(time.perf_counter() - started)
        taken_back = list(getattr(getattr(evaluator, "_client", None), "log", []))
    if taken_back:  # a re-dispatch would make the timing meaningless: say so
        print(f"warning: {len(taken_back)} batches re-dispatched: {taken_back[:3]}")
    return seconds


def run(args: argparse.Namespace) -> int:
    from evolution_manager.ros.processes import default_domain_id, ros_environment

    domain = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain))
    baseline, steps = _in_process_steps_per_s(args.env, args.genome, args.repeats)
    report: dict[str, Any] = {
        "cpu_count": os.cpu_count(),
        "in_process_steps_per_s": round(baseline, 1),
        "in_process_ticks": steps,
    }
    # "scan": LaserScan + status per tick (the default); "status": the status topic alone (exact, 1 message).
    for source in ("scan", "status"):
        topics = _lockstep_over_topics(args.env, args.genome, args.repeats, domain, source)
        report[f"lockstep_episode_{source}"] = {
            "env": args.env.name,
            "genome": str(args.genome),
            "sensor_source": source,
            **topics,
            "real_time_factor": round(topics["steps_per_s"] / 10.0, 1),
            "ratio_topics_vs_in_process": round(topics["steps_per_s"] / baseline, 4),
        }
    if not args.skip_workers:
        sizes = (args.population, args.trials, args.time_limit_s, args.repeats, args.genome)
        cores = os.cpu_count() or 1
        one = _evaluation_seconds(1, 1, *sizes)
        two = _evaluation_seconds(2, 1, *sizes)
        one_all = _evaluation_seconds(1, cores, *sizes)
        median_two = statistics.median(two)
        report["workers"] = {
            "population": args.population,
            "trials": args.trials,
            "time_limit_s": args.time_limit_s,
            "seconds_1_worker": [round(s, 3) for s in one],
            "seconds_2_workers": [round(s, 3) for s in two],
            f"seconds_1_worker_{cores}_threads": [round(s, 3) for s in one_all],
            "median_1_worker_s": round(statistics.median(one), 3),
            "median_2_workers_s": round(median_two, 3),
            f"median_1_worker_{cores}_threads_s": round(statistics.median(one_all), 3),
            "speedup_2_vs_1": round(statistics.median(one) / median_two, 3),
            f"speedup_2_vs_1_worker_{cores}_threads": round(statistics.median(one_all) / median_two, 3),
            "threads_per_worker": 1,
        }
    print(json.dumps(report, indent=2))
    return 0
