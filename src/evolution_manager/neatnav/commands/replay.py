"""`neatnav replay BAG.mcap --out F.png | --publish`: draw a recorded episode, or play it back over ROS.

`--out` draws the recorded trajectory over its environment (evolution_manager.ros.replay); `--publish`
sends every recorded message again, as recorded (CDR bytes), at sim-time pace (the bag's log times are sim
time; `--rate` scales it: 2 = twice as fast). At start `--publish` prints (stderr) the ROS_DOMAIN_ID, the
topics and the clock mode, as `neatnav launch` does, then a progress line (messages sent, bag time).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, TextIO

from neatnav.argtypes import positive_float
from neatnav.commands.launch import ThrottledLine, attach_line
from neatnav.parsers import add_domain_id, check_out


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
    parser.add_argument("--overwrite", action="store_true", help="let --out replace an existing PNG")
    add_domain_id(parser, "the republished topics (--publish)")


def announce(bag: Any, domain: int, rate: float, stream: TextIO = sys.stderr) -> None:
    """What a user needs to attach ROS tools to the replay: domain, topics, clock mode."""
    topics = sorted({item.topic for item in bag.messages})
    print(attach_line("replay", domain), file=stream)
    print(f"  topics:   {' '.join(topics) or '(none)'}", file=stream)
    if "/clock" in topics:
        clock = "sim time: the bag's /clock is republished (run listeners with use_sim_time:=true)"
    else:
        clock = "no /clock in the bag: messages keep their recorded stamps"
    print(f"  clock:    {clock}; pace {rate:g} x the recorded sim time", file=stream)
    print("  waiting up to 10 s for a subscriber, then publishing", file=stream, flush=True)


class ReplayProgress(ThrottledLine):
    """Messages sent and bag time reached (always shown at the first and the last message)."""

    def __call__(self, sent: int, total: int, sim_s: float) -> None:
        """Show the progress when a line is due."""
        text = f"sent {sent:6d} / {total} messages  bag time {sim_s:7.1f} s"
        self.show(text, final=sent == total, force=sent == 0)


def run(args: argparse.Namespace) -> int:
    if not args.bag.is_file():
        raise FileNotFoundError(f"{args.bag}: no such bag")
    if args.out is not None:
        from evolution_manager.ros.replay import render

        check_out(args.out, args.overwrite, directory=False)
        print(render(args.bag, args.out))
        return 0
    from evolution_manager.ros.bag import read_bag
    from evolution_manager.ros.bag_player import play_bag
    from evolution_manager.ros.processes import default_domain_id, ros_environment

    domain = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain))
    bag = read_bag(args.bag)
    announce(bag, domain, float(args.rate))
    count = play_bag(bag, rate=float(args.rate), progress=ReplayProgress())
    print(f"published {count} messages from {args.bag} on ROS_DOMAIN_ID {domain}")
    return 0
