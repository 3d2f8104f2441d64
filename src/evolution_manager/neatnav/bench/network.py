"""`neatnav bench network` (and benchmarks/network_kernel.py): is the network kernel a bottleneck?

Closed loop on --robots robots (default 1500) spread over the kim209 environments, each running one of the
shared bearing genomes (net_index = robot % 5): per tick we time the engine step (footbot_sim.engine.step,
EVOLVED_12), GenomePolicy.act (input mapping + kernel) and the kernel alone on the same inputs. Baseline
measured in the same run: the engine step. Also the pure-Python reference (network.py) per robot-step, to
show what compiling buys. Every figure is the median over --repeats repeats of --ticks ticks, after a
warm-up (numba compilation or cache load, reported separately). Prints a few lines and one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

GENOMES = [f"bearing_neat_gru/g{i}" for i in range(1, 6)]


def _shared() -> Path:
    from neatnav.bench.sim import default_envs_dir

    return default_envs_dir().parents[2]  # .../shared


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from neatnav.argtypes import positive_int

    parser.add_argument("--robots", type=positive_int, default=1500, metavar="N", help="robots in the batch")
    parser.add_argument("--ticks", type=positive_int, default=100, metavar="N", help="ticks per timed repeat")
    parser.add_argument(
        "--repeats", type=positive_int, default=5, metavar="N", help="timed repeats (median reported)"
    )
    parser.add_argument(
        "--python-robots",
        type=positive_int,
        default=5,
        metavar="N",
        help="robots for the pure-Python reference",
    )
    parser.add_argument(
        "--shared",
        type=Path,
        default=None,
        metavar="DIR",
        help="the shared data directory (default: ../shared)",
    )


def _time_loop(engine: Any, policy: Any, batch: Any, world_index: np.ndarray, ticks: int) -> dict[str, float]:
    """Seconds per tick of the engine step, policy.act and the kernel alone (means over the ticks)."""
    state, obs = engine.reset(world_index)
    pstate = policy.reset(world_index.size)
    kernel_state = batch.new_state(policy.net_index)
    command = np.zeros((world_index.size, 2))
    t_step = t_act = t_kernel = 0.0
    from neatgru_controller.policy import network_inputs

    for _ in range(ticks):
        started = time.perf_counter()
        state, obs = engine.step(state, command)
        t_step += time.perf_counter() - started
        started = time.perf_counter()
        pstate, command = policy.act(pstate, obs)
        t_act += time.perf_counter() - started
        inputs = network_inputs(obs, "bearing", batch.n_inputs)
        started = time.perf_counter()
        batch.activate(kernel_state, inputs)
        t_kernel += time.perf_counter() - started
    return {"step": t_step / ticks, "act": t_act / ticks, "kernel": t_kernel / ticks}


def _time_python(genomes: list[Any], robots: int, ticks: int) -> float:
    """Seconds per robot-step of the pure-Python reference network."""
    from neatgru_controller.network import Network

    nets = [Network(genomes[r % len(genomes)]) for r in range(robots)]
    rng = np.random.default_rng(0)
    inputs = rng.random((ticks, robots, 16))
    started = time.perf_counter()
    for tick in range(ticks):
        for net, row in zip(nets, inputs[tick], strict=True):
            net.activate(row.tolist())
    return (time.perf_counter() - started) / (robots * ticks)


def run(args: argparse.Namespace) -> int:
    for name in ("robots", "ticks", "repeats", "python_robots"):
        if getattr(args, name) < 1:
            flag = "--" + name.replace("_", "-")
            raise ValueError(f"bench network: {flag} must be >= 1, got {getattr(args, name)}")
    shared = args.shared if args.shared is not None else _shared()
    import numba
    from footbot_sim.engine import Engine, EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.sensors import EVOLVED_12
    from footbot_sim.world import WorldBatch
    from neatgru_controller.batched import compile_networks
    from neatgru_controller.formats import read_original
    from neatgru_controller.policy import GenomePolicy

    envs_dir = shared / "datasets" / "kim209" / "envs"
    if not envs_dir.is_dir():
        raise FileNotFoundError(f"bench network: environment directory {envs_dir} does not exist")
    envs = [load_environment(envs_dir / f"rand_env_{i}.png") for i in range(1, 210)]
    genomes = [read_original(shared / "genomes" / name) for name in GENOMES]
    batch = compile_networks(genomes)
    net_index = (np.arange(args.robots) % len(genomes)).astype(np.int32)
    policy = GenomePolicy(batch, net_index, "bearing")
    worlds = WorldBatch.from_environments(envs)
    world_index = (np.arange(args.robots) % worlds.n).astype(np.int32)
    # Nobody stops during the measurement: no goal radius, no time limit.
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(success_radius_m=0.0, time_limit_ticks=10**9))

    warm_started = time.perf_counter()
    _time_loop(engine, GenomePolicy(batch, net_index[:2], "bearing"), batch, world_index[:2], 2)
    warmup_s = time.perf_counter() - warm_started
    runs = [_time_loop(engine, policy, batch, world_index, args.ticks) for _ in range(args.repeats)]
    step_s = statistics.median(r["step"] for r in runs)
    act_s = statistics.median(r["act"] for r in runs)
    kernel_s = statistics.median(r["kernel"] for r in runs)
    python_s = statistics.median(_time_python(genomes, args.python_robots, 20) for _ in range(args.repeats))
    report = {
        "robots": args.robots,
        "genomes": len(genomes),
        "ticks": args.ticks,
        "repeats": args.repeats,
        "statistic": "median",
        "numba_threads": numba.get_num_threads(),
        "engine_step_ms": round(1e3 * step_s, 3),
        "policy_act_ms": round(1e3 * act_s, 3),
        "kernel_ms": round(1e3 * kernel_s, 3),
        "kernel_share_of_tick": round(kernel_s / (step_s + act_s), 4),
        "kernel_over_engine_step": round(kernel_s / step_s, 4),
        "kernel_robot_steps_per_s": round(args.robots / kernel_s),
        "python_reference_robot_step_us": round(1e6 * python_s, 2),
        "kernel_speedup_over_python": round(python_s * args.robots / kernel_s, 1),
        "warmup_s": round(warmup_s, 2),
    }
    print(f"{args.robots} robots, {len(genomes)} genomes, {report['numba_threads']} numba threads (medians)")
    print(f"  engine step      {report['engine_step_ms']:9.3f} ms/tick   (baseline)")
    print(f"  policy.act       {report['policy_act_ms']:9.3f} ms/tick")
    print(
        f"  kernel alone     {report['kernel_ms']:9.3f} ms/tick   = "
        f"{report['kernel_over_engine_step']:.3f} x engine step, "
        f"{100 * report['kernel_share_of_tick']:.1f}% of a tick"
    )
    print(
        f"  python reference {report['python_reference_robot_step_us']:9.2f} us/robot-step -> kernel is "
        f"{report['kernel_speedup_over_python']:.0f}x faster"
    )
    print(json.dumps(report))
    return 0
