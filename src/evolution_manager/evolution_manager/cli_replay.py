"""`neatnav replay BAG.mcap --out F.png | --publish`: draw a recorded episode, or play it back over ROS.

The trajectory is the recorded `pose` topic (one pose per tick; a frame resent to a late listener counts
once); the environment comes from the bag itself (attachment, else the recorded path). `--publish` sends
every recorded message again, as recorded (CDR bytes), at its recorded pace (`--speed` scales it).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from evolution_manager.bag import EpisodeBag, environment_from_bag, read_bag


def bag_trajectory(bag: EpisodeBag) -> np.ndarray:
    """float64 [T, 2]: (x, y) per tick of the recorded episode, in tick order."""
    by_tick: dict[int, tuple[float, float]] = {}
    for item in bag.topic("pose"):
        stamp = item.message.header.stamp
        tick = int(round((stamp.sec * 1_000_000_000 + stamp.nanosec) / 100_000_000))
        by_tick.setdefault(tick, (float(item.message.pose.position.x), float(item.message.pose.position.y)))
    if not by_tick:
        raise ValueError(f"{bag.path}: no messages on a 'pose' topic, nothing to draw")
    return np.array([by_tick[t] for t in sorted(by_tick)], dtype=np.float64)


def final_status(bag: EpisodeBag) -> dict[str, object] | None:
    import json

    statuses = bag.topic("status")
    return json.loads(statuses[-1].message.data) if statuses else None


def render(bag_path: Path, out_png: Path) -> Path:
    from footbot_sim.render import save_environment_png

    bag = read_bag(bag_path)
    env = environment_from_bag(bag)
    xy = bag_trajectory(bag)
    status = final_status(bag) or {}
    label = "killed mid-episode" if bag.truncated else ("success" if status.get("success") else "failure")
    title = f"{env.name}: {len(xy) - 1} ticks, {label}"
    out_png.parent.mkdir(parents=True, exist_ok=True)
    return save_environment_png(env, out_png, [xy], title=title, failed=not bool(status.get("success")))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="an MCAP episode bag (neatnav launch --record)")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--out", type=Path, help="render the trajectory over its environment to this PNG")
    mode.add_argument("--publish", action="store_true", help="republish the recorded topics at their pace")
    parser.add_argument("--speed", type=float, default=1.0, help="playback speed factor for --publish")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID for --publish")


def run(args: argparse.Namespace) -> int:
    if not args.bag.is_file():
        raise FileNotFoundError(f"{args.bag}: no such bag")
    if args.out is not None:
        print(render(args.bag, args.out))
        return 0
    if not args.speed > 0:
        raise ValueError(f"--speed: must be > 0, got {args.speed}")
    import os

    from evolution_manager.cli_launch import default_domain_id, ros_environment
    from evolution_manager.nodes.bag_player import play_bag

    domain = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain))
    count = play_bag(read_bag(args.bag), speed=float(args.speed))
    print(f"published {count} messages from {args.bag} on ROS_DOMAIN_ID {domain}")
    return 0
