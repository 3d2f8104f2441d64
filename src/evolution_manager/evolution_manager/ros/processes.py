"""Start and stop ROS 2 nodes as child processes, on loopback and a domain of their own (no rclpy).

Used by `neatnav launch`, the ROS evaluation client (spawned `sim_worker_node`s) and `neatnav bench ros`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from footbot_sim.ros_config import apply_loopback_profile


def ros_environment(domain_id: int) -> dict[str, str]:
    """Child environment: loopback discovery and transports, our domain id, the rmw the venv ships."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain_id)
    apply_loopback_profile(env)  # every socket on 127.0.0.1 (footbot_sim.ros_config)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")  # see footbot_sim.nodes.common
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def default_domain_id() -> int:
    """The caller's ROS_DOMAIN_ID, else one derived from our pid (keeps parallel runs apart)."""
    value = os.environ.get("ROS_DOMAIN_ID", "")
    if not value:
        return 10 + os.getpid() % 90
    if not (value.isdigit() and int(value) <= MAX_DOMAIN_ID):
        raise ValueError(f"ROS_DOMAIN_ID={value!r:.20}: must be an integer in 0..{MAX_DOMAIN_ID} (ROS 2)")
    return int(value)


MAX_DOMAIN_ID = 232  # Fast DDS computes ports from the domain id: 233 and above overflow them


def _die_with_parent() -> None:
    # Linux: the node gets SIGTERM if the launcher dies (even by SIGKILL), so nothing is left running.
    with contextlib.suppress(OSError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


def ros_param_text(value: Any) -> str:
    """The `-p name:=TEXT` form of a parameter value, typed as given: ROS reads TEXT as YAML, so a string
    is single-quoted (else a path with " #" is cut, one with ": " breaks the YAML, and "1" is an int)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return str(value)


def start_node(
    module: str,
    params: dict[str, Any],
    domain_id: int,
    log_path: Path | None = None,
    ros_args: Sequence[str] = (),
) -> subprocess.Popen[bytes]:
    """Start `python -m module --ros-args -p k:=v ...` as a child process."""
    args = [sys.executable, "-m", module, "--ros-args", *ros_args]
    for key, value in params.items():
        args += ["-p", f"{key}:={ros_param_text(value)}"]
    output = open(log_path, "wb") if log_path is not None else subprocess.DEVNULL  # noqa: SIM115
    try:
        return subprocess.Popen(
            args,
            env=ros_environment(domain_id),
            stdout=output,
            stderr=subprocess.STDOUT,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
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
