"""CPU ns per robot-tick of a bearing NEAT-GRU training evaluation on the per-tick path, on any tree.

    .venv/bin/python benchmarks/per_tick_cost.py [--ticks 3000]

Uses only APIs that the tree before the whole-episode kernel (a4d697e) has too, so the same script gives the
"before" row of README's cost table on an old checkout:

    git worktree add /tmp/base a4d697e
    PYTHONPATH=/tmp/base/src/footbot_sim:/tmp/base/src/neatgru_controller:/tmp/base/src/evolution_manager:\\
    /tmp/base/src/ibug_controller NUMBA_CACHE_DIR=/tmp/base_cache .venv/bin/python benchmarks/per_tick_cost.py

150 genomes x the first 10 kim mazes, start genomes (early) and grown to ~10 hidden/GRU nodes (complex), one
numba thread, CPU seconds of this process (medians of 3). `outcomes` is a digest of steps, path lengths and
final distances: equal digests on two trees mean the same outcomes, bit for bit. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

KIM = Path(__file__).resolve().parent.parent.parent / "shared" / "datasets" / "kim209" / "envs"


def main(argv: list[str] | None = None) -> int:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.envset import environment_files
    from footbot_sim.episode import run_episodes
    from footbot_sim.world import WorldBatch
    from neatgru_controller.policy import GenomePolicy
    from neatgru_controller.task_io import task_io
    from neatnav.bench.evolve import grown_population

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs-dir", type=Path, default=KIM)
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    envs = [load_environment(p) for p in environment_files([args.envs_dir])][:10]
    worlds = WorldBatch.from_environments(envs)
    sensors = task_io("bearing").sensor_config
    params = EpisodeParams(success_radius_m=0.32, time_limit_ticks=args.ticks)
    net_index = np.repeat(np.arange(150, dtype=np.int32), len(envs))
    world_index = np.tile(np.arange(len(envs), dtype=np.int32), 150)
    report: dict[str, object] = {"ticks": args.ticks, "threads": 1}
    for state, hidden in (("early", 0.0), ("complex", 10.0)):
        genomes = grown_population(150, 1, hidden)[0]
        warm = GenomePolicy.from_genomes(genomes[:2], net_index[:16] % 2, "bearing")
        run_episodes(worlds, sensors, params, warm, world_index[:16])  # compile or load the cache
        seconds = []
        for _ in range(args.repeats):
            policy = GenomePolicy.from_genomes(genomes, net_index, "bearing")
            started = time.process_time()
            results = run_episodes(worlds, sensors, params, policy, world_index)
            seconds.append(time.process_time() - started)
        ticks = int(results.steps.sum())
        digest = hashlib.sha1(
            results.steps.tobytes() + results.path_length_m.tobytes() + results.final_distance_m.tobytes()
        ).hexdigest()[:12]
        report[state] = {
            "ns_per_robot_tick": round(statistics.median(seconds) / ticks * 1e9, 1),
            "robot_ticks": ticks,
            "outcomes": digest,
        }
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
