"""`neatnav replay BAG.mcap --out F.png | --publish`: draw a recorded episode, or play it back over ROS.

`--out` draws the recorded trajectory over its environment (evolution_manager.ros.replay); `--publish`
sends every recorded message again, as recorded (CDR bytes), at sim-time pace (the bag's log times are sim
time; `--rate` scales it: 2 = twice as fast).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from neatnav.argtypes import domain_id, positive_float


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="an MCAP episode bag (neatnav launch --record)")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--out", type=Path, metavar="PNG", help="render the trajectory over its environment to this PNG"
    )
    mode.add_argument(
        "--publish", action="store_true", help="republish the recorded topics at the episode's sim-time pace"
    )
    parser.add_argument(
        "--rate",
        "--speed",
        dest="rate",
        type=positive_float,
        default=1.0,
        metavar="FACTOR",
        help="--publish at this multiple of the sim-time pace (default 1)",
    )
    parser.add_argument(
        "--domain-id",
        type=domain_id,
        default=None,
        metavar="N",
        help="ROS_DOMAIN_ID for --publish, 0..232 (default: from the process id)",
    )


def run(args: argparse.Namespace) -> int:
    if not args.bag.is_file():
        raise FileNotFoundError(f"{args.bag}: no such bag")
    if args.out is not None:
        from evolution_manager.ros.replay import render

        print(render(args.bag, args.out))
        return 0
    from evolution_manager.ros.bag import read_bag
    from evolution_manager.ros.bag_player import play_bag
    from evolution_manager.ros.processes import default_domain_id, ros_environment

    domain = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain))
    count = play_bag(read_bag(args.bag), rate=float(args.rate))
    print(f"published {count} messages from {args.bag} on ROS_DOMAIN_ID {domain}")
    return 0
