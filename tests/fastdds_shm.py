"""Fast DDS shared-memory files left by killed processes, removed the way `fastdds shm clean` does.

With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, rmw_fastrtps always adds Fast DDS's shared-memory transport
(FASTDDS_BUILTIN_TRANSPORTS and XML profiles do not take it out), and its listening ports 7000, 7001, ... are
host-wide, shared by every domain. A process killed while it holds a port's internal mutex leaves that port
file locked for good, and the next participant that takes the port over blocks forever in participant
creation. The tests SIGKILL nodes on purpose, so before every test the files whose owners are gone go.

A live owner holds a `flock` on the `<name>_el` (exclusive) or `<name>_sl` (shared) file beside a port or
segment for as long as it uses it; a file no live process locks has no user.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

SHM_DIR = Path("/dev/shm")
_LOCK_SUFFIXES = ("_el", "_sl")


def _locked(path: Path) -> bool:
    """True if a live process holds a flock on `path` (our own probe lock is released at once)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing the descriptor drops our probe lock
    return False


def stale_fastdds_files(directory: Path = SHM_DIR) -> list[Path]:
    """Fast DDS ports and segments in `directory` no live process locks, with their lock and mutex files."""
    stale: list[Path] = []
    for item in sorted(directory.glob("fastrtps_*")):
        name = item.name
        if name.endswith(_LOCK_SUFFIXES):
            continue
        locks = [directory / f"{name}{suffix}" for suffix in _LOCK_SUFFIXES]
        if any(_locked(lock) for lock in locks):
            continue
        stale += [item, *(lock for lock in locks if lock.exists())]
        mutex = directory / f"sem.{name}_mutex"  # a port's named semaphore
        if mutex.exists():
            stale.append(mutex)
    return stale


def remove_stale_fastdds_files(directory: Path = SHM_DIR) -> list[Path]:
    """Remove what `stale_fastdds_files` finds; returns the removed paths (one gone meanwhile is skipped)."""
    removed = []
    for path in stale_fastdds_files(directory):
        try:
            path.unlink()
        except FileNotFoundError:
            continue
        removed.append(path)
    return removed
