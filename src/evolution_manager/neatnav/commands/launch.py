"""`neatnav launch`: one episode with the simulator and a controller as separate ROS 2 processes.

    neatnav launch --env F --controller genome:G|ibug [--record run.mcap] [--lockstep (default) | --rate K]

At start it prints (stderr) the ROS_DOMAIN_ID, topics and services, so that `ros2 topic echo` or a Foxglove
bridge can attach while it runs, then a progress line (tick, distance to the goal); at the end the outcome
as one JSON line on stdout (see evolution_manager.ros.launch). Exit status 0 when the episode ended, 1 on a
timeout.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from neatnav.argtypes import domain_id, positive_float, ros_name, time_limit_ticks, timeout_s


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, type=Path, help="environment file (JSON or original PNG)")
    parser.add_argument(
        "--controller",
        required=True,
        help="genome:FILE[@bearing|@no-bearing] (original text or JSON genome), ibug, or a bug algorithm "
        "of the zoo: wf, com, com1, bug2, alg1, alg2, ibug2 (the ibug node's `algorithm` parameter)",
    )
    parser.add_argument(
        "--record", type=Path, default=None, help="write the episode to this MCAP bag (a new file)"
    )
    parser.add_argument("--overwrite", action="store_true", help="let --record replace an existing file")
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument(
        "--lockstep",
        action="store_true",
        help="step once per command, as fast as the loop goes (the default)",
    )
    pace.add_argument(
        "--rate",
        type=positive_float,
        default=None,
        help="real time instead of lockstep, scaled by this factor (1 = 10 Hz)",
    )
    parser.add_argument("--robot", type=ros_name, default="bot0", help="robot name (topic prefix)")
    parser.add_argument(
        "--sensor-source",
        choices=("scan", "status"),
        default="scan",
        help="controller reads proximity from the LaserScan (float32) or status (exact)",
    )
    parser.add_argument(
        "--time-limit-ticks",
        dest="time_limit",
        type=time_limit_ticks,
        default=3000,
        metavar="N",
        help="episode length limit in 0.1 s ticks, at most 36000",
    )
    parser.add_argument(
        "--timeout", type=timeout_s, default=600.0, help="give up after this many seconds (at most a week)"
    )
    parser.add_argument(
        "--domain-id", type=domain_id, default=None, help="ROS_DOMAIN_ID, 0..232 (default: from the pid)"
    )
    parser.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a temp dir)")


def announce(info: dict[str, Any], stream: TextIO = sys.stderr) -> None:
    """What a user needs to attach ROS tools to the running episode."""
    domain = info["domain_id"]
    print(
        f"neatnav launch: ROS_DOMAIN_ID={domain} (attach with: export ROS_DOMAIN_ID={domain} "
        "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)",
        file=stream,
    )
    print(f"  topics:   {' '.join(info['topics'])}", file=stream)
    print(f"  services: {' '.join(info['services'])}", file=stream)
    print(f"  node logs: {info['log_dir']}", file=stream, flush=True)


class ProgressLine:
    """tick and distance to the goal: rewritten in place on a terminal, a line every few seconds elsewhere."""

    def __init__(self, stream: TextIO = sys.stderr, every_s: float | None = None) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.every_s = every_s if every_s is not None else (0.1 if self.tty else 5.0)
        self.last = float("-inf")

    def __call__(self, status: dict[str, Any]) -> None:
        """Show the episode status (tick, distance to the goal) when a line is due."""
        now = time.monotonic()
        if now - self.last < self.every_s and not status.get("done"):
            return
        self.last = now
        text = (
            f"tick {status['tick']:5d}  sim {status['tick'] / 10:6.1f} s  "
            f"distance to goal {status['distance_m']:6.2f} m"
        )
        if status.get("done"):
            text += "  " + ("reached the goal" if status.get("success") else "time limit")
        end = "\n" if status.get("done") or not self.tty else ""
        print(("\r" if self.tty else "") + text, end=end, file=self.stream, flush=True)


def run(args: argparse.Namespace) -> int:
    from evolution_manager.ros.launch import launch_episode

    if args.record is not None and (args.record.exists() or args.record.is_symlink()) and not args.overwrite:
        raise ValueError(f"--record: {args.record} exists (give --overwrite to replace it, or another name)")
    if args.record is not None and args.record.exists() and not args.record.is_file():
        raise ValueError(f"--record: {args.record} is not a regular file")
    lockstep = args.rate is None
    report = launch_episode(
        args.env,
        args.controller,
        record=args.record,
        lockstep=lockstep,
        rate=1.0 if lockstep else args.rate,
        robot=args.robot,
        sensor_source=args.sensor_source,
        time_limit_ticks=args.time_limit,
        timeout_s=args.timeout,
        domain_id=args.domain_id,
        log_dir=args.log_dir,
        announce=announce,
        progress=ProgressLine(),
    )
    print(json.dumps(report, sort_keys=True))
    if report.get("dropped_ticks"):
        lost = ", ".join(f"{topic} {n}" for topic, n in report["dropped_ticks"].items())
        print(f"neatnav launch: warning: the bag misses ticks ({lost})", file=sys.stderr)
    return 1 if report["timed_out"] else 0
