"""Ray for the `ray` evaluator and campaign backends: connecting, and gathering tasks that outlive workers.

`connect(address)` joins an existing cluster (`ray start --head` elsewhere) or, with no address, starts a
local Ray owned by this process: loopback only, no dashboard UI, no usage stats, token authentication with
a fresh per-session token (nothing written under ~/.ray). A local Ray is fate-shared with this process: a
small reaper process (Linux), started before Ray, kills what Ray leaves behind when this process dies, even
by SIGKILL and even during Ray's start-up (Ray's own agents outlive their raylet). Signals: SIGTERM is an
interrupt (KeyboardInterrupt) from `connect` on, as SIGINT is, instead of Ray's `sys.exit(15)` and its
C++ stack dump; SIGINT or SIGTERM during Ray's start-up stops Ray and then interrupts, and during its
shut-down they are held until it is done (no "Exception ignored in atexit callback").
`submit_tasks` submits tasks and waits for them, resubmitting a task whose
worker or node died, with a logged warning; an error raised by the task itself is re-raised unchanged.

Ray is imported here only, and only when one of these functions runs, so that importing the evaluators or
the CLI stays fast and works without Ray installed.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import re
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

_SESSION_DIR = re.compile(r"/session_[0-9_-]+_([0-9]+)(?:/|$)")  # Ray's session_<date>_<driver pid>
_QUIET = "RAY_DISABLE_FAILURE_SIGNAL_HANDLER"  # Ray's C++ handler: a stack dump on SIGTERM
_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_state: dict[str, Any] = {"reaper": None, "atexit": False, "sigterm": None}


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
    _sigterm_interrupts()
    os.environ.setdefault(_QUIET, "1")  # no C++ stack dump on SIGTERM (read by every process Ray starts)
    if address is None:
        _start_local(num_cpus)
    else:  # num_cpus: a cluster has the CPUs its nodes were started with
        _probe(address, min(5.0, timeout_s))
        ray = _ray_with_exit_hook()
        _with_deadline(lambda: ray.init(address=address, logging_level="ERROR"), address, timeout_s)
    return True


def _ray_with_exit_hook() -> Any:
    """`ray_module()`, with `shutdown` registered at exit once, after Ray's own hook (set at import), so
    that it runs before it."""
    ray = ray_module()
    if not _state["atexit"]:
        atexit.register(shutdown, interrupt=False)
        _state["atexit"] = True
    return ray


def shutdown(*, interrupt: bool = True) -> None:
    """Disconnect (and stop a local Ray this process started); no-op when not connected.

    SIGINT and SIGTERM wait until Ray is down (an interrupted shut-down leaves processes and tracebacks);
    one that came meanwhile is then raised as KeyboardInterrupt, unless `interrupt` is False (at exit:
    the process is ending anyway).
    """
    with _signals_held() as held:
        ray = sys.modules.get("ray")
        if ray is not None and ray.is_initialized():
            ray.shutdown()
        _state.pop("session", None)
        reaper = _state.pop("reaper", None)
        if reaper is not None:
            with contextlib.suppress(OSError):  # "now": Ray is down, kill what it left at once (no grace)
                reaper.stdin.write(b"now\n")
                reaper.stdin.close()
            with contextlib.suppress(subprocess.TimeoutExpired):
                reaper.wait(timeout=10)
    previous = _state["sigterm"]
    if previous is not None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, previous)  # what it was before `connect`
        _state["sigterm"] = None
    if held and interrupt:
        raise KeyboardInterrupt(f"signal {held[0]}")


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _sigterm_interrupts() -> None:
    """SIGTERM raises KeyboardInterrupt in this process (main thread only), as SIGINT does: the CLI's clean
    stop, instead of dying silently (before Ray) or by Ray's `sys.exit(15)`. Undone by `shutdown`."""
    if threading.current_thread() is not threading.main_thread():
        return
    current = signal.getsignal(signal.SIGTERM)
    if current is _interrupt:
        return
    if _state["sigterm"] is None:
        _state["sigterm"] = signal.SIG_DFL if _is_ray_exit(current) or current is None else current
    signal.signal(signal.SIGTERM, _interrupt)


@contextlib.contextmanager
def _signals_held() -> Iterator[list[int]]:
    """SIGINT and SIGTERM during the block are noted in the list yielded, not acted upon (main thread only;
    the handlers are restored after it)."""
    held: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    previous = {sig: signal.signal(sig, lambda signum, frame: held.append(signum)) for sig in _STOP_SIGNALS}
    try:
        yield held
    finally:
        for sig, handler in previous.items():
            ray_exit = sig == signal.SIGTERM and _is_ray_exit(handler)  # set by ray.init in the block
            signal.signal(sig, _interrupt if ray_exit and _state["sigterm"] is not None else handler)


