"""Env-steps/s of the batched Gymnasium vector environment against `gymnasium.vector.SyncVectorEnv`.

    .venv/bin/python benchmarks/gym_vector_env.py [--envs 1000] [--seconds 5] [--repeats 3]

Both sides run `neatnav/FootbotMaze-v0` (one generated maze, EVOLVED_12 sensors, 300 s episodes) with
`--envs` environments and uniform random actions (`action_space.sample()`, seeded), autoreset on, in this
one process: the vector env (`make_vec(..., vectorization_mode="vector_entry_point")`, one batched engine
call per step) and the same count of single environments in a `SyncVectorEnv` (`vectorization_mode="sync"`).
Each side steps for about `--seconds` per repeat after a warm-up; we report the median env-steps/s of the
repeats and their ratio, as one JSON object. Targets (issue 12): >= 300k env-steps/s and >= 50x Sync.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import evolution_manager.gym  # noqa: F401  (registers the environments)
import gymnasium

ENV_ID = "neatnav/FootbotMaze-v0"


def steps_per_s(envs: Any, seconds: float, repeats: int) -> list[float]:
    """Env-steps/s of `repeats` timed runs of about `seconds` each (random actions)."""
    envs.reset(seed=0)
    envs.action_space.seed(0)
    for _ in range(3):  # warm-up: numba kernels compiled and caches filled before timing
        envs.step(envs.action_space.sample())
    rates = []
    for _ in range(repeats):
        steps = 0
        started = time.perf_counter()
        while (elapsed := time.perf_counter() - started) < seconds:
            envs.step(envs.action_space.sample())
            steps += 1
        rates.append(steps * envs.num_envs / elapsed)
    return rates


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=1000, help="environments on each side (default 1000)")
    parser.add_argument("--seconds", type=float, default=5.0, help="timed seconds per repeat (default 5)")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per side (default 3)")
    args = parser.parse_args()
    vector = gymnasium.make_vec(ENV_ID, num_envs=args.envs, vectorization_mode="vector_entry_point")
    sync = gymnasium.make_vec(ENV_ID, num_envs=args.envs, vectorization_mode="sync")
    vector_rates = steps_per_s(vector, args.seconds, args.repeats)
    sync_rates = steps_per_s(sync, args.seconds, args.repeats)
    vector_median, sync_median = statistics.median(vector_rates), statistics.median(sync_rates)
    print(
        json.dumps(
            {
                "envs": args.envs,
                "vector_env_steps_per_s": round(vector_median),
                "sync_vector_env_steps_per_s": round(sync_median),
                "ratio": round(vector_median / sync_median, 1),
                "vector_repeats": [round(r) for r in vector_rates],
                "sync_repeats": [round(r) for r in sync_rates],
                "vector_class": type(vector.unwrapped).__name__,
                "sync_class": type(sync.unwrapped).__name__,
            },
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
