"""The tests' clean-up of Fast DDS shared-memory files (tests/fastdds_shm.py): what a killed process left
goes, what a live one holds stays; checked on fake files and on a real node killed with SIGKILL."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fastdds_shm import SHM_DIR, remove_stale_fastdds_files, stale_fastdds_files
from rosutil import domain_id, ros_env


def _hold_lock(path: Path) -> int:
    path.touch()
    fd = os.open(path, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a live Fast DDS owner does
    return fd


def test_only_files_without_a_live_lock_are_stale(tmp_path: Path) -> None:
    for name in (
        "fastrtps_port7000",
        "fastrtps_port7001",
        "fastrtps_port7002",
        "fastrtps_0123456789abcdef",
        "fastrtps_fedcba9876543210",
        "sem.fastrtps_port7000_mutex",
        "sem.fastrtps_port7001_mutex",
        "fastrtps_port7001_el",
        "fastrtps_fedcba9876543210_el",
        "lttng-ust-wait-6",
    ):
        (tmp_path / name).touch()
    held = [
        _hold_lock(tmp_path / "fastrtps_port7000_el"),
        _hold_lock(tmp_path / "fastrtps_0123456789abcdef_el"),
    ]
    try:
        expected = {
            "fastrtps_port7001",
            "fastrtps_port7001_el",
            "sem.fastrtps_port7001_mutex",
            "fastrtps_port7002",
            "fastrtps_fedcba9876543210",
            "fastrtps_fedcba9876543210_el",
        }
        assert {p.name for p in stale_fastdds_files(tmp_path)} == expected
        assert {p.name for p in remove_stale_fastdds_files(tmp_path)} == expected
        left = {p.name for p in tmp_path.iterdir()}
        assert left == {
            "fastrtps_port7000",
            "fastrtps_port7000_el",
            "sem.fastrtps_port7000_mutex",
            "fastrtps_0123456789abcdef",
            "fastrtps_0123456789abcdef_el",
            "lttng-ust-wait-6",
        }
    finally:
        for fd in held:
            os.close(fd)
    assert {p.name for p in stale_fastdds_files(tmp_path)} == {
        "fastrtps_port7000",
        "fastrtps_port7000_el",
        "sem.fastrtps_port7000_mutex",
        "fastrtps_0123456789abcdef",
        "fastrtps_0123456789abcdef_el",
    }


NODE = """
import rclpy, time
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("shm_owner")
node.create_subscription(String, "/x", lambda m: None, 10)
print("up", flush=True)
time.sleep(120)
"""


@pytest.mark.ros
def test_a_live_nodes_files_stay_and_a_killed_nodes_files_go() -> None:
    before = set(SHM_DIR.glob("fastrtps_*"))
    node = subprocess.Popen([sys.executable, "-c", NODE], env=ros_env(domain_id()), stdout=subprocess.PIPE)
    try:
        assert node.stdout is not None and node.stdout.readline() == b"up\n"
        deadline = time.monotonic() + 10
        while not (mapped := _mapped_fastdds_files(node.pid)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert mapped, "the node maps no Fast DDS shared-memory file (LOCALHOST adds the SHM transport)"
        assert not mapped & set(stale_fastdds_files())  # the live owner's flocks keep them
    finally:
        node.send_signal(signal.SIGKILL)
        node.wait()
    assert mapped - before <= set(stale_fastdds_files())  # what the killed node created is now stale
    remove_stale_fastdds_files()
    assert not any(path.exists() for path in mapped - before)


def _mapped_fastdds_files(pid: int) -> set[Path]:
    maps = Path(f"/proc/{pid}/maps").read_text().splitlines()
    return {Path(line.split()[-1]) for line in maps if "/dev/shm/fastrtps_" in line}
