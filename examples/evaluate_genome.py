"""Evaluate an evolved genome on mazes: success rate and trajectory / A*, the paper's test metrics.

.venv/bin/python examples/evaluate_genome.py GENOME [--mazes N]
e.g. examples/evaluate_genome.py ../shared/genomes/bearing_neat_gru/g1 --mazes 20
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    """Evaluate the genome on generated mazes and print the paper's metrics."""
    parser = argparse.ArgumentParser(description="evaluate a genome on generated mazes")
    parser.add_argument("genome", type=Path, help="genome file (original text or neatnav JSON)")
    parser.add_argument("--mazes", type=int, default=20, help="generated mazes (seeds 0 .. N-1)")
    args = parser.parse_args(argv)

    from footbot_sim.astar import astar_original_m

    from footbot_sim import EVOLVED_12, EpisodeParams, WorldBatch, generate_environment, run_episodes
    from neatgru_controller import GenomePolicy, load_genome

    genome = load_genome(args.genome)
    envs = [generate_environment(seed) for seed in range(args.mazes)]
    worlds = WorldBatch.from_environments(envs)
    # Robot i runs network 0 (the only genome) in maze i, with the paper's bearing-task inputs.
    policy = GenomePolicy.from_genomes([genome], np.zeros(len(envs), dtype=np.int32), "bearing")
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=3000)  # the test protocol: 1 m, 300 s
    results = run_episodes(worlds, EVOLVED_12, params, policy, np.arange(len(envs)))
    astar = np.array([astar_original_m(env) for env in envs])
    ratio = (results.path_length_m + 1.0) / astar
    print(
        f"{args.genome.name}: success {100 * results.success.mean():.1f} % of {len(envs)} mazes, "
        f"trajectory/A* mean {ratio.mean():.3f}, median {np.median(ratio):.3f}, "
        f"crashed {results.collided.sum()}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
