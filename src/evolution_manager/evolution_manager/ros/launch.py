"""One episode with the simulator and a controller as separate ROS 2 processes (`neatnav launch`).

The simulator and the controller run as their own processes (`python -m <pkg>.nodes.<node>`, the same code
as the console scripts), on loopback and on a domain id of their own. This process resets the episode,
follows `status` until the episode ends (recording every topic when asked), and stops both nodes cleanly
(SIGINT, then wait).
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from evolution_manager.ros.processes import default_domain_id, ros_environment, start_node, stop_node

IBUG = "ibug"


class NodeExitedError(ValueError):
    """A node of the episode exited early (the message names the node, its status and its log)."""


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


def launch_episode(env: Path, controller: str, *, record: Path | None = None, lockstep: bool = False,
                   rate: float = 1.0, robot: str = "bot0", sensor_source: str = "scan",
                   time_limit_ticks: int = 3000, timeout_s: float = 600.0, domain_id: int | None = None,
                   log_dir: Path | None = None) -> dict[str, Any]:
    """Run one episode over ROS; the report (outcome, wall time in s, exit codes) as a JSON-able dict."""
    if not env.is_file():
        raise FileNotFoundError(f"--env: environment file {env} does not exist")
    spec = parse_controller(controller)
    domain_id = domain_id if domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain_id))   # this process joins the same domain
    # Node output always goes to files, so that a node that fails can be explained in one line.
    logs: Path = log_dir or Path(tempfile.mkdtemp(prefix="neatnav_launch_"))
    logs.mkdir(parents=True, exist_ok=True)
    sim = start_node("footbot_sim.nodes.simulator_node",
                     simulator_params(env, spec.sensors, lockstep, rate, robot,
                                      clamp=spec.kind != IBUG, time_limit_ticks=time_limit_ticks),
                     domain_id, logs / "simulator.log")
    module, params = controller_node(spec, robot, sensor_source)
    ctl = start_node(module, params, domain_id, logs / "controller.log")

    def check() -> None:
        for name, process in (("simulator", sim), ("controller", ctl)):
            if process.poll() is not None:
                log = logs / f"{name}.log"
                lines = log.read_text(errors="replace").strip().splitlines() if log.is_file() else []
                last = lines[-1] if lines else "no output"
                status = process.returncode
                raise NodeExitedError(f"the {name} node exited with status {status}: {last} (log: {log})")

    metadata = {
        "env_name": env.stem, "controller": controller, "sensors": spec.sensors, "robot": robot,
        "lockstep": str(bool(lockstep)), "domain_id": str(domain_id), "started_unix_s": f"{time.time():.3f}",
    }
    try:
        outcome = _watch(env, robot, record, metadata, timeout_s, check)
    finally:
        codes = {"simulator": stop_node(sim), "controller": stop_node(ctl)}
    return {
        "env": str(env), "controller": controller, "lockstep": bool(lockstep),
        "domain_id": domain_id, "wall_s": round(outcome.wall_s, 3), "timed_out": outcome.timed_out,
        "status": outcome.status, "exit_codes": codes,
        "record": str(record) if record else None, "recorded_messages": outcome.recorded_messages,
    }


def _watch(env: Path, robot: str, record: Path | None, metadata: dict[str, str], timeout_s: float,
           check: Callable[[], None]) -> Any:
    from evolution_manager.ros.bag import EpisodeRecorder
    from evolution_manager.ros.episode_watcher import ros_session, watch_episode

    recorder = None
    if record is not None:
        recorder = EpisodeRecorder(record, environment_file=env, metadata=metadata)
    with ros_session():
        try:
            return watch_episode(robot, recorder, timeout_s=float(timeout_s), check=check)
        finally:
            if recorder is not None:
                recorder.close()
