"""Replay an episode bag (`neatnav launch --record ep.mcap`): its topics, outcome and a trajectory picture.

    .venv/bin/python examples/replay_bag.py ep.mcap [--out ep.png]
To republish it over ROS 2 instead: `neatnav replay ep.mcap --publish`.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    """Print a bag's topics and outcome; draw it with --out."""
    parser = argparse.ArgumentParser(description="read and draw an MCAP episode bag")
    parser.add_argument("bag", type=Path, help="MCAP bag written by `neatnav launch --record`")
    parser.add_argument("--out", type=Path, help="PNG of the trajectory over the maze (default: none)")
    args = parser.parse_args(argv)

    from evolution_manager.ros.bag import environment_from_bag, read_bag
    from evolution_manager.ros.replay import bag_trajectory, final_status, render

    bag = read_bag(args.bag)  # plain Python (mcap + CDR decoding): no ROS 2 process is started
    counts = Counter(message.topic for message in bag.messages)
    for topic, count in sorted(counts.items()):
        print(f"{topic}: {count} messages")
    env = environment_from_bag(bag)  # the maze travels inside the bag
    xy = bag_trajectory(bag)  # (x, y) in m, one row per tick
    status = final_status(bag) or {}
    path_m = float(status.get("path_length_m", "nan"))
    print(
        f"{env.name}: {len(xy) - 1} ticks, success {status.get('success')}, path {path_m:.2f} m, "
        f"truncated recording {bag.truncated}"
    )
    if args.out:
        print(f"wrote {render(args.bag, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
