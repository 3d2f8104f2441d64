"""The whole noise-free bug zoo (WF, Com, Com1, Bug2, Alg1, Alg2, I-Bug 2) on the 209 kim mazes: speed.

    .venv/bin/python benchmarks/bug_zoo_kim209.py [--envs DIR] [--repeats 2]

One batch of 7 x 209 robots (ibug_controller.bugs.run_bugs, I-Bug's episode settings and walls, no
trajectories), after a warm-up run on 3 mazes (numba compilation or cache load, reported separately).
Baseline measured in the same run: I-Bug 2 alone (`run_ibug`) on the same mazes, so `ratio_to_7_ibug` is the
zoo's wall time against seven I-Bug batches. Prints the noise-free table (success and median ratio against
the study) and one JSON object. Target (issue 21): under 2 minutes on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
KIM = REPO.parent / "shared" / "datasets" / "kim209"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=Path, default=KIM / "envs")
    parser.add_argument("--astar", type=Path, default=KIM / "astar_lengths.txt")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)

    from footbot_sim.envset import load_environment_set, read_astar_file
    from ibug_controller.bugs.outputs import markdown, summarize
    from ibug_controller.bugs.runner import run_bugs
    from ibug_controller.runner import run_ibug

    envs = load_environment_set([str(args.envs)])
    astar = read_astar_file(args.astar, len(envs))
    started = time.perf_counter()
    run_bugs(envs[:3], time_limit_ticks=50, astar_lengths_m=astar[:3], record_trajectories=False)
    warmup_s = time.perf_counter() - started

    zoo_s, ibug_s = [], []
    runs = None
    for _ in range(args.repeats):
        started = time.perf_counter()
        runs = run_bugs(envs, astar_lengths_m=astar, record_trajectories=False)
        zoo_s.append(time.perf_counter() - started)
        started = time.perf_counter()
        run_ibug(envs, None, success_radius_m=1.0, time_limit_ticks=3000, astar_lengths_m=astar, render=False)
        ibug_s.append(time.perf_counter() - started)
    assert runs is not None
    summary = summarize(runs)
    print(markdown(summary), end="")
    result = {
        "n_envs": len(envs),
        "robots": len(runs.rows),
        "robot_steps": runs.robot_steps,
        "warmup_s": round(warmup_s, 2),
        "zoo_wall_s_median": round(statistics.median(zoo_s), 2),
        "zoo_wall_s": [round(s, 2) for s in zoo_s],
        "robot_steps_per_s": round(runs.robot_steps / statistics.median(zoo_s)),
        "baseline_ibug_wall_s_median": round(statistics.median(ibug_s), 2),
        "ratio_to_7_ibug": round(statistics.median(zoo_s) / (7 * statistics.median(ibug_s)), 3),
        "target_s": 120,
        "success": {e["algorithm"]: round(e["success_rate"], 4) for e in summary["results"]},
        "median_ratio_study": {
            e["algorithm"]: round(e["ratio_study"]["median"], 3) for e in summary["results"]
        },
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
