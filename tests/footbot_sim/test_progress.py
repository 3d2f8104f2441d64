"""The episode progress display: a tqdm bar on a terminal, plain lines (no carriage returns) in logs."""

from __future__ import annotations

import io

from footbot_sim.progress import ProgressBar


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_logs_get_one_plain_line_per_update() -> None:
    log = io.StringIO()
    bar = ProgressBar(10, "ibug", stream=log, log_every_s=0.0)
    for tick in (1, 2, 3):
        bar(tick, 3 * tick, 10)
    bar.close()
    assert "\r" not in log.getvalue()
    assert [line.split(",")[0] for line in log.getvalue().splitlines()] == [
        "ibug: 3/10 robots done",
        "ibug: 6/10 robots done",
        "ibug: 9/10 robots done",
    ]


def test_quiet_logs_between_lines_and_a_final_line() -> None:
    log = io.StringIO()
    bar = ProgressBar(4, "run", stream=log, log_every_s=3600.0)
    for tick in range(1, 50):
        bar(tick, min(4, tick // 10), 4)
    bar.close()
    lines = log.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("run: 4/4 robots done, tick 49")


def test_terminal_gets_a_tqdm_bar() -> None:
    term = _Terminal()
    bar = ProgressBar(5, "eval", stream=term)
    bar(1, 2, 5)
    bar(2, 5, 5)
    bar.close()
    assert "eval" in term.getvalue() and "5/5" in term.getvalue()
