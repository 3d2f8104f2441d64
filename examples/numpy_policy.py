"""Your own controller, a numpy function, driving many robots at once in the batched engine.

.venv/bin/python examples/numpy_policy.py [--mazes 100]
"""

from __future__ import annotations

import argparse

import numpy as np


def seek_goal(obs):
    """Steer towards the goal bearing; turn left on the spot when a front ray sees a wall.

    `obs` holds one row per robot (footbot_sim.Observation): proximity [N, 12] in m (0 = nothing seen),
    range_cm and bearing (rad, CCW positive). Returns (left, right) wheel speeds in cm/s, shape [N, 2].
    """
    turn = 20.0 * np.clip(obs.bearing, -1.0, 1.0)
    left, right = 25.0 - turn, 25.0 + turn
    blocked = (obs.proximity[:, [0, 11]] > 0).any(axis=1)  # the rays at +-15 degrees
    left = np.where(blocked, -15.0, left)
    right = np.where(blocked, 15.0, right)
    return np.column_stack([left, right])


def main(argv: list[str] | None = None) -> int:
    """Run `seek_goal` on generated mazes, one robot each, in one batch."""
    parser = argparse.ArgumentParser(description="a numpy-function policy on generated mazes")
    parser.add_argument("--mazes", type=int, default=100, help="generated mazes, one robot each")
    args = parser.parse_args(argv)

    from footbot_sim import (
        EVOLVED_12,
        EpisodeParams,
        FunctionPolicy,
        WorldBatch,
        generate_environment,
        run_episodes,
    )

    envs = [generate_environment(seed) for seed in range(args.mazes)]
    worlds = WorldBatch.from_environments(envs)
    policy = FunctionPolicy(seek_goal)  # any function of the observations returning wheel speeds
    results = run_episodes(worlds, EVOLVED_12, EpisodeParams(), policy, np.arange(len(envs)))
    print(
        f"seek_goal: success {results.success.sum()}/{len(envs)}, crashed {results.collided.sum()}, "
        f"median path {np.median(results.path_length_m):.1f} m"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
