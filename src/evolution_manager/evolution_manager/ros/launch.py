"""One episode with the simulator and a controller as separate ROS 2 processes (`neatnav launch`).

The simulator and the controller run as their own processes (`python -m <pkg>.nodes.<node>`, the same code
as the console scripts) with the parameter files of footbot_sim/config (`--params-file`, as
episode.launch.py), on loopback and on a domain id of their own. This process resets the episode, follows
`status` until the episode ends (recording every topic when asked), and stops both nodes cleanly (SIGINT,
then wait). Lockstep is the default, as in the launch file. A lockstep recording is complete by
construction: the simulator waits for this process's acknowledgement of each tick (wait_for_recorder).
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from footbot_sim.constants import MAX_WHEEL_CM_S
from footbot_sim.ros_config import GENOME_CONTROLLER, IBUG_CONTROLLER, SIMULATOR, config_file
from neatgru_controller.task_io import task_io

from evolution_manager.ros.processes import default_domain_id, ros_environment, start_node, stop_node

IBUG = "ibug"


class NodeExitedError(ValueError):
    """A node of the episode exited early (the message names the node, its status and its log)."""


@dataclass
class ControllerSpec:
    """Which controller node drives the robot: I-Bug, or a genome with its experiment's I/O."""

    kind: str  # "genome" or "ibug" (the bug node: I-Bug 2 or another bug of the zoo)
    genome: Path | None = None
    experiment: str = "bearing"
    algorithm: str = "ibug2"  # the bug node's `algorithm` parameter (ibug_controller.bugs)

    @property
    def sensors(self) -> str:
        """The simulator's sensor preset name for this controller."""
        if self.kind == IBUG:
            return "ibug_24"
        return task_io(self.experiment).sensors


def parse_controller(text: str) -> ControllerSpec:
    """`genome:FILE[@bearing|@no-bearing]` or `ibug` (ValueError / FileNotFoundError naming the option)."""
    if text == IBUG:
        return ControllerSpec(IBUG)
    if ":" not in text:
        from ibug_controller.bugs.policy import ALGORITHMS

        if text in ALGORITHMS:  # wf, com, com1, bug2, alg1, alg2, ibug2: the bug node
            return ControllerSpec(IBUG, algorithm=text)
    kind, _, rest = text.partition(":")
    if kind == "genome" and rest:
        path, _, experiment = rest.partition("@")
        genome = Path(path)
        if not genome.is_file():
            raise FileNotFoundError(f"--controller: genome file {genome} does not exist")
        task_io(experiment or "bearing")  # validates the name
        return ControllerSpec("genome", genome, experiment or "bearing")
    raise ValueError(
        f"--controller: expected 'genome:FILE[@bearing|@no-bearing]', 'ibug' or a bug algorithm "
        f"(wf, com, com1, bug2, alg1, alg2, ibug2), got {text!r}"
    )


def simulator_params(
    env: Path,
    sensors: str,
    lockstep: bool,
    rate: float,
    robot: str,
    clamp: bool,
    time_limit_ticks: int,
    wait_for_recorder: bool = False,
) -> dict[str, Any]:
    """Parameters of `simulator_node` for one episode (the wheel clamp only for evolved controllers)."""
    return {
        "environment": str(env),
        "sensors": sensors,
        "lockstep": lockstep,
        "real_time_factor": float(rate),
        "robot_name": robot,
        "max_wheel_cm_s": MAX_WHEEL_CM_S if clamp else -1.0,
        "autostart": False,
        "time_limit_ticks": int(time_limit_ticks),
        "wait_for_recorder": bool(wait_for_recorder),
    }


def params_file(name: str) -> list[str]:
    """`--ros-args` words loading one of footbot_sim's parameter files (config/*.yaml)."""
    return ["--params-file", str(config_file(name))]


def controller_node(spec: ControllerSpec, robot: str, source: str = "scan") -> tuple[str, dict[str, Any]]:
    """The controller node's module and parameters."""
    if spec.kind == IBUG:
        return "ibug_controller.nodes.ibug_node", {
            "robot_name": robot,
            "sensor_source": source,
            "algorithm": spec.algorithm,
        }
    return "neatgru_controller.nodes.genome_controller_node", {
        "genome": str(spec.genome),
        "task_io": spec.experiment,
        "robot_name": robot,
        "sensor_source": source,
    }


def controller_config(spec: ControllerSpec) -> str:
    """The controller node's parameter file name (footbot_sim/config)."""
    return IBUG_CONTROLLER if spec.kind == IBUG else GENOME_CONTROLLER


def controller_text(spec: ControllerSpec) -> str:
    """The `--controller` spelling of a spec (the report's and the bag's `controller` field)."""
    if spec.kind == IBUG:
        return IBUG if spec.algorithm == "ibug2" else spec.algorithm
    return f"genome:{spec.genome}@{spec.experiment}"


