"""The paper's I-Bug experiment on the 209 kim environments: fidelity figures and speed.

    .venv/bin/python benchmarks/ibug_kim209.py [--envs DIR] [--repeats 3] [--out DIR]

Prints success, trajectory/A* mean and median against the paper, per-environment agreement with the
original's 14 failures and its per-environment ratios, then the wall time of the whole batch (median of
--repeats) against a baseline measured in the same run: the engine alone on the same robots with a zero
command (sensing and stepping, no controller), so the ratio is the controller's overhead.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
KIM = REPO.parent / "shared" / "datasets" / "kim209"


class StandStill:
    """Baseline policy: zero wheel speeds, so every tick is pure engine work (step + 24-ray sensing)."""

    def reset(self, n: int) -> int:
        return n

    def act(self, pstate: int, obs: object) -> tuple[int, np.ndarray]:
        return pstate, np.zeros((pstate, 2))


class Timed:
    """Wraps a policy and sums the time spent in act(), to separate controller and engine cost."""

    def __init__(self, policy: object) -> None:
        self.policy = policy
        self.seconds = 0.0

    def reset(self, n: int) -> object:
        return self.policy.reset(n)

    def act(self, pstate: object, obs: object) -> tuple[object, np.ndarray]:
        started = time.perf_counter()
        out = self.policy.act(pstate, obs)
        self.seconds += time.perf_counter() - started
        return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=Path, default=KIM / "envs")
    parser.add_argument("--ratios", type=Path, default=KIM / "ibug_ratios.txt")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None, help="also write the experiment files here")
    args = parser.parse_args(argv)

    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.envset import environment_files
    from footbot_sim.episode import run_episodes
    from footbot_sim.experiment import run_experiment
    from footbot_sim.experiment_io import write_experiment_run
    from footbot_sim.sensors import IBUG_24
    from footbot_sim.world import WorldBatch
    from ibug_controller.fidelity import compare, format_report, read_ratios
    from ibug_controller.ibug import IBugPolicy

    envs = [load_environment(p) for p in environment_files([str(args.envs)])]
    params = EpisodeParams(max_wheel_cm_s=None)  # 300 s, 1 m stop radius, no wheel clamp (I-Bug bridge)
    n = len(envs)

    # Warm-up: numba loads (or compiles) every kernel once, outside the timings.
    warm = EpisodeParams(time_limit_ticks=5, max_wheel_cm_s=None)
    run_episodes(WorldBatch.from_environments(envs[:2]), IBUG_24, warm, IBugPolicy(IBUG_24), np.arange(2))

    started = time.perf_counter()
    files = args.out is not None
    run = run_experiment(envs, IBugPolicy(IBUG_24), IBUG_24, params, label="ibug2", record_trajectories=files)
    summary = write_experiment_run(args.out, run, write_trajectories=files, render=files)
    experiment_s = time.perf_counter() - started

    # Speed: the same batch with I-Bug and with the engine alone, interleaved so load changes hit both.
    worlds = WorldBatch.from_environments(envs)
    ibug_times: list[float] = []
    base_times: list[float] = []
    act_times: list[float] = []
    for _ in range(args.repeats):
        timed = Timed(IBugPolicy(IBUG_24))
        started = time.perf_counter()
        res = run_episodes(worlds, IBUG_24, params, timed, np.arange(n))
        ibug_times.append(time.perf_counter() - started)
        act_times.append(timed.seconds)
        started = time.perf_counter()
        run_episodes(worlds, IBUG_24, params, StandStill(), np.arange(n))
        base_times.append(time.perf_counter() - started)
    batch_ticks = int(res.steps.max())

    fidelity = compare(summary["per_env"], read_ratios(args.ratios) if args.ratios.is_file() else None)
    print(f"I-Bug 2 on {n} environments from {args.envs}")
    print(format_report(fidelity))
    print(f"collided              {summary['n_collided']} environments (contact never stops a bug run)")
    ibug_s = statistics.median(ibug_times)
    base_s = statistics.median(base_times)
    print(f"experiment wall time  {experiment_s:.2f} s (A* of every environment, simulation, files)")
    print(
        f"I-Bug batch           median {ibug_s:.2f} s of {args.repeats} ({n} robots x {batch_ticks} ticks, "
        f"{1e3 * ibug_s / batch_ticks:.2f} ms per tick)"
    )
    print(
        f"baseline engine only  median {base_s:.2f} s of {args.repeats} ({n} robots x "
        f"{params.time_limit_ticks} ticks, zero command: stepping and 24-ray sensing only)"
    )
    act_s = statistics.median(act_times)
    print(f"  of which I-Bug act  median {act_s:.2f} s ({1e3 * act_s / batch_ticks:.3f} ms per tick)")
    print(
        f"ratio                 I-Bug batch / engine-only batch = {ibug_s / base_s:.2f}; "
        f"controller share of the I-Bug batch = {act_s / ibug_s:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
