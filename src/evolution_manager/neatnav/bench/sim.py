"""`neatnav bench sim`: robot-steps per second of the batched engine against the pymunk ARGoS replica.

Prints ONE JSON object. `robot_steps_per_s` is the batched engine (ARGoS physics, the default) with
EVOLVED_12 on `--robots` robots spread over the kim209 environments (all numba threads, i.e. every core);
`robot_steps_per_s_kinematic` the same with the former kinematic model. The baselines run the pymunk ARGoS
replica (`footbot_sim.pymunk_engine`: per robot a kinematic control body, two joints, a gripper body, 10
Chipmunk steps per tick, 12 box-by-box rays) on fewer robots and ticks in the same run:
`pymunk_loop_steps_per_s` as the plain per-robot loop a pymunk user writes (a space per robot, every ray
queried), `ratio` the batched figure over it; `pymunk_engine_steps_per_s` as `PymunkEngine` steps it (a
space per world, rays skipped when no wall square is in reach), `ratio_pymunk_engine` over that. Every
figure is the median over `--repeats` timed repeats, after a warm-up (numba compilation or cache load is
reported separately). All runs replay the same precomputed forward-biased random wheel commands, so robots
travel and hit walls.

`episode_robot_steps_per_s` is the training workload in one call of the whole-episode kernel
(`neatgru_controller.episodes`, all numba threads): `--robots` robots over the kim209 environments, the
bearing task's sensors (EVOLVED_12 rays, range and bearing), each robot driven by one of `--robots / 10`
NEAT-GRU genomes grown to about `--hidden` hidden/GRU nodes (`neatnav bench evolve`'s complex state), for
full `--episode-ticks` episodes (robots stop when they crash or arrive: the rate counts the robot-ticks
run). `episode_per_tick_robot_steps_per_s` is the same work on the per-tick path, and
`episode_ratio` the first over the second.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
from footbot_sim.constants import MAX_WHEEL_CM_S


def default_envs_dir() -> Path:
    """../shared/datasets/kim209/envs next to the repository (or under $NEATNAV_SHARED)."""
    from evolution_manager.experiment.tasks import default_test_envs_dir

    return default_test_envs_dir()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The `neatnav bench sim` options (sizes of the batched and pymunk runs, repeats, seed)."""
    parser.add_argument("--envs", type=Path, default=None, help="directory of environment PNG/JSON files")
    parser.add_argument("--robots", type=int, default=1500, help="robots in the batched run")
    parser.add_argument("--ticks", type=int, default=200, help="ticks per timed batched repeat")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (median reported)")
    parser.add_argument("--pymunk-robots", type=int, default=20, help="robots in the pymunk ARGoS replica")
    parser.add_argument("--pymunk-ticks", type=int, default=50, help="ticks per pymunk repeat")
    parser.add_argument("--seed", type=int, default=0, help="seed of the wheel commands")
    parser.add_argument(
        "--episode-ticks", type=int, default=3000, help="episode limit of the whole-episode row"
    )
    parser.add_argument("--hidden", type=float, default=10.0, help="mean hidden+GRU nodes of its genomes")


def _load_envs(directory: Path) -> list[Any]:
    from footbot_sim.environment import load_environment
    from footbot_sim.envset import environment_files

    if not directory.is_dir():
        raise FileNotFoundError(f"bench sim: environment directory {directory} does not exist")
    return [load_environment(p) for p in environment_files([directory])]


def wheel_commands(seed: int, ticks: int, robots: int, hold_ticks: int = 20) -> np.ndarray:
    """float64 [ticks, robots, 2]: forward-biased random commands held for `hold_ticks` ticks."""
    rng = np.random.default_rng(seed)
    blocks = math.ceil(ticks / hold_ticks)
    forward = rng.uniform(0.3, 1.0, size=(blocks, robots, 1))
    turn = rng.uniform(-0.4, 0.4, size=(blocks, robots, 1))
    held = MAX_WHEEL_CM_S * np.clip(np.concatenate([forward - turn, forward + turn], axis=2), -1, 1)
    return np.repeat(held, hold_ticks, axis=0)[:ticks]


