"""Ray for the `ray` evaluator and campaign backends: connecting, and gathering tasks that outlive workers.

`connect(address)` joins an existing cluster (`ray start --head` elsewhere) or, with no address, starts a
local Ray owned by this process: loopback only, no dashboard UI, no usage stats, token authentication with
a fresh per-session token (nothing written under ~/.ray). A local Ray is fate-shared with this process: a
small reaper process (Linux) kills what Ray leaves behind when this process dies, even by SIGKILL (Ray's
own agents outlive their raylet). `submit_tasks` submits tasks and waits for them, resubmitting a task whose
worker or node died, with a logged warning; an error raised by the task itself is re-raised unchanged.

Ray is imported here only, and only when one of these functions runs, so that importing the evaluators or
the CLI stays fast and works without Ray installed.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import secrets
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

log = logging.getLogger("neatnav.ray")

CONNECT_TIMEOUT_S = 25.0  # an unreachable cluster: a one-line error within 30 s
TASK_RETRIES = 3  # resubmissions of one task after its worker or node died
_SESSION_ENV = "NEATNAV_RAY_SESSION"  # marks every process of a local Ray this process started

_state: dict[str, Any] = {"reaper": None, "atexit": False}


class RayConnectError(ValueError):
    """No Ray to use: unreachable address, version mismatch, failed start (one line)."""


class RayTaskLostError(ValueError):
    """A task whose worker or node died more often than it may be resubmitted (one line)."""


def one_line(text: object) -> str:
    """Ray's multi-line messages (version mismatch, task errors) as one line."""
    return " ".join(str(text).split())


