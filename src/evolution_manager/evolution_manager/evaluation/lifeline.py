"""Worker processes that die with their parent: no orphans under PID 1, whatever kills the parent.

`spawn_pool(workers)` is a process pool of such workers. `die_with_parent(parent_pid)` is its
initializer: on Linux it asks the kernel for SIGKILL when the parent dies (`prctl(PR_SET_PDEATHSIG)`,
which also covers a SIGKILL of the parent); everywhere, a daemon thread also watches the parent pid and
exits the worker when it changes (the re-parenting that follows the parent's death). Workers ignore
SIGINT: a Ctrl-C reaches the whole process group, and the parent decides how to stop (see
evolution_manager.run.stopping), then shuts its pool down.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

PR_SET_PDEATHSIG = 1
WATCH_PERIOD_S = 0.5


def _watch(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)  # the parent is gone: nobody will read our results
        time.sleep(WATCH_PERIOD_S)


def die_with_parent(parent_pid: int) -> None:
    """Make this process end when `parent_pid` (its parent) ends; ignore SIGINT (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)
    threading.Thread(target=_watch, args=(parent_pid,), name="lifeline", daemon=True).start()


def spawn_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of `workers` spawned processes that end with this one (also ParallelEvaluator's)."""
    # spawn: no forked copy of the parent's numba/threads state, same behaviour on every OS.
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=die_with_parent,  # no orphans when this process is killed
        initargs=(os.getpid(),),
    )
