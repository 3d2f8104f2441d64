"""`neatnav launch`: one episode with the simulator and a controller as separate ROS 2 processes.

    neatnav launch --env F --controller genome:G|ibug [--record run.mcap] [--lockstep | --rate K]

The simulator and the controller run as their own processes (`python -m <pkg>.nodes.<node>`, the same code
as the console scripts), on loopback and on a domain id of their own. This process resets the episode,
follows `status` until the episode ends (recording every topic with --record), prints the outcome as JSON
and stops both nodes cleanly (SIGINT, then wait). Exit status 0 when the episode ended, 1 on a timeout.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

IBUG = "ibug"


class CliError(ValueError):
    """Printed by the CLI as one line (a ValueError, like every user-facing error)."""


@dataclass
class ControllerSpec:
    kind: str                  # "genome" or "ibug"
    genome: Path | None = None
    task_io: str = "bearing"

    @property
    def sensors(self) -> str:
        if self.kind == IBUG:
            return "ibug_24"
        return "evolved_12" if self.task_io == "bearing" else "range_only"


def parse_controller(text: str) -> ControllerSpec:
    if text == IBUG:
        return ControllerSpec(IBUG)
    kind, _, rest = text.partition(":")
    if kind == "genome" and rest:
        path, _, task_io = rest.partition("@")
        genome = Path(path)
        if not genome.is_file():
            raise FileNotFoundError(f"--controller: genome file {genome} does not exist")
        return ControllerSpec("genome", genome, task_io or "bearing")
    raise ValueError(f"--controller: expected 'genome:FILE[@bearing|@no-bearing]' or 'ibug', got {text!r}")


def ros_environment(domain_id: int) -> dict[str, str]:
    """Child environment: loopback discovery, our domain id, the rmw the venv ships."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")  # see footbot_sim.nodes.common
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def default_domain_id() -> int:
    """The caller's ROS_DOMAIN_ID, else one derived from our pid (keeps parallel runs apart)."""
    value = os.environ.get("ROS_DOMAIN_ID", "")
    return int(value) if value.isdigit() else 10 + os.getpid() % 90


def _die_with_parent() -> None:
    # Linux: the node gets SIGTERM if the launcher dies (even by SIGKILL), so nothing is left running.
    with contextlib.suppress(OSError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


def start_node(module: str, params: dict[str, Any], domain_id: int, log_path: Path | None = None,
               ros_args: Sequence[str] = ()) -> subprocess.Popen[bytes]:
    """Start `python -m module --ros-args -p k:=v ...` as a child process."""
    args = [sys.executable, "-m", module, "--ros-args", *ros_args]
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{key}:={text}"]
    output = open(log_path, "wb") if log_path is not None else subprocess.DEVNULL  # noqa: SIM115
    try:
        return subprocess.Popen(args, env=ros_environment(domain_id), stdout=output, stderr=subprocess.STDOUT,
                                preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
    finally:
        if log_path is not None:
            output.close()  # type: ignore[union-attr]  # the child holds its own copy


def stop_node(process: subprocess.Popen[bytes], timeout_s: float = 5.0) -> int:
    """SIGINT, wait; escalate to SIGTERM then SIGKILL only if the node does not exit."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            return process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            process.terminate()
            try:
                return process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                process.kill()
    return process.wait()


def simulator_params(env: Path, sensors: str, lockstep: bool, rate: float, robot: str, clamp: bool,
                     time_limit_ticks: int) -> dict[str, Any]:
    return {
        "environment": str(env), "sensors": sensors, "lockstep": lockstep, "real_time_factor": float(rate),
        "robot_name": robot, "max_wheel_cm_s": 34.35 if clamp else -1.0, "autostart": False,
        "time_limit_ticks": int(time_limit_ticks),
    }


def controller_node(spec: ControllerSpec, robot: str, source: str = "scan") -> tuple[str, dict[str, Any]]:
    if spec.kind == IBUG:
        return "ibug_controller.nodes.ibug_node", {"robot_name": robot, "sensor_source": source}
    return "neatgru_controller.nodes.genome_controller_node", {
        "genome": str(spec.genome), "task_io": spec.task_io, "robot_name": robot, "sensor_source": source,
    }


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
    if not args.env.is_file():
        raise FileNotFoundError(f"--env: environment file {args.env} does not exist")
    spec = parse_controller(args.controller)
    domain_id = args.domain_id if args.domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain_id))   # this process joins the same domain
    # Node output always goes to files, so that a node that fails can be explained in one line.
    log_dir: Path = args.log_dir or Path(tempfile.mkdtemp(prefix="neatnav_launch_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    sim = start_node("footbot_sim.nodes.simulator_node",
                     simulator_params(args.env, spec.sensors, args.lockstep, args.rate, args.robot,
                                      clamp=spec.kind != IBUG, time_limit_ticks=args.time_limit),
                     domain_id, log_dir / "simulator.log")
    module, params = controller_node(spec, args.robot, args.sensor_source)
    ctl = start_node(module, params, domain_id, log_dir / "controller.log")

    def check() -> None:
        for name, process in (("simulator", sim), ("controller", ctl)):
            if process.poll() is not None:
                log = log_dir / f"{name}.log"
                lines = log.read_text(errors="replace").strip().splitlines() if log.is_file() else []
                last = lines[-1] if lines else "no output"
                status = process.returncode
                raise CliError(f"the {name} node exited with status {status}: {last} (log: {log})")

    try:
        outcome = _watch(args, spec, domain_id, check)
    finally:
        codes = {"simulator": stop_node(sim), "controller": stop_node(ctl)}
    report = {
        "env": str(args.env), "controller": args.controller, "lockstep": bool(args.lockstep),
        "domain_id": domain_id, "wall_s": round(outcome.wall_s, 3), "timed_out": outcome.timed_out,
        "status": outcome.status, "exit_codes": codes,
        "record": str(args.record) if args.record else None, "recorded_messages": outcome.recorded_messages,
    }
    print(json.dumps(report, sort_keys=True))
    return 1 if outcome.timed_out else 0


def _watch(args: argparse.Namespace, spec: ControllerSpec, domain_id: int, check: Any) -> Any:
    import rclpy

    from evolution_manager.bag import EpisodeRecorder
    from evolution_manager.nodes.episode_launcher import watch_episode

    recorder = None
    if args.record is not None:
        recorder = EpisodeRecorder(args.record, environment_file=args.env, metadata={
            "env_name": args.env.stem, "controller": args.controller, "sensors": spec.sensors,
            "robot": args.robot, "lockstep": str(bool(args.lockstep)), "domain_id": str(domain_id),
            "started_unix_s": f"{time.time():.3f}",
        })
    rclpy.init(args=[])
    try:
        return watch_episode(args.robot, recorder, timeout_s=float(args.timeout), check=check)
    finally:
        if recorder is not None:
            recorder.close()
        rclpy.try_shutdown()
