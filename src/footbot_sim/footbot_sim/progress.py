"""Progress of a batch of episodes on stderr: a `run_episodes` progress callback for the command lines.

It writes to a terminal stream only (no files); it lives on the ground floor beside `run_episodes`
because both ibug_controller (the bug zoo) and evolution_manager (evaluation) show it.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


class ProgressBar:
    """Progress of a batch of episodes on stderr (a `run_episodes` progress callback).

    On a terminal it is a tqdm bar (robots finished, with the tick); in a log or a pipe it writes one plain
    line per update instead of carriage-return redraws: at most one per `log_every_s` seconds, plus the
    last one.
    """

    def __init__(
        self, total: int, label: str = "", stream: TextIO | None = None, log_every_s: float = 10.0
    ) -> None:
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.log_every_s = log_every_s
        self.started = time.perf_counter()
        self._last_line = self.started
        self._last: tuple[int, int] | None = None  # (tick, robots done) of the latest update
        self._printed: tuple[int, int] | None = None  # ... and of the latest plain line
        self._bar: Any = None
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=label, unit="robot", file=self.stream, dynamic_ncols=True)

    def __call__(self, tick: int, n_done: int, *_: Any) -> None:
        """The progress callback: `tick` just simulated and `n_done` robots finished (n_total is ignored)."""
        self._last = (tick, n_done)
        if self._bar is not None:
            self._bar.set_postfix_str(f"tick {tick}", refresh=False)
            self._bar.update(n_done - self._bar.n)
            return
        now = time.perf_counter()
        if now - self._last_line >= self.log_every_s:
            self._last_line = now
            self._line(tick, n_done, now)

    def _line(self, tick: int, n_done: int, now: float) -> None:
        self._printed = (tick, n_done)
        self.stream.write(
            f"{self.label}: {n_done}/{self.total} robots done, tick {tick}, {now - self.started:.1f} s\n"
        )
        self.stream.flush()

    def close(self) -> None:
        """Close the bar, or write the last plain line if it was not printed yet."""
        if self._bar is not None:
            self._bar.close()
        elif self._last is not None and self._last != self._printed:
            self._line(*self._last, time.perf_counter())