def _time_batched(
    worlds: Any,
    sensors: Any,
    world_index: np.ndarray,
    commands: np.ndarray,
    repeats: int,
    physics: str = "argos",
) -> float:
    from footbot_sim.engine import EpisodeParams, reset, step

    params = EpisodeParams(time_limit_ticks=10**9, physics=physics)  # nobody times out during the measurement
    rates = []
    for _ in range(repeats):
        state, _obs = reset(worlds, sensors, world_index)
        started = time.perf_counter()
        for tick_command in commands:
            state, _obs = step(worlds, sensors, params, state, tick_command)
        rates.append(world_index.size * len(commands) / (time.perf_counter() - started))
    return statistics.median(rates)


def _time_pymunk_engine(
    worlds: Any, sensors: Any, world_index: np.ndarray, commands: np.ndarray, repeats: int
) -> float:
    """`PymunkEngine`, the reference: one space per world shared by its robots, rays skipped when no wall
    square lies within their reach."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.pymunk_engine import PymunkEngine

    engine = PymunkEngine(worlds, sensors, EpisodeParams(time_limit_ticks=10**9))
    rates = []
    for _ in range(repeats):
        state, _obs = engine.reset(world_index)
        started = time.perf_counter()
        for tick_command in commands:
            state, _obs = engine.step(state, tick_command)
        rates.append(world_index.size * len(commands) / (time.perf_counter() - started))
    return statistics.median(rates)


def _time_pymunk_loop(
    worlds: Any, sensors: Any, world_index: np.ndarray, commands: np.ndarray, repeats: int
) -> float:
    """The plain loop a pymunk user writes for the ARGoS replica: per robot its own space, the control
    body's velocity, 10 Chipmunk steps, then every ray as a box-by-box segment query."""
    from footbot_sim.constants import ARGOS_SUBSTEP_S, ARGOS_SUBSTEPS
    from footbot_sim.pymunk_engine import ArgosRobot, PymunkEngine, drive_target, ray_reading

    reference = PymunkEngine(worlds, sensors)
    origin, length = sensors.ray_origin_radius_m, sensors.ray_length_m
    rates = []
    for _ in range(repeats):
        robots = []
        for world in world_index.tolist():
            space = reference.new_space(world)
            robot = ArgosRobot(*(float(v) for v in worlds.start[world]))
            space.add(*robot.parts)
            robots.append((space, robot, *reference.ray_space(world)))
        started = time.perf_counter()
        for tick_command in commands:
            for (space, robot, ray_space, boxes), (left, right) in zip(
                robots, tick_command.tolist(), strict=True
            ):
                vx, vy, omega = drive_target(left, right, robot.base.angle)
                robot.control.velocity = (vx, vy)
                robot.control.angular_velocity = omega
                for _ in range(ARGOS_SUBSTEPS):
                    space.step(ARGOS_SUBSTEP_S)
                x, y = robot.base.position
                yaw = robot.base.angle
                _proximity = [
                    ray_reading(ray_space, boxes, x, y, yaw + a, origin, length) for a in sensors.ray_angles
                ]
        rates.append(world_index.size * len(commands) / (time.perf_counter() - started))
    return statistics.median(rates)