def _is_ray_exit(handler: Any) -> bool:
    """ray.init's SIGTERM handler (`sys.exit(15)` wherever it lands)."""
    module, name = getattr(handler, "__module__", ""), getattr(handler, "__qualname__", "")
    return str(module).startswith("ray.") and str(name).startswith("init.")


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
    ray = _ray_with_exit_hook()
    marker = secrets.token_hex(8)
    # The reaper before Ray: a SIGKILL during ray.init must not leave Ray's agents behind (they outlive
    # the raylet that fate-shares with this process). It does not carry the marker: it is not Ray's.
    _state["reaper"], _state["session"] = _start_reaper(marker), (marker, [])
    os.environ[_SESSION_ENV] = marker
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
    except (KeyboardInterrupt, SystemExit):  # SIGINT, or SIGTERM (ray.init's handler exits) mid start-up
        _abandon_start(ray)
        raise KeyboardInterrupt("interrupted while Ray started") from None
    except Exception as exc:  # any failure to start is reported as one line
        _abandon_start(ray)
        raise RayConnectError(f"local Ray: {one_line(exc)}") from None
    finally:
        os.environ.pop(_SESSION_ENV, None)  # processes started later by this one are not Ray's
    with _signals_held() as held:  # until the session is noted and the reaper told (then SIGTERM: _interrupt)
        gcs = ray.get_runtime_context().gcs_address
        if gcs.startswith("127.0.0.1:"):
            _state["session"] = (marker, raylets_of(marker))
            reaper = _state["reaper"]
            if reaper is not None:
                with contextlib.suppress(OSError):  # Ray is up: the reaper may look less often
                    reaper.stdin.write(b"up\n")
                    reaper.stdin.flush()
    if not gcs.startswith("127.0.0.1:"):
        shutdown(interrupt=False)
        raise RayConnectError(f"local Ray: bound to {gcs}, not to loopback; nothing was run")
    if held:
        shutdown(interrupt=False)
        raise KeyboardInterrupt("interrupted while Ray started")


def _abandon_start(ray: Any) -> None:
    """Stop what a failed or interrupted `ray.init` started (Ray's own shutdown, then the reaper's)."""
    with _signals_held(), contextlib.suppress(Exception):  # a half-started Ray may fail to stop: reaped
        ray.shutdown()
    shutdown(interrupt=False)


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


def session_dir_processes(driver: int) -> list[int]:
    """PIDs of this user's processes (but `driver` and this one) with a file open in a Ray session
    directory that `driver` created (`session_<date>_<driver pid>`): Ray's agents, whose environment and
    parent no longer tell them once their raylet is gone."""
    uid, found = os.getuid(), []
    for name in os.listdir("/proc") if sys.platform.startswith("linux") else []:
        if not name.isdigit() or int(name) in (driver, os.getpid()):
            continue
        with contextlib.suppress(OSError):  # gone, or not ours to read
            if os.stat(f"/proc/{name}").st_uid != uid:
                continue
            for fd in os.listdir(f"/proc/{name}/fd"):
                with contextlib.suppress(OSError):
                    match = _SESSION_DIR.search(os.readlink(f"/proc/{name}/fd/{fd}"))
                    if match is not None and int(match.group(1)) == driver:
                        found.append(int(name))
                        break
    return found


def reap(marker: str, driver: int) -> None:
    """The reaper's body: until stdin closes, note the children of the raylets of the local Ray `marker`
    (the agents, the workers); then kill every process of that Ray, every noted child still alive and every
    process with a file in the session directory of `driver` (the process that started Ray).

    It runs from before `ray.init`: every 0.1 s while Ray starts (its agents appear, and a SIGKILL of the
    driver takes their raylet along at any moment), every 2 s once "up" arrives on stdin. "now" on stdin:
    the driver shut Ray down, kill what is left at once; a bare end of file: the driver died, SIGTERM first
    and a grace period for Ray's own shutdown, then SIGKILL.
    """
    known: dict[int, str] = {}
    received = b""
    while True:
        known.update(children(raylets_of(marker)))
        interval = 2.0 if b"up" in received else 0.1  # a /proc scan every 2 s: ~0.1 % of a core
        if select.select([0], [], [], interval)[0]:
            chunk = os.read(0, 64)
            received += chunk
            if not chunk:
                break
    now = b"now" in received
    for sig, wait_s in (() if now else ((signal.SIGTERM, 3.0),)) + ((signal.SIGKILL, 0.0),):
        targets = set(session_processes(marker)) | set(still_alive(known))
        targets |= set(session_dir_processes(driver))
        for pid in targets - {driver}:
            with contextlib.suppress(OSError):  # already gone
                os.kill(pid, sig)
        time.sleep(wait_s)


def _start_reaper(marker: str) -> subprocess.Popen[bytes] | None:
    if not sys.platform.startswith("linux"):
        return None
    code = f"from evolution_manager.evaluation.ray_cluster import reap; reap({marker!r}, {os.getpid()})"
    env = {key: value for key, value in os.environ.items() if key != _SESSION_ENV}
    # Own session: a Ctrl-C in the terminal must not kill the reaper before it has reaped.
    return subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        close_fds=True,
        env=env,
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
