"""Helpers of the ROS tests: per-test domain ids, node processes, reading an episode back from its bag."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]
_counter = itertools.count()


def domain_id() -> int:
    """A domain of its own for every test (and every pytest process), within Fast DDS's 0..232."""
    return 100 + (os.getpid() * 7 + next(_counter)) % 120


def ros_env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    from footbot_sim.ros_config import apply_loopback_profile

    apply_loopback_profile(env)  # every DDS socket on 127.0.0.1
    return env


def neatnav(*args: str, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "neatnav.cli", *args],
        env=ros_env(domain),
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
    )


def bag_trajectory(path: Path) -> np.ndarray:
    """(x, y) per tick from the recorded `pose` topic; a frame resent to a late listener counts once."""
    from evolution_manager.ros.bag import read_bag

    by_tick: dict[int, tuple[float, float]] = {}
    for m in read_bag(path).topic("pose"):
        tick = m.message.header.stamp.sec * 10 + round(m.message.header.stamp.nanosec / 1e8)
        by_tick.setdefault(tick, (m.message.pose.position.x, m.message.pose.position.y))
    assert sorted(by_tick) == list(range(len(by_tick))), "a tick is missing from the bag"
    return np.array([by_tick[t] for t in range(len(by_tick))])


def node_process(module: str, params: dict[str, str], domain: int, log: Path) -> subprocess.Popen[bytes]:
    """`python -m module --ros-args -p k:=v ...` on the test's domain, output to `log`."""
    args = [sys.executable, "-m", module, "--ros-args"]
    for key, value in params.items():
        args += ["-p", f"{key}:={value}"]
    return subprocess.Popen(args, env=ros_env(domain), stdout=log.open("wb"), stderr=subprocess.STDOUT)


def simulator_and_controller(
    logs: Path, environment: Path, genome: Path, domain: int, **simulator: str
) -> tuple[subprocess.Popen[bytes], subprocess.Popen[bytes], Path, Path]:
    """A lockstep simulator node on `environment` (more of its parameters in `simulator`) and a genome
    controller on `domain`; their logs are `logs`/sim.log and `logs`/ctl.log."""
    sim_log, ctl_log = logs / "sim.log", logs / "ctl.log"
    params = {"environment": str(environment), "lockstep": "true", **simulator}
    sim = node_process("footbot_sim.nodes.simulator_node", params, domain, sim_log)
    ctl = node_process(
        "neatgru_controller.nodes.genome_controller_node", {"genome": str(genome)}, domain, ctl_log
    )
    return sim, ctl, sim_log, ctl_log


def stop_nodes(*processes: subprocess.Popen[Any], timeout_s: float = 15.0) -> list[int | None]:
    """SIGINT every process, then each one's exit code; one still running after `timeout_s` is SIGKILLed
    (code None), so a test never leaves a node behind, whatever it asserts afterwards."""
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    codes: list[int | None] = []
    for process in processes:
        try:
            codes.append(process.wait(timeout=timeout_s))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
            codes.append(None)
    return codes


def spin_until(
    node: object, predicate: Callable[[], bool], timeout_s: float, log: Path | None = None
) -> None:
    """Spin `node` until `predicate()` holds; fails with the node log's text after `timeout_s`."""
    import rclpy

    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s; log:\n{log.read_text() if log else ''}")
        rclpy.spin_once(node, timeout_sec=0.05)  # type: ignore[arg-type]


def call(node: object, client: object, request: object, timeout_s: float = 10.0) -> object:
    """A service call from a probe node, answered within `timeout_s`."""
    import rclpy

    assert client.wait_for_service(timeout_sec=30.0)  # type: ignore[attr-defined]
    future = client.call_async(request)  # type: ignore[attr-defined]
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)  # type: ignore[arg-type]
    assert future.done(), "service call timed out"
    return future.result()


# evolve options of a tiny run that never ends by itself (services tests start it through start_run)
ENDLESS_RUN_ARGS = [
    *("--experiment", "bearing", "--method", "neat", "--seed", "1", "--population", "6", "--trials", "1"),
    *("--time-limit-s", "1", "--test-envs", "none", "--generations", "1000000", "--quiet"),
]


def alive(pid: int) -> bool:
    """The process exists and is neither a zombie nor dead (SIGSTOPped counts as alive)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")
