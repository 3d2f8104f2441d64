"""What a run reports, as reporters behind one small protocol (in the manner of neat-python's reporters).

The loop (run.loop.Evolution) computes a generation's row and test rows; each reporter turns them into
one output: `CsvReporter` (generations.csv, test_evals.csv), `RunLogReporter` (the MCAP run log),
`StdoutReporter` (progress lines with an ETA) and `CheckpointReporter` (checkpoints/). `Reporter` is the
protocol, with no-op defaults. Reporters are called in list order; at a checkpoint the CSV files are
synced and the run log flushed before the checkpoint is written, so a resume finds every file at least
as far as its newest checkpoint (and cuts the rest back).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from evolution_manager.run.checkpoint import save_checkpoint
from evolution_manager.run.csvlog import CsvLog
from evolution_manager.run.rows import GenerationRow, TestRow
from evolution_manager.run.runlog import RunLog

# The run log keeps a summary of each generation and test row (the CSV files have every column).
GENERATION_LOG_FIELDS = GenerationRow.columns_where("log")
TEST_LOG_FIELDS = TestRow.columns_where("log")


class Reporter:
    """One output of a run. The loop calls every method; these defaults do nothing, so a reporter
    overrides only what it writes (neat-python's BaseReporter)."""

    def generation(self, row: Mapping[str, Any]) -> None:
        """A generation finished: its generations.csv row (times in s)."""
        return None

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """Genomes were tested on the test set at `generation` (one test_evals.csv row each, `seconds` s)."""
        return None

    def event(self, generation: int, name: str) -> None:
        """`start`, `resume` (after `generation`) or `finish`."""
        return None

    def checkpoint(self, generation: int) -> None:
        """A checkpoint is due after `generation` (called on every reporter, in list order)."""
        return None

    def close(self) -> None:
        """The loop stopped (normally, by stop_after, or by an exception)."""
        return None


class CsvReporter(Reporter):
    """generations.csv and, when the run tests genomes, test_evals.csv (appended; synced at checkpoints)."""

    def __init__(self, run_dir: Path, generation_columns: Sequence[str], test_columns: Sequence[str] | None):
        self.generations = CsvLog(run_dir / "generations.csv", list(generation_columns))
        self.tests = CsvLog(run_dir / "test_evals.csv", list(test_columns)) if test_columns else None

    def generation(self, row: Mapping[str, Any]) -> None:
        """Append the row to generations.csv."""
        self.generations.write(dict(row))

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """Append the rows to test_evals.csv."""
        if self.tests is None:
            raise ValueError("test rows reported to a run without test evaluations")
        for row in rows:
            self.tests.write(dict(row))

    def checkpoint(self, generation: int) -> None:
        """Sync both files to disk (before the checkpoint that points past their rows)."""
        self.generations.sync()
        if self.tests is not None:
            self.tests.sync()

    def close(self) -> None:
        """Close both files."""
        self.generations.close()
        if self.tests is not None:
            self.tests.close()


class RunLogReporter(Reporter):
    """The MCAP run log: a summary message per generation and per test row, and the run's events."""

    def __init__(self, runlog: RunLog) -> None:
        self.runlog = runlog

    def generation(self, row: Mapping[str, Any]) -> None:
        """A /neatnav/generation message with the row's summary fields."""
        self.runlog.add("/neatnav/generation", {k: row[k] for k in GENERATION_LOG_FIELDS})

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """A /neatnav/test_eval message per tested genome."""
        for row in rows:
            self.runlog.add("/neatnav/test_eval", {k: row[k] for k in TEST_LOG_FIELDS})

    def event(self, generation: int, name: str) -> None:
        """A /neatnav/event message."""
        self.runlog.add("/neatnav/event", {"generation": generation, "event": name})

    def checkpoint(self, generation: int) -> None:
        """Rewrite runlog.mcap (atomically) with everything so far."""
        self.runlog.flush()


class CheckpointReporter(Reporter):
    """checkpoints/gen_GGGGGG.json (+ .npz): the search's and the loop's state, from `state()`."""

    def __init__(self, run_dir: Path, config_digest: str, state: Callable[[], dict[str, Any]]) -> None:
        self.run_dir = run_dir
        self.config_digest = config_digest
        self.state = state

    def checkpoint(self, generation: int) -> None:
        """Write checkpoints/gen_<generation> (atomic; the newest two are kept)."""
        save_checkpoint(self.run_dir, generation, self.config_digest, self.state())


class StdoutReporter(Reporter):
    """Progress lines (to stderr by default): one per generation with an ETA, one per test evaluation."""

    def __init__(self, stream: TextIO, run_dir: Path, generations: int) -> None:
        self.stream = stream
        self.run_dir = run_dir
        self.generations = generations
        self._session_seconds = 0.0  # sum of this session's generation_s (no start-up, no compile)
        self._session_generations = 0

    def say(self, text: str) -> None:
        """One line of progress (also used by the loop for its own notices)."""
        print(text, file=self.stream, flush=True)

    def generation(self, row: Mapping[str, Any]) -> None:
        """`gen G/N  best …  mean …  species …  robot-steps/s  s/gen  ETA`."""
        self._session_generations += 1
        self._session_seconds += float(row["generation_s"])
        remaining = self.generations - int(row["generation"])
        per_gen = self._session_seconds / self._session_generations
        self.say(
            f"gen {row['generation']}/{self.generations}  best {row['best']:.4g}  "
            f"mean {row['mean']:.4g}  species {row['species']}  "
            f"{row['robot_steps_per_s']:.3g} robot-steps/s  {row['generation_s']:.2f} s/gen  "
            f"ETA {duration(remaining * per_gen)}"
        )

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """`test @ gen G: K genomes x E envs in S s; best success P %`."""
        best = max(float(row["success_rate"]) for row in rows)
        self.say(
            f"  test @ gen {generation}: {len(rows)} genomes x {rows[0]['n_envs']} envs in "
            f"{seconds:.1f} s; best success {100 * best:.1f} %"
        )

    def event(self, generation: int, name: str) -> None:
        """Say when a run resumes (start and finish go without a line)."""
        if name == "resume":
            self.say(f"neatnav evolve: resuming {self.run_dir} after generation {generation}")


def duration(seconds: float) -> str:
    """`1h02m` or `3m05s` (`?` for an unknown time)."""
    if not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m" if hours else f"{minutes}m{secs:02d}s"
