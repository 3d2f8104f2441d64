"""`neatnav replay BAG.mcap --out F.png | --publish`: draw a recorded episode, or play it back over ROS.

`--out` draws the recorded trajectory over its environment (evolution_manager.ros.replay); `--publish`
sends every recorded message again, as recorded (CDR bytes), at its recorded pace (`--speed` scales it).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path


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
        from evolution_manager.ros.replay import render

        print(render(args.bag, args.out))
        return 0
    if not args.speed > 0:
        raise ValueError(f"--speed: must be > 0, got {args.speed}")
    from evolution_manager.ros.bag import read_bag
    from evolution_manager.ros.bag_player import play_bag
    from evolution_manager.ros.processes import default_domain_id, ros_environment

    domain = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain))
    count = play_bag(read_bag(args.bag), speed=float(args.speed))
    print(f"published {count} messages from {args.bag} on ROS_DOMAIN_ID {domain}")
    return 0
