"""Helpers of the ROS tests: per-test domain ids, node processes, reading an episode back from its bag."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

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
    return env


def neatnav(*args: str, domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "neatnav.cli", *args], env=ros_env(domain),
                          capture_output=True, text=True, timeout=timeout, cwd=REPO)


def bag_trajectory(path: Path) -> np.ndarray:
    """(x, y) per tick from the recorded `pose` topic; a frame resent to a late listener counts once."""
    from evolution_manager.ros.bag import read_bag

    by_tick: dict[int, tuple[float, float]] = {}
    for m in read_bag(path).topic("pose"):
        tick = m.message.header.stamp.sec * 10 + round(m.message.header.stamp.nanosec / 1e8)
        by_tick.setdefault(tick, (m.message.pose.position.x, m.message.pose.position.y))
    assert sorted(by_tick) == list(range(len(by_tick))), "a tick is missing from the bag"
    return np.array([by_tick[t] for t in range(len(by_tick))])
