"""Per-robot-tick cost of a training evaluation, split into physics, rays, network and the rest (ns).

    .venv/bin/python benchmarks/episode_cost.py [--genomes 150] [--envs 10] [--ticks 3000] [--repeats 3]

The work of one bearing NEAT-GRU generation (`--genomes` x `--envs` kim mazes, 0.32 m radius, `--ticks`),
for the two population states of `neatnav bench evolve` (early: start genomes; complex: grown to about
10 hidden/GRU nodes), on one numba thread, timed in CPU seconds of this process (less sensitive than wall
time to other jobs on the machine; still noisy, so medians of `--repeats`):

- `per_tick_ns`, `episode_ns`: the whole evaluation on each episode path, over the robot-ticks it ran.
- The components, timed on snapshots of the per-tick run (every `--every` ticks, the robots still
  running): `physics_ns` (the engine's tick with no rays: drive, contact, termination, range/bearing),
  `rays_ns` (casting the 12 rays), `network_ns` (`NetworkBatch.activate`), `io_ns` (readings to inputs and
  outputs to wheels, the per-tick path's numpy work). Each is weighted by the robots running there.
- `overhead_ns` = path total minus physics, rays and network: what each driver adds (Python between ticks
  and copies for per-tick; input/wheel mapping and the loop for the episode kernel).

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

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
KIM = REPO.parent / "shared" / "datasets" / "kim209" / "envs"


def _cpu(fn: Any, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.process_time()
        fn()
        times.append(time.process_time() - started)
    return statistics.median(times)


def measure(genomes: list[Any], envs: list[Any], ticks: int, every: int, repeats: int) -> dict[str, float]:
    from footbot_sim.engine import STATE_ARRAYS, EpisodeParams, EpisodeStepper, RobotState, new_state, observe
    from footbot_sim.sensors import SensorConfig
    from footbot_sim.world import WorldBatch
    from neatgru_controller.episodes import run_genome_episodes
    from neatgru_controller.policy import GenomePolicy, network_inputs, wheel_speeds
    from neatgru_controller.task_io import task_io

    worlds = WorldBatch.from_environments(envs)
    sensors = task_io("bearing").sensor_config
    no_rays = SensorConfig(ray_angles=(), range=True, bearing=True)
    params = EpisodeParams(success_radius_m=0.32, time_limit_ticks=ticks)
    net_index = np.repeat(np.arange(len(genomes), dtype=np.int32), len(envs))
    world_index = np.tile(np.arange(len(envs), dtype=np.int32), len(genomes))

    def policy() -> GenomePolicy:
        return GenomePolicy.from_genomes(genomes, net_index, "bearing")

    out: dict[str, float] = {}
    for path in ("per-tick", "episode"):
        warm = GenomePolicy.from_genomes(genomes[:2], net_index[:16] % 2, "bearing")
        run_genome_episodes(worlds, sensors, params, warm, world_index[:16], path=path)  # compile/load
        steps: list[int] = []

        def run(path: str = path, steps: list[int] = steps) -> None:
            result = run_genome_episodes(worlds, sensors, params, policy(), world_index, path=path)
            steps.append(int(result.steps.sum()))

        out[f"{path.replace('-', '_')}_s"] = _cpu(run, repeats)
        out["robot_ticks"] = steps[0]
        out[f"{path.replace('-', '_')}_ns"] = out[f"{path.replace('-', '_')}_s"] / steps[0] * 1e9

    # Snapshots of the per-tick run: components on the robots still running.
    genome_policy = policy()
    state = new_state(worlds, world_index)
    stepper = EpisodeStepper(worlds, sensors, params, state)
    pstate = genome_policy.reset(state.n)
    command = np.zeros((state.n, 2))
    weights, parts = [], {"physics": [], "rays": [], "network": [], "io": []}
    for tick in range(1, ticks + 1):
        if stepper.step(command) == state.n:
            break
        obs = stepper.observation()
        if tick % every == 0:
            running = np.flatnonzero(~state.done)
            sub = RobotState(*(getattr(state, name)[running].copy() for name in STATE_ARRAYS))
            sub_command = command[running]

            def physics(sub: RobotState = sub, sub_command: np.ndarray = sub_command) -> None:
                EpisodeStepper(worlds, no_rays, params, _copy(sub)).step(sub_command)

            def rays(sub: RobotState = sub) -> None:
                observe(worlds, sensors, sub)

            sub_net = genome_policy.batch.new_state(net_index[running])
            for name in ("act", "count", "active", "passes", "settled"):
                getattr(sub_net, name)[:] = getattr(pstate, name)[running]
            inputs = network_inputs(obs, genome_policy.io, genome_policy.batch.n_inputs)[running]

            def network(sub_net: Any = sub_net, inputs: np.ndarray = inputs) -> None:
                genome_policy.batch.activate(sub_net, inputs)

            outputs = np.full((state.n, 2), 0.5)

            def io(obs: Any = obs, outputs: np.ndarray = outputs) -> None:
                network_inputs(obs, genome_policy.io, genome_policy.batch.n_inputs)
                wheel_speeds(outputs)

            physics()  # first call of each kernel: compile or cache load, not timed
            rays()
            for name, fn in (("physics", physics), ("rays", rays), ("network", network), ("io", io)):
                n = running.size if name != "io" else state.n
                parts[name].append(_cpu(fn, repeats) / n * 1e9)
            weights.append(running.size)
        pstate, command = genome_policy.act(pstate, obs)
    w = np.asarray(weights, dtype=float)
    for name, values in parts.items():
        out[f"{name}_ns"] = float(np.average(values, weights=w)) if values else 0.0
    work = out["physics_ns"] + out["rays_ns"] + out["network_ns"]
    out["overhead_per_tick_ns"] = out["per_tick_ns"] - work
    out["overhead_episode_ns"] = out["episode_ns"] - work
    out["speed_up"] = out["per_tick_ns"] / out["episode_ns"]
    return out


def _copy(state: Any) -> Any:
    return state.copy()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs-dir", type=Path, default=KIM)
    parser.add_argument("--genomes", type=int, default=150)
    parser.add_argument("--envs", type=int, default=10)
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--every", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--states", default="early,complex")
    args = parser.parse_args(argv)

    from footbot_sim.environment import load_environment
    from footbot_sim.envset import environment_files
    from neatgru_controller.config import PRESETS
    from neatgru_controller.population import Population, start_genome
    from neatnav.bench.evolve import grown_population

    envs = [load_environment(p) for p in environment_files([args.envs_dir])[: args.envs]]
    report: dict[str, Any] = {"genomes": args.genomes, "envs": args.envs, "ticks": args.ticks, "threads": 1}
    for state in args.states.split(","):
        if state == "early":
            config = PRESETS["ap_35"].replace(pop_size=args.genomes)
            genomes = Population(config, 1, start=start_genome(15, 2)).ask()
        else:
            genomes = grown_population(args.genomes, 1, 10.0)[0]
        report[state] = {
            k: round(v, 1) for k, v in measure(genomes, envs, args.ticks, args.every, args.repeats).items()
        }
        print(state, json.dumps(report[state]), flush=True)
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
