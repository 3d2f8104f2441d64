"""`neatnav launch`: one episode with the simulator and a controller as separate ROS 2 processes.

    neatnav launch --env F --genome G | --controller ibug [--record run.mcap]
        [--lockstep (default) | --rate K] [--time-limit-s S] [--params-file my_params.yaml]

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

from footbot_sim.constants import TICKS_PER_S

from neatnav.argtypes import existing_file, positive_float, ros_name, time_limit_ticks, timeout_s
from neatnav.errors import CliError
from neatnav.parsers import (
    add_deprecated,
    add_domain_id,
    add_genome,
    add_renamed,
    add_time_limit_s,
    deprecation,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, type=Path, help="environment file (JSON or original PNG)")
    who = parser.add_argument_group("the controller (one of them is required)").add_mutually_exclusive_group()
    add_genome(
        who, many=False, required=False, help_text="a genome file (original text or JSON) drives the robot"
    )
    who.add_argument(
        "--controller",
        help="a bug algorithm drives the robot: ibug (I-Bug 2), or one of the zoo: wf, com, com1, bug2, "
        "alg1, alg2, ibug2 (the ibug node's `algorithm` parameter)",
    )
    parser.add_argument(
        "--experiment",
        choices=("bearing", "no-bearing"),
        help="the genome's controller I/O (default: by its input count, 16 bearing, 2 no-bearing)",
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
    add_time_limit_s(parser, default=300.0, help_text="episode limit in seconds of sim time, at most 3600")
    add_deprecated(
        parser,
        "--time-limit-ticks",
        dest="time_limit",
        replacement="--time-limit-s S (seconds: N ticks = N / 10 s)",
        type=time_limit_ticks,
        convert=lambda ticks: ticks / TICKS_PER_S,
        metavar="N",
    )
    add_renamed(
        parser,
        "--timeout-s",
        "--timeout",
        dest="timeout",
        type=timeout_s,
        default=600.0,
        metavar="S",
        help="give up after this many seconds of wall time (at most a week)",
    )
    add_domain_id(parser)
    parser.add_argument(
        "--params-file",
        type=existing_file,
        metavar="YAML",
        help="your ROS 2 parameter file for the nodes (node names simulator, genome_controller, "
        "ibug_controller or /** over ros__parameters), read after footbot_sim's own files; the episode's "
        "own parameters (environment, sensors, pace, robot, time limit) stay as these options set them",
    )
    parser.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a temp dir)")


def controller_spec(args: argparse.Namespace) -> Any:
    """The ControllerSpec of --genome [--experiment] or --controller (`genome:FILE[@experiment]` is the
    deprecated spelling of --genome FILE [--experiment E])."""
    from evolution_manager.ros.launch import ControllerSpec, parse_controller
    from neatgru_controller.formats import load_genome
    from neatgru_controller.task_io import infer_task_io

    if args.controller is not None and args.controller.startswith("genome:"):
        old, new = "--controller genome:FILE[@EXPERIMENT]", "--genome FILE [--experiment E]"
        deprecation("neatnav launch", old, new)
        spec = parse_controller(args.controller)
        return ControllerSpec("genome", spec.genome, args.experiment or spec.experiment)
    if args.controller is not None:
        if args.experiment is not None:
            raise CliError("--experiment: only with --genome (a bug algorithm has no experiment I/O)")
        return parse_controller(args.controller)
    if args.genome is None:
        raise CliError("give --genome FILE or --controller ibug|wf|com|com1|bug2|alg1|alg2|ibug2")
    experiment = args.experiment
    if experiment is None:
        experiment = infer_task_io(len(load_genome(args.genome).input_ids), str(args.genome)).experiment
    return ControllerSpec("genome", args.genome, experiment)


def attach_line(command: str, domain: int) -> str:
    """The first line `launch` and `replay --publish` print: the domain, and how a ROS tool joins it."""
    return (
        f"neatnav {command}: ROS_DOMAIN_ID={domain} (attach with: export ROS_DOMAIN_ID={domain} "
        "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)"
    )


def announce(info: dict[str, Any], stream: TextIO = sys.stderr) -> None:
    """What a user needs to attach ROS tools to the running episode."""
    print(attach_line("launch", info["domain_id"]), file=stream)
    print(f"  topics:   {' '.join(info['topics'])}", file=stream)
    print(f"  services: {' '.join(info['services'])}", file=stream)
    print(f"  node logs: {info['log_dir']}", file=stream, flush=True)


class ThrottledLine:
    """A progress line: rewritten in place on a terminal (every 0.1 s), a line every 5 s elsewhere (logs)."""

    def __init__(self, stream: TextIO = sys.stderr, every_s: float | None = None) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.every_s = every_s if every_s is not None else (0.1 if self.tty else 5.0)
        self.last = float("-inf")

    def show(self, text: str, *, final: bool = False, force: bool = False) -> None:
        """Print `text` if a line is due (always when `final` or `force`); `final` ends the line."""
        now = time.monotonic()
        if now - self.last < self.every_s and not (final or force):
            return
        self.last = now
        end = "\n" if final or not self.tty else ""
        print(("\r" if self.tty else "") + text, end=end, file=self.stream, flush=True)


class ProgressLine(ThrottledLine):
    """tick and distance to the goal of the running episode."""

    def __call__(self, status: dict[str, Any]) -> None:
        """Show the episode status (tick, distance to the goal) when a line is due."""
        text = (
            f"tick {status['tick']:5d}  sim {status['tick'] / 10:6.1f} s  "
            f"distance to goal {status['distance_m']:6.2f} m"
        )
        if status.get("done"):
            text += "  " + ("reached the goal" if status.get("success") else "time limit")
        self.show(text, final=bool(status.get("done")))


def run(args: argparse.Namespace) -> int:
    from evolution_manager.ros.launch import launch_episode

    if args.record is not None and (args.record.exists() or args.record.is_symlink()) and not args.overwrite:
        raise ValueError(f"--record: {args.record} exists (give --overwrite to replace it, or another name)")
    if args.record is not None and args.record.exists() and not args.record.is_file():
        raise ValueError(f"--record: {args.record} is not a regular file")
    spec = controller_spec(args)
    lockstep = args.rate is None
    report = launch_episode(
        args.env,
        spec,
        record=args.record,
        lockstep=lockstep,
        rate=1.0 if lockstep else args.rate,
        robot=args.robot,
        sensor_source=args.sensor_source,
        time_limit_ticks=round(args.time_limit * TICKS_PER_S),
        timeout_s=args.timeout,
        domain_id=args.domain_id,
        log_dir=args.log_dir,
        announce=announce,
        progress=ProgressLine(),
        user_params=args.params_file,
    )
    print(json.dumps(report, sort_keys=True))
    if report.get("dropped_ticks"):
        lost = ", ".join(f"{topic} {n}" for topic, n in report["dropped_ticks"].items())
        print(f"neatnav launch: warning: the bag misses ticks ({lost})", file=sys.stderr)
    return 1 if report["timed_out"] else 0
