"""What a campaign prints while it runs, and how it shares the cores out among its jobs.

`thread_budget(jobs)`: numba threads per job so that jobs × threads ≤ cores (a job runs one evolutionary
run in-process; its kernels use that many threads), with a line saying why when that cannot hold.

`CampaignProgress`: one line per call, e.g.
    campaign 3/8 done, 2 running (neat/seed_002 gen 41/60, neat-gru/seed_002 gen 38/60), 3 left, ETA 12m30s
The generation a running job has reached is read from its generations.csv (complete lines). The ETA is
the generations left divided by the campaign's generation rate, measured from the moment every running
job has finished a generation in this session, so the one-time compile and start-up are not in it.
Until that rate exists, the ETA is estimated from the generation times the runs have logged
(`generation_s`: the median of each run, so the first generation's compile does not weigh; a run with
none yet takes the median of the others), the work left being shared among the running jobs, and shown
as `ETA ~5m10s`; it is "?" only before any run has logged a generation.
"""

from __future__ import annotations

import csv
import io
import math
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from evolution_manager.run.reporters import duration


def available_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def thread_budget(jobs: int, cores: int | None = None) -> tuple[int, str]:
    """(numba threads per job, a note when jobs × threads > cores cannot be avoided, else "")."""
    cores = cores or available_cores()
    threads = max(1, cores // max(1, jobs))
    note = ""
    if jobs * threads > cores:
        note = (
            f"{jobs} jobs on {cores} cores: oversubscribed, as each job needs at least one thread "
            f"(use --jobs {cores} or fewer to give each job a core of its own)"
        )
    return threads, note


def completed_generations(run_dir: Path) -> int:
    """Rows of RUN/generations.csv whose line is complete (0 before the first generation)."""
    try:
        with open(Path(run_dir) / "generations.csv", "rb") as handle:
            data = handle.read()
    except OSError:
        return 0
    return max(0, data.count(b"\n") - 1)


def generation_seconds(run_dir: Path) -> list[float]:
    """The `generation_s` column of RUN/generations.csv (complete lines; [] when it has none)."""
    try:
        data = (Path(run_dir) / "generations.csv").read_bytes()
    except OSError:
        return []
    text = data[: data.rfind(b"\n") + 1].decode("utf-8", "replace")
    seconds = []
    for row in csv.DictReader(io.StringIO(text)):
        try:
            value = float(row.get("generation_s") or "nan")
        except ValueError:
            continue
        if math.isfinite(value) and value >= 0:
            seconds.append(value)
    return seconds


def estimated_seconds_left(left: dict[str, int], seconds: dict[str, list[float]], jobs: int) -> float:
    """Wall time for `left` generations per run at their logged generation times, shared by `jobs`
    parallel jobs; nan when no run has logged a generation time yet."""
    per_run = {d: statistics.median(s) for d, s in seconds.items() if s}
    if not per_run:
        return float("nan")
    typical = statistics.median(per_run.values())
    work = sum(n * per_run.get(d, typical) for d, n in left.items())
    return work / max(1, jobs)


class CampaignProgress:
    """Progress lines of a campaign (see the module docstring); `targets` = run dir -> generations."""

    def __init__(
        self, targets: dict[str, int], root: Path, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        self.targets = dict(targets)
        self.root = Path(root)
        self.clock = clock
        self.at_start = {d: completed_generations(Path(d)) for d in self.targets}
        self._reference: tuple[float, int] | None = None  # (time, total generations) where the rate starts

    def _name(self, run_dir: str) -> str:
        path = Path(run_dir)
        return path.relative_to(self.root).as_posix() if self.root in path.parents else path.name

    def line(self, running: list[str], finished: set[str]) -> str:
        """The progress line now (`running`: run dirs being worked on; `finished`: done)."""
        now = self.clock()
        done = {d: self.targets[d] if d in finished else completed_generations(Path(d)) for d in self.targets}
        total = sum(min(done[d], self.targets[d]) for d in self.targets)
        left = sum(max(0, self.targets[d] - done[d]) for d in self.targets)
        if self._reference is None and running and all(done[d] > self.at_start[d] for d in running):
            self._reference = (now, total)
        eta, approx = float("nan"), ""
        if left == 0:
            eta = 0.0
        elif self._reference is not None and total > self._reference[1] and now > self._reference[0]:
            eta = left * (now - self._reference[0]) / (total - self._reference[1])
        else:  # no measured campaign rate yet: the runs' own generation times
            remaining = {d: max(0, self.targets[d] - done[d]) for d in self.targets if d not in finished}
            seconds = {d: generation_seconds(Path(d)) for d in self.targets if done[d] > 0}
            eta = estimated_seconds_left(remaining, seconds, len(running))
            approx = "~" if math.isfinite(eta) else ""
        waiting = len(self.targets) - len(finished) - len(running)
        jobs = ", ".join(f"{self._name(d)} gen {done[d]}/{self.targets[d]}" for d in running)
        return (
            f"campaign {len(finished)}/{len(self.targets)} done, {len(running)} running"
            f"{f' ({jobs})' if jobs else ''}, {waiting} left, ETA {approx}{duration(eta)}"
        )
