"""Run the I-Bug 2 baseline on four mazes as one batch and print how it did.

.venv/bin/python examples/ibug_four_mazes.py [MAZE.png ...]     (default: four generated mazes)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    """Run I-Bug on the mazes (or four generated ones) and print each outcome."""
    parser = argparse.ArgumentParser(description="I-Bug 2 on four mazes")
    parser.add_argument("mazes", nargs="*", type=Path, help="maze files, PNG or JSON (default: generated)")
    args = parser.parse_args(argv)

    from footbot_sim.astar import astar_original_m

    from footbot_sim import (
        IBUG_24,
        EpisodeParams,
        WorldBatch,
        generate_environment,
        load_environment,
        run_episodes,
    )
    from ibug_controller import IBugPolicy

    envs = [load_environment(path) for path in args.mazes] or [generate_environment(s) for s in range(4)]
    worlds = WorldBatch.from_environments(envs)
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=3000)  # 1 m goal radius, 300 s
    # One robot per maze; the policy carries its own settings (I-Bug's wheels are never clamped).
    results = run_episodes(worlds, IBUG_24, params, IBugPolicy(), np.arange(len(envs)))
    for i, env in enumerate(envs):
        ratio = (results.path_length_m[i] + 1.0) / astar_original_m(env)  # the paper's trajectory / A*
        outcome = "reached the goal" if results.success[i] else "did not reach the goal"
        print(f"{env.name}: {outcome} in {results.steps[i] / 10:.1f} s, trajectory/A* {ratio:.2f}")
    print(f"success {results.success.sum()}/{len(envs)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