def ray_module() -> Any:
    """`import ray` with usage statistics off (read at import and by the processes Ray starts)."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    return ray


def connect(
    address: str | None = None, *, num_cpus: int | None = None, timeout_s: float = CONNECT_TIMEOUT_S
) -> bool:
    """Make Ray usable in this process; returns True when this call connected (the caller shuts it down).

    `address`: "HOST:PORT" of a cluster's head (or "auto", or a "ray://" client address); None or "" =
    the RAY_ADDRESS environment variable, else a new local Ray with `num_cpus` CPUs (default: all cores;
    ignored for a cluster).
    Already connected: nothing happens (False).
    """
    address = address or os.environ.get("RAY_ADDRESS") or None
    if "ray" in sys.modules and sys.modules["ray"].is_initialized():
        return False
    if address is None:
        _start_local(num_cpus)
    else:  # num_cpus: a cluster has the CPUs its nodes were started with
        _probe(address, min(5.0, timeout_s))
        _with_deadline(lambda: ray_module().init(address=address, logging_level="ERROR"), address, timeout_s)
    if not _state["atexit"]:  # registered after Ray's own exit hook, so it runs before it
        atexit.register(shutdown)
        _state["atexit"] = True
    return True


def shutdown() -> None:
    """Disconnect (and stop a local Ray this process started); no-op when not connected."""
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ray.shutdown()
    _state.pop("session", None)
    reaper = _state.pop("reaper", None)
    if reaper is not None:
        with contextlib.suppress(OSError):  # "now": Ray is down, kill what it left at once (no grace period)
            reaper.stdin.write(b"now\n")
            reaper.stdin.close()
        with contextlib.suppress(subprocess.TimeoutExpired):
            reaper.wait(timeout=10)


def cluster_cpus() -> int:
    """CPUs of the cluster this process is connected to (at least 1)."""
    return max(1, int(ray_module().cluster_resources().get("CPU", 1)))


def _start_local(num_cpus: int | None) -> None:
    # Single-node mode: Ray then uses 127.0.0.1 as the node address, and every server of a node whose
    # address is 127.0.0.1 listens on loopback only (read when ray is imported, inherited by its processes).
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    if "RAY_AUTH_MODE" not in os.environ:
        # A token in the environment (inherited by Ray's processes) instead of one written to ~/.ray.
        os.environ["RAY_AUTH_MODE"] = "token"
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    marker = secrets.token_hex(8)
    os.environ[_SESSION_ENV] = marker
    ray = ray_module()
    constants = sys.modules.get("ray._private.ray_constants")
    if constants is not None:  # ray was imported before the variable was set (read once, at import)
        constants.__dict__["ENABLE_RAY_CLUSTER"] = False
    try:
        # In this thread, not under _with_deadline: Ray fate-shares its processes with the thread that
        # started them (PR_SET_PDEATHSIG fires when that thread ends). Ray bounds its own start-up.
        # Workers at the driver's priority: Ray's default (nice 15) starves them on a machine with other
        # work (measured 3-4x slower batches here), and a process pool's workers are not niced either.
        ray.init(
            num_cpus=num_cpus,
            include_dashboard=False,
            logging_level="ERROR",
            _system_config={"worker_niceness": 0},
        )
    except Exception as exc:  # any failure to start is reported as one line
        raise RayConnectError(f"local Ray: {one_line(exc)}") from None
    finally:
        os.environ.pop(_SESSION_ENV, None)  # processes started later by this one are not Ray's
    gcs = ray.get_runtime_context().gcs_address
    if not gcs.startswith("127.0.0.1:"):
        ray.shutdown()
        raise RayConnectError(f"local Ray: bound to {gcs}, not to loopback; nothing was run")
    raylets = raylets_of(marker)
    _state["reaper"], _state["session"] = _start_reaper(marker, raylets), (marker, raylets)


def _probe(address: str, timeout_s: float) -> None:
    """Fail fast when nothing listens at HOST:PORT (Ray itself retries for minutes)."""
    if address == "auto" or "://" in address:
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise RayConnectError(f"ray address {address!r}: expected HOST:PORT (e.g. 10.0.0.1:6379)")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise RayConnectError(f"ray address {address}: no Ray cluster reachable ({reason})") from None


def _with_deadline(init: Callable[[], Any], address: str, timeout_s: float) -> None:
    """Run `ray.init` with a deadline: a head that accepts TCP but never answers must not hang the CLI.

    Only for joining a cluster (no process is started then; see _start_local).
    """
    box: dict[str, BaseException] = {}

    def target() -> None:
        try:
            init()
        except BaseException as exc:  # re-raised in the caller's thread below
            box["error"] = exc

    thread = threading.Thread(target=target, name="ray-connect", daemon=True)
    # Ray's C++ client logs each failed try (once a second) on fd 2: keep them for a successful connect
    # only, so that a failure reads as one line.
    with tempfile.TemporaryFile() as captured:
        sys.stderr.flush()
        saved = os.dup(2)
        os.dup2(captured.fileno(), 2)
        try:
            thread.start()
            thread.join(timeout_s)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        if not thread.is_alive() and "error" not in box:
            captured.seek(0)
            sys.stderr.write(captured.read().decode(errors="replace"))
    if thread.is_alive():
        raise RayConnectError(f"ray address {address}: no answer from a Ray cluster within {timeout_s:.0f} s")
    if "error" in box:
        raise RayConnectError(f"ray address {address}: {one_line(box['error'])}") from None


def session_processes(marker: str | None = None) -> list[int]:
    """PIDs of live processes of the local Ray with `marker` (None: of any local Ray started by neatnav).

    Ray's agents are not among them: a raylet starts them with an environment of their own, and their
    process titles overwrite it (see `children`).
    """
    tag = (f"{_SESSION_ENV}={marker}\0" if marker else f"{_SESSION_ENV}=").encode()
    found = []
    for name in os.listdir("/proc") if sys.platform.startswith("linux") else []:
        if name.isdigit() and int(name) != os.getpid():
            with contextlib.suppress(OSError):  # gone, or not ours to read
                if tag in Path(f"/proc/{name}/environ").read_bytes():
                    found.append(int(name))
    return found


def _stat(pid: int) -> list[str]:
    """Fields of /proc/PID/stat after the command name (index 1: ppid, 19: start time)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def children(parents: Iterable[int]) -> dict[int, str]:
    """Live children of `parents`: PID -> start time (which tells a PID reused later from the child)."""
    wanted = {str(pid) for pid in parents}
    found = {}
    for name in os.listdir("/proc") if sys.platform.startswith("linux") else []:
        if name.isdigit():
            with contextlib.suppress(OSError, IndexError):
                fields = _stat(int(name))
                if fields[1] in wanted:
                    found[int(name)] = fields[19]
    return found


def still_alive(known: dict[int, str]) -> list[int]:
    """The PIDs of `known` (PID -> start time) that still run the same process."""
    alive = []
    for pid, started in known.items():
        with contextlib.suppress(OSError, IndexError):
            if _stat(pid)[19] == started:
                alive.append(pid)
    return alive


