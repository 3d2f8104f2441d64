"""SIGINT and SIGTERM stop a run cleanly at the next generation boundary.

Inside `stop_on_signals()` the first SIGINT or SIGTERM only records the request; the loop checks
`stop_requested()` after each generation, writes a checkpoint and raises `RunStopped` (a
KeyboardInterrupt, so callers treat it as an interrupt). A second signal interrupts at once. Outside
the main thread (where Python cannot install handlers) nothing changes.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_requested = threading.Event()


class RunStopped(KeyboardInterrupt):
    """The run stopped at a generation boundary on request (it resumes exactly from its checkpoint)."""


def stop_requested() -> bool:
    """Whether a stop signal arrived since `stop_on_signals()` began."""
    return _requested.is_set()


def _on_signal(signum: int, frame: FrameType | None) -> None:
    if _requested.is_set():
        raise KeyboardInterrupt  # asked twice: stop now
    _requested.set()


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Handle SIGINT / SIGTERM as a request to stop at the next generation boundary (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _requested.clear()
    previous = {sig: signal.signal(sig, _on_signal) for sig in _SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _requested.clear()
