"""`neatnav launch`: one episode with the simulator and a controller as separate ROS 2 processes.

    neatnav launch --env F --controller genome:G|ibug [--record run.mcap] [--lockstep | --rate K]

Prints the outcome as JSON (see evolution_manager.ros.launch). Exit status 0 when the episode ended,
1 on a timeout.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, type=Path, help="environment file (JSON or original PNG)")
    parser.add_argument("--controller", required=True,
                        help="genome:FILE[@bearing|@no-bearing] (original text or JSON genome) or ibug")
    parser.add_argument("--record", type=Path, default=None, help="write the episode to this MCAP bag")
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument("--lockstep", action="store_true", help="step once per command (as fast as possible)")
    pace.add_argument("--rate", type=float, default=1.0, help="real-time factor (1 = 10 Hz)")
    parser.add_argument("--robot", default="bot0", help="robot name (topic prefix)")
    parser.add_argument("--sensor-source", choices=("scan", "status"), default="scan",
                        help="controller reads proximity from the LaserScan (float32) or status (exact)")
    parser.add_argument("--time-limit", type=int, default=3000, help="episode length limit in ticks")
    parser.add_argument("--timeout", type=float, default=600.0, help="give up after this many seconds")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: from the pid)")
    parser.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a temp dir)")


def run(args: argparse.Namespace) -> int:
    from evolution_manager.ros.launch import launch_episode

    report = launch_episode(
        args.env, args.controller, record=args.record, lockstep=args.lockstep, rate=args.rate,
        robot=args.robot, sensor_source=args.sensor_source, time_limit_ticks=args.time_limit,
        timeout_s=args.timeout, domain_id=args.domain_id, log_dir=args.log_dir,
    )
    print(json.dumps(report, sort_keys=True))
    return 1 if report["timed_out"] else 0