def raylets_of(marker: str) -> list[int]:
    """PIDs of the raylets of the local Ray with `marker`."""
    found = []
    for pid in session_processes(marker):
        with contextlib.suppress(OSError):
            if b"raylet/raylet" in Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0]:
                found.append(pid)
    return found


def local_session() -> tuple[str, list[int]] | None:
    """(marker, raylet PIDs) of the local Ray this process started (None: none, or joined a cluster)."""
    return _state.get("session")


def reap(marker: str, raylets: list[int]) -> None:
    """The reaper's body: until stdin closes, note the raylets' children (the agents, the workers); then
    kill every process of the local Ray `marker` and every noted child still alive.

    "now" on stdin: this process shut Ray down, kill what is left at once; a bare end of file: it died,
    SIGTERM first and a grace period for Ray's own shutdown, then SIGKILL.
    """
    known: dict[int, str] = {}
    received = b""
    while True:
        known.update(children(raylets))
        if select.select([0], [], [], 2.0)[0]:  # a /proc scan every 2 s: ~0.1 % of a core
            chunk = os.read(0, 64)
            received += chunk
            if not chunk:
                break
    now = received.strip() == b"now"
    for sig, wait_s in (() if now else ((signal.SIGTERM, 3.0),)) + ((signal.SIGKILL, 0.0),):
        for pid in set(session_processes(marker)) | set(still_alive(known)):
            with contextlib.suppress(OSError):  # already gone
                os.kill(pid, sig)
        time.sleep(wait_s)


def _start_reaper(marker: str, raylets: list[int]) -> subprocess.Popen[bytes] | None:
    if not sys.platform.startswith("linux"):
        return None
    code = f"from evolution_manager.evaluation.ray_cluster import reap; reap({marker!r}, {raylets!r})"
    # Own session: a Ctrl-C in the terminal must not kill the reaper before it has reaped.
    return subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        close_fds=True,
    )


def _system_errors(ray: Any) -> tuple[type[BaseException], ...]:
    """Failures of the machinery, not of the task: worth a resubmission."""
    exc = ray.exceptions
    names = ("WorkerCrashedError", "NodeDiedError", "ObjectLostError", "OutOfMemoryError")
    return tuple(getattr(exc, n) for n in names if hasattr(exc, n))


def submit_tasks(
    submit: Callable[[int], Any],
    n_tasks: int,
    *,
    what: str = "task",
    retries: int = TASK_RETRIES,
    max_in_flight: int | None = None,
    on_result: Callable[[int, Any], None] | None = None,
) -> Callable[[], list[Any]]:
    """Submit tasks 0..n_tasks-1 now (`submit(i)` returns an ObjectRef); the call returned waits for their
    results, in index order.

    A task whose worker or node died is resubmitted (a warning is logged) up to `retries` times; an
    exception raised by the task is re-raised as itself. `on_result(i, result)` runs as each one arrives.
    At most `max_in_flight` tasks are submitted at a time (default: all at once).
    """
    ray = ray_module()
    system_errors = _system_errors(ray)
    results: list[Any] = [None] * n_tasks
    attempts = [0] * n_tasks
    queue: Iterator[int] = iter(range(n_tasks))
    limit = max(1, max_in_flight or n_tasks)
    pending: dict[Any, int] = {}

    def top_up() -> None:
        while len(pending) < limit and (index := next(queue, None)) is not None:
            pending[submit(index)] = index

    def wait() -> list[Any]:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                index = pending.pop(ref)
                try:
                    results[index] = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:
                    cause = getattr(exc, "cause", None)
                    raise (cause if isinstance(cause, Exception) else exc) from None
                except system_errors as exc:
                    attempts[index] += 1
                    if attempts[index] > retries:
                        raise RayTaskLostError(
                            f"{what} {index}: lost its worker {attempts[index]} times, last: {one_line(exc)}"
                        ) from None
                    log.warning(
                        "%s %d: lost its worker (%s); resubmitted (retry %d of %d)",
                        what,
                        index,
                        type(exc).__name__,
                        attempts[index],
                        retries,
                    )
                    pending[submit(index)] = index
                    continue
                if on_result is not None:
                    on_result(index, results[index])
            top_up()
        return results

    top_up()
    return wait
