"""Issue 24, Ray and signals: a local Ray's start-up and shut-down are as clean as the middle of a run.

A driver process starts a local Ray (`ray_cluster.connect`); the test signals it at a moment it sees from
outside (Ray's first process, Ray's agents, the shut-down), never after a guessed delay. Before the fix a
SIGTERM during start-up exited 15 (or 134 with a C++ stack dump) and left Ray's agents under PID 1, a
SIGKILL then left them too (the reaper started only after ray.init), and a signal during the shut-down at
exit printed "Exception ignored in atexit callback" tracebacks.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from evolution_manager.evaluation import ray_cluster

WAIT_S = 120.0  # a cold local Ray on a loaded 2-core machine: ~5-15 s
GONE_S = 20.0  # the reaper: SIGTERM, 3 s of grace, SIGKILL

DRIVER = """
import sys, time
from evolution_manager.evaluation import ray_cluster

try:
    ray_cluster.connect(num_cpus=1)
    print("connected", flush=True)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
if sys.argv[1] == "slow-shutdown":  # a shut-down at exit long enough to be signalled in for sure
    ray = ray_cluster.ray_module()
    real = ray.shutdown

    def slow_shutdown(*args, **kwargs):
        print("shutting down", flush=True)
        time.sleep(1.5)
        real(*args, **kwargs)

    ray.shutdown = slow_shutdown
"""


def _cmdline(pid: int) -> bytes:
    with contextlib.suppress(OSError):
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    return b""


def _wait_for(condition: Callable[[], bool], process: subprocess.Popen[str], what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        assert process.poll() is None, f"the driver exited ({process.returncode}) before {what}"
        assert time.monotonic() < deadline, f"no {what} within {WAIT_S:.0f} s"
        time.sleep(0.02)


def _left(driver: int) -> list[int]:
    """Processes of the Ray that `driver` started still alive after GONE_S."""
    deadline = time.monotonic() + GONE_S
    while (left := ray_cluster.session_dir_processes(driver)) and time.monotonic() < deadline:
        time.sleep(0.2)
    return left


@contextlib.contextmanager
def _driver(mode: str) -> Iterator[subprocess.Popen[str]]:
    env = {**os.environ, "PYTHONFAULTHANDLER": "1"}
    process = subprocess.Popen(
        [sys.executable, "-c", DRIVER, mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        yield process
    finally:
        if process.poll() is None:
            process.kill()
        process.wait()
        for pid in ray_cluster.session_dir_processes(process.pid):  # never leave a failed test's Ray
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


def _agents(driver: int) -> bool:
    return any(_cmdline(pid).startswith(b"ray::") for pid in ray_cluster.session_dir_processes(driver))


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_ray_starts_is_an_interrupt_and_leaves_nothing(signum: int) -> None:
    with _driver("plain") as driver:
        _wait_for(lambda: bool(ray_cluster.session_dir_processes(driver.pid)), driver, "Ray process")
        driver.send_signal(signum)
        out, err = driver.communicate(timeout=WAIT_S)
        left = _left(driver.pid)
    assert driver.returncode == 130, (driver.returncode, out, err)
    assert out.split() == ["interrupted"], out
    for noise in ("Traceback", "SIGTERM received", "Exception ignored", "Fatal Python error"):
        assert noise not in err, err
    assert left == [], f"processes of the interrupted Ray left: {[_cmdline(p)[:40] for p in left]}"


def test_sigkill_while_ray_starts_leaves_no_agent() -> None:
    with _driver("plain") as driver:
        _wait_for(lambda: _agents(driver.pid), driver, "Ray agent")  # the raylet has started its agents
        driver.kill()
        driver.wait()
        left = _left(driver.pid)
    assert left == [], f"Ray processes outlived the killed driver: {[_cmdline(p)[:40] for p in left]}"


def test_signals_during_the_shutdown_at_exit_print_no_traceback() -> None:
    with _driver("slow-shutdown") as driver:
        assert driver.stdout is not None
        assert driver.stdout.readline().strip() == "connected"
        assert driver.stdout.readline().strip() == "shutting down"  # the exit hook: Ray goes down now
        driver.send_signal(signal.SIGINT)
        time.sleep(0.2)
        driver.send_signal(signal.SIGTERM)
        out, err = driver.communicate(timeout=WAIT_S)
        left = _left(driver.pid)
    assert driver.returncode == 0, (driver.returncode, out, err)
    for noise in ("Traceback", "Exception ignored", "KeyboardInterrupt", "SIGTERM received"):
        assert noise not in err, err
    assert left == [], f"processes of the Ray left: {[_cmdline(p)[:40] for p in left]}"


def test_session_dir_processes_finds_a_process_by_its_open_session_file(tmp_path: Path) -> None:
    """The reaper's last resort finds a process by a file it holds open in `session_<date>_<driver pid>`
    (what Ray's agents keep after their raylet and environment no longer tell them)."""
    driver = 999_999_999  # no such process: only the holder below may match
    session = tmp_path / f"session_2026-12-22_09-45-05_618522_{driver}" / "logs"
    session.mkdir(parents=True)
    (session / "agent.log").write_text("")
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; f = open(sys.argv[1]); print(1, flush=True); time.sleep(60)",
            str(session / "agent.log"),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "1"
        assert ray_cluster.session_dir_processes(driver) == [holder.pid]
        assert ray_cluster.session_dir_processes(driver + 1) == []
    finally:
        holder.kill()
        holder.wait()
