"""Where a campaign stands, and publishing its finished runs' small outputs (issue 20).

A long campaign is run in pieces, on this machine or a fresh one (it resumes from `campaign.toml` and the
run directories). Two things make that routine:

- `run.campaign.campaign_status(DIR)` (`run_state` of each run of the spec): done / running (a live
  writer holds its lock) / stopped (started, no live writer: the next campaign call resumes it) /
  waiting (not started), with the generations done and the projected time left, from the generation
  times the runs logged.
- `publish_run(RUN, DEST)`: a finished run's small outputs (config, generations.csv, test_evals.csv, the
  run log, the best and tested genomes, DONE) copied to DEST, never its checkpoints, so that each run can
  be committed as soon as it finishes and a lost machine costs only the unfinished runs (which restart
  from their seeds: deterministic). The copy is built beside DEST and renamed into place.
"""

from __future__ import annotations

import csv
import math
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from evolution_manager.run.rundir import RunDirBusyError, lock_run_dir, refuse_links

# What a published run holds: everything a report reads, nothing to resume from.
PUBLISHED_FILES = ("config.toml", "generations.csv", "test_evals.csv", "runlog.mcap", "DONE")
PUBLISHED_DIRS = ("genomes",)
STATES = ("done", "running", "stopped", "waiting")


@dataclass(frozen=True)
class RunState:
    """One run of a campaign: where it stands."""

    run_dir: Path
    state: str  # one of STATES
    generations: int  # complete rows of generations.csv
    target: int  # generations the campaign asks of it
    generation_s: float  # summed generation times logged so far (s)


def _generation_seconds(run_dir: Path) -> tuple[int, float]:
    """(complete rows, summed generation_s) of RUN/generations.csv; (0, 0.0) when there is none."""
    try:
        with open(run_dir / "generations.csv", newline="", encoding="utf-8") as handle:
            lines = handle.read().splitlines(keepends=True)
    except (OSError, UnicodeDecodeError):
        return 0, 0.0
    complete = [line for line in lines if line.endswith("\n")]  # a killed writer's last line may be cut
    rows, seconds = 0, 0.0
    for row in csv.DictReader(complete):
        try:
            value = float(row.get("generation_s") or "nan")
        except ValueError:
            continue
        rows += 1
        if math.isfinite(value) and value >= 0.0:
            seconds += value
    return rows, seconds


def run_state(run_dir: Path, target: int) -> RunState:
    """Where the run in RUN_DIR stands (its DONE, config.toml, lock and generations.csv)."""
    generations, seconds = _generation_seconds(run_dir)
    if (run_dir / "DONE").is_file():
        state = "done"
    elif not (run_dir / "config.toml").is_file():
        state = "waiting"
    else:
        try:
            lock_run_dir(run_dir).release()
            state = "stopped"
        except RunDirBusyError:
            state = "running"
    return RunState(run_dir, state, generations, target, seconds)


def projected_seconds_left(states: Sequence[RunState], jobs: int) -> float:
    """Seconds until every run is done with `jobs` runs at a time: the generations left times the mean
    logged time per generation (NaN before any generation was logged)."""
    logged = sum(s.generations for s in states)
    if logged == 0:
        return math.nan
    per_generation = sum(s.generation_s for s in states) / logged
    left = sum(max(0, s.target - s.generations) for s in states if s.state != "done")
    return left * per_generation / max(1, jobs)


def status_text(out_dir: Path, states: Sequence[RunState], jobs: int) -> str:
    """`neatnav campaign --status`: one line per run, then the counts and the projected time left."""
    from evolution_manager.run.reporters import duration

    lines = []
    for s in states:
        name = s.run_dir.relative_to(out_dir).as_posix() if out_dir in s.run_dir.parents else str(s.run_dir)
        lines.append(f"  {name:<24} {s.state:<8} gen {s.generations}/{s.target}")
    counts = ", ".join(f"{sum(s.state == state for s in states)} {state}" for state in STATES)
    left = projected_seconds_left(states, jobs)
    lines.append(
        f"campaign {out_dir}: {len(states)} runs: {counts}; projected time left "
        f"{duration(left)} at {jobs} run(s) at a time (from the logged generation times)"
    )
    return "\n".join(lines)


def publish_run(run_dir: Path, dest: Path) -> bool:
    """Copy a finished run's small outputs to DEST (replacing an older copy); False when the run is not
    finished. A run holding a symbolic link (or FIFO, device) anywhere is refused with
    `run.rundir.refuse_links`'s RunDirError, before anything is copied."""
    run_dir, dest = Path(run_dir), Path(dest)
    if not (run_dir / "DONE").is_file():
        return False
    refuse_links(run_dir)  # as a resume does: nothing in the run is followed
    dest.parent.mkdir(parents=True, exist_ok=True)
    staging = dest.parent / f".{dest.name}.publish-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        for name in PUBLISHED_FILES:
            if (run_dir / name).is_file():
                shutil.copy2(run_dir / name, staging / name)
        for name in PUBLISHED_DIRS:
            if (run_dir / name).is_dir():
                shutil.copytree(run_dir / name, staging / name)
        old = dest.parent / f".{dest.name}.old-{os.getpid()}"
        if dest.exists():
            dest.rename(old)
        staging.rename(dest)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return True


def same_rows(run_dir: Path, dest: Path) -> bool:
    """The published copy holds the run's generations.csv as it is now (an extended run is republished)."""
    try:
        return (run_dir / "generations.csv").read_bytes() == (dest / "generations.csv").read_bytes()
    except OSError:
        return False