def _time_genome_episodes(
    worlds: Any, world_index: np.ndarray, ticks: int, hidden: float, seed: int, repeats: int
) -> dict[str, float]:
    """Robot-ticks/s of the bearing training workload (module docstring) on both episode paths."""
    from footbot_sim.engine import EpisodeParams
    from neatgru_controller.episodes import run_genome_episodes
    from neatgru_controller.policy import GenomePolicy
    from neatgru_controller.task_io import task_io

    from neatnav.bench.evolve import grown_population

    n = world_index.size
    genomes, mean_hidden, _gru = grown_population(max(1, n // 10), seed + 1, hidden)
    net_index = (np.arange(n) * len(genomes) // n).astype(np.int32)
    io = task_io("bearing")
    params = EpisodeParams(success_radius_m=0.32, time_limit_ticks=ticks)
    rates: dict[str, float] = {"hidden": mean_hidden}
    for path in ("episode", "per-tick"):
        run_genome_episodes(  # warm-up: compile or load the cache
            worlds,
            io.sensor_config,
            params,
            GenomePolicy.from_genomes(genomes, net_index[:16], "bearing"),
            world_index[:16],
            path=path,
        )
        samples = []
        for _ in range(repeats):
            policy = GenomePolicy.from_genomes(genomes, net_index, "bearing")
            started = time.perf_counter()
            results = run_genome_episodes(worlds, io.sensor_config, params, policy, world_index, path=path)
            samples.append(float(results.steps.sum()) / (time.perf_counter() - started))
        rates[path] = statistics.median(samples)
    return rates


def run(args: argparse.Namespace) -> int:
    """Time the engines and print the JSON report (module docstring); returns the exit status."""
    from footbot_sim.sensors import EVOLVED_12, IBUG_24
    from footbot_sim.world import WorldBatch

    for name in ("robots", "ticks", "repeats", "pymunk_robots", "pymunk_ticks", "episode_ticks"):
        if getattr(args, name) < 1:
            raise ValueError(f"bench sim: --{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    envs = _load_envs(args.envs if args.envs is not None else default_envs_dir())
    worlds = WorldBatch.from_environments(envs)
    world_index = (np.arange(args.robots) % worlds.n).astype(np.int32)
    commands = wheel_commands(args.seed, args.ticks, args.robots)

    import numba

    warm_started = time.perf_counter()
    for sensors in (EVOLVED_12, IBUG_24):  # compile, or load the on-disk cache
        _time_batched(worlds, sensors, world_index[:2], commands[:2, :2], 1)
    warmup_s = time.perf_counter() - warm_started

    batched = _time_batched(worlds, EVOLVED_12, world_index, commands, args.repeats)
    kinematic = _time_batched(worlds, EVOLVED_12, world_index, commands, args.repeats, physics="kinematic")
    batched_ibug = _time_batched(worlds, IBUG_24, world_index, commands, args.repeats)
    py_index = (np.arange(args.pymunk_robots) % worlds.n).astype(np.int32)
    py_commands = wheel_commands(args.seed, args.pymunk_ticks, args.pymunk_robots)
    pymunk_loop = _time_pymunk_loop(worlds, EVOLVED_12, py_index, py_commands, args.repeats)
    pymunk_engine = _time_pymunk_engine(worlds, EVOLVED_12, py_index, py_commands, args.repeats)
    episode = _time_genome_episodes(
        worlds, world_index, args.episode_ticks, args.hidden, args.seed, min(args.repeats, 3)
    )
    report = {
        "robot_steps_per_s": round(batched),
        "pymunk_loop_steps_per_s": round(pymunk_loop),
        "ratio": round(batched / pymunk_loop, 1),
        "pymunk_engine_steps_per_s": round(pymunk_engine),
        "ratio_pymunk_engine": round(batched / pymunk_engine, 1),
        "robot_steps_per_s_kinematic": round(kinematic),
        "robot_steps_per_s_ibug24": round(batched_ibug),
        "episode_robot_steps_per_s": round(episode["episode"]),
        "episode_per_tick_robot_steps_per_s": round(episode["per-tick"]),
        "episode_ratio": round(episode["episode"] / episode["per-tick"], 2),
        "episode_hidden_nodes": round(episode["hidden"], 1),
        "episode_ticks": args.episode_ticks,
        "physics": "argos",
        "sensors": "EVOLVED_12",
        "robots": args.robots,
        "ticks": args.ticks,
        "environments": worlds.n,
        "pymunk_robots": args.pymunk_robots,
        "pymunk_ticks": args.pymunk_ticks,
        "repeats": args.repeats,
        "statistic": "median",
        "numba_threads": numba.get_num_threads(),
        "warmup_s": round(warmup_s, 2),
    }
    print(json.dumps(report))
    return 0