def check_params_file(path: Path) -> Path:
    """A user's ROS 2 parameter YAML for the nodes (`neatnav launch --params-file`): a mapping of node
    names (`simulator`, `genome_controller`, `ibug_controller`, or `/**` for all) to `ros__parameters`
    mappings; ValueError / FileNotFoundError in one line naming the file otherwise."""
    import yaml  # type: ignore[import-untyped]  # PyYAML (pinned) ships no type information

    if not path.is_file():
        raise FileNotFoundError(f"--params-file: {path}: no such file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"--params-file: {path}: not YAML ({first})") from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f"--params-file: {path}: expected node names mapping to 'ros__parameters'")
    for node, body in data.items():
        if not (isinstance(body, dict) and isinstance(body.get("ros__parameters"), dict)):
            raise ValueError(f"--params-file: {path}: {node!r} has no 'ros__parameters' mapping")
    return path


def launch_episode(
    env: Path,
    controller: str | ControllerSpec,
    *,
    record: Path | None = None,
    lockstep: bool = True,
    rate: float = 1.0,
    robot: str = "bot0",
    sensor_source: str = "scan",
    time_limit_ticks: int = 3000,
    timeout_s: float = 600.0,
    domain_id: int | None = None,
    log_dir: Path | None = None,
    announce: Callable[[dict[str, Any]], None] | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    user_params: Path | None = None,
) -> dict[str, Any]:
    """Run one episode over ROS; the report (outcome, wall time in s, exit codes) as a JSON-able dict.

    `announce({"domain_id", "topics", "services", "log_dir"})` is called once the nodes are starting (so a
    user can attach `ros2 topic echo` or a bridge); `progress(status)` with each status seen.
    `user_params`: a ROS 2 parameter YAML given to both nodes after footbot_sim's own files (so it overrides
    them); the episode's own parameters (environment, sensors, pace, robot name, time limit) are set on
    the command line after it and stay as this call asks.
    """
    if not env.is_file():
        raise FileNotFoundError(f"--env: environment file {env} does not exist")
    spec = controller if isinstance(controller, ControllerSpec) else parse_controller(controller)
    controller = controller if isinstance(controller, str) else controller_text(spec)
    user_files = ["--params-file", str(check_params_file(user_params))] if user_params is not None else []
    domain_id = domain_id if domain_id is not None else default_domain_id()
    os.environ.update(ros_environment(domain_id))  # this process joins the same domain
    # Node output always goes to files, so that a node that fails can be explained in one line.
    logs: Path = log_dir or Path(tempfile.mkdtemp(prefix="neatnav_launch_"))
    logs.mkdir(parents=True, exist_ok=True)
    acknowledge = record is not None and lockstep  # the simulator steps once this process has the tick
    sim = start_node(
        "footbot_sim.nodes.simulator_node",
        simulator_params(
            env,
            spec.sensors,
            lockstep,
            rate,
            robot,
            clamp=spec.kind != IBUG,
            time_limit_ticks=time_limit_ticks,
            wait_for_recorder=acknowledge,
        ),
        domain_id,
        logs / "simulator.log",
        [*params_file(SIMULATOR), *user_files],
    )
    module, params = controller_node(spec, robot, sensor_source)
    ctl = start_node(
        module,
        params,
        domain_id,
        logs / "controller.log",
        [*params_file(controller_config(spec)), *user_files],
    )

    def check() -> None:
        for name, process in (("simulator", sim), ("controller", ctl)):
            if process.poll() is not None:
                log = logs / f"{name}.log"
                lines = log.read_text(errors="replace").strip().splitlines() if log.is_file() else []
                last = lines[-1] if lines else "no output"
                status = process.returncode
                raise NodeExitedError(f"the {name} node exited with status {status}: {last} (log: {log})")

    metadata = {
        "env_name": env.stem,
        "controller": controller,
        "sensors": spec.sensors,
        "robot": robot,
        "lockstep": str(bool(lockstep)),
        "domain_id": str(domain_id),
        "started_unix_s": f"{time.time():.3f}",
    }

    def on_start(topics: list[str], services: list[str]) -> None:
        if announce is not None:
            announce({"domain_id": domain_id, "topics": topics, "services": services, "log_dir": str(logs)})

    try:
        from footbot_sim.environment import load_environment

        # The name every status of our simulator carries (read while the nodes start; ~0.5 s for a PNG).
        env_name = load_environment(env).name
        outcome = _watch(
            env,
            robot,
            record,
            metadata,
            timeout_s,
            check,
            spec.sensors,
            on_start,
            progress,
            acknowledge,
            env_name,
        )
    finally:
        codes = {"simulator": stop_node(sim), "controller": stop_node(ctl)}
    return {
        "env": str(env),
        "controller": controller,
        "lockstep": bool(lockstep),
        "domain_id": domain_id,
        "wall_s": round(outcome.wall_s, 3),
        "timed_out": outcome.timed_out,
        "status": outcome.status,
        "exit_codes": codes,
        "record": str(record) if record else None,
        "recorded_messages": outcome.recorded_messages,
        "dropped_ticks": outcome.dropped_ticks,  # recording: ticks missing from the bag per topic ({}: none)
    }


def _watch(
    env: Path,
    robot: str,
    record: Path | None,
    metadata: dict[str, str],
    timeout_s: float,
    check: Callable[[], None],
    sensors: str,
    on_start: Callable[[list[str], list[str]], None],
    progress: Callable[[dict[str, Any]], None] | None,
    acknowledge: bool,
    env_name: str,
) -> Any:
    from evolution_manager.ros.bag import EpisodeRecorder
    from evolution_manager.ros.episode_watcher import (
        episode_services,
        episode_topics,
        ros_session,
        watch_episode,
    )

    on_start([topic for topic, *_ in episode_topics(robot, sensors)], episode_services(robot))
    recorder = None
    if record is not None:
        recorder = EpisodeRecorder(record, environment_file=env, metadata=metadata)
    with ros_session():
        try:
            return watch_episode(
                robot,
                recorder,
                timeout_s=float(timeout_s),
                check=check,
                sensors=sensors,
                progress=progress,
                acknowledge=acknowledge,
                env_name=env_name,
            )
        finally:
            if recorder is not None:
                recorder.close()
