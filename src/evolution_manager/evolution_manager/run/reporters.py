"""What a run reports, as reporters behind one small protocol (in the manner of neat-python's reporters).

The loop (run.loop.Evolution) computes a generation's row and test rows; each reporter turns them into
one output: `CsvReporter` (generations.csv, test_evals.csv), `RunLogReporter` (the MCAP run log),
`StdoutReporter` (progress lines with an ETA; no argument needed), `CheckpointReporter` (checkpoints/)
and `ProgressReporter` (a tqdm bar on a terminal). `Reporter` is the protocol, with no-op defaults;
`evolve` (the in-memory search) drives the same protocol. Reporters are called in list order; at a
checkpoint the CSV files are synced and the run log flushed before the checkpoint is written, so a resume
finds every file at least as far as its newest checkpoint (and cuts the rest back).
"""

from __future__ import annotations

import math
import sys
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
        """`start`, `resume` (after `generation`), `solved` (`evolve` reached its fitness threshold) or
        `finish`."""
        return None

    def attach(self, generations: int | None, state: Callable[[], Any]) -> None:
        """`evolve` (the in-memory search) starts: its planned generations (None: until the fitness
        threshold) and `state()`, its current EvolveResult. The run loop does not call it."""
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
    """Progress lines: one per generation with an ETA, one per test evaluation (as neat-python's
    StdOutReporter). Every argument is optional: `stream` (default sys.stdout, read at each line),
    `run_dir` (named when a run resumes), `generations` (the planned count, for `G/N` and the ETA;
    `evolve` gives it through `attach`). The robot-steps/s column appears only for a task with robots."""

    def __init__(
        self, stream: TextIO | None = None, run_dir: Path | None = None, generations: int | None = None
    ) -> None:
        self.stream = stream
        self.run_dir = run_dir
        self.generations = generations
        self._session_seconds = 0.0  # sum of this session's generation_s (no start-up, no compile)
        self._session_generations = 0
        self._best: float | None = None  # the best fitness of the latest generation

    def attach(self, generations: int | None, state: Callable[[], Any]) -> None:
        """`evolve` starts: take its planned generations unless given here."""
        if self.generations is None:
            self.generations = generations

    def say(self, text: str) -> None:
        """One line of progress (also used by the loop for its own notices)."""
        print(text, file=self.stream if self.stream is not None else sys.stdout, flush=True)

    def generation(self, row: Mapping[str, Any]) -> None:
        """`gen G/N  best …  mean …  species …  [robot-steps/s]  s/gen  ETA`."""
        self._session_generations += 1
        self._session_seconds += float(row["generation_s"])
        self._best = float(row["best"])
        steps = float(row.get("robot_steps_per_s", 0.0) or 0.0)
        text = (
            f"gen {row['generation']}{'' if self.generations is None else f'/{self.generations}'}  "
            f"best {row['best']:.4g}  mean {row['mean']:.4g}  species {row['species']}  "
            f"{f'{steps:.3g} robot-steps/s  ' if steps > 0 else ''}{row['generation_s']:.2f} s/gen"
        )
        if self.generations is not None:
            remaining = self.generations - int(row["generation"])
            per_gen = self._session_seconds / self._session_generations
            text += f"  ETA {duration(remaining * per_gen)}"
        self.say(text)

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """`test @ gen G: K genomes x E envs in S s; best success P %`."""
        best = max(float(row["success_rate"]) for row in rows)
        self.say(
            f"  test @ gen {generation}: {len(rows)} genomes x {rows[0]['n_envs']} envs in "
            f"{seconds:.1f} s; best success {100 * best:.1f} %"
        )

    def event(self, generation: int, name: str) -> None:
        """Say when a run resumes or reaches its fitness threshold (start and finish go without a line)."""
        if name == "resume":
            where = f"{self.run_dir} " if self.run_dir is not None else ""
            self.say(f"neatnav evolve: resuming {where}after generation {generation}")
        elif name == "solved":
            best = "" if self._best is None else f" (best {self._best:.4g})"
            self.say(f"fitness threshold reached at generation {generation}{best}")


class ProgressReporter(Reporter):
    """Progress of a search: on a terminal a tqdm bar over the generations (best and mean fitness beside
    it); in a log or a pipe one plain line per generation instead (StdoutReporter's, to the same stream).
    `stream`: default sys.stderr; `generations`: the planned count (`evolve` gives it through `attach`)."""

    def __init__(self, stream: TextIO | None = None, generations: int | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.generations = generations
        self.lines = StdoutReporter(self.stream, generations=generations)
        self._bar: Any = None

    def attach(self, generations: int | None, state: Callable[[], Any]) -> None:
        """`evolve` starts: take its planned generations unless given here."""
        if self.generations is None:
            self.generations = generations
        self.lines.attach(self.generations, state)

    def event(self, generation: int, name: str) -> None:
        """Open the bar at start or resume (on a terminal); the plain lines say what StdoutReporter says."""
        isatty = getattr(self.stream, "isatty", None)
        if name in ("start", "resume") and self._bar is None and isatty is not None and isatty():
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.generations, initial=generation, unit="gen", file=self.stream, dynamic_ncols=True
            )
        elif self._bar is None:
            self.lines.event(generation, name)
        elif name == "solved":
            self._bar.write(f"fitness threshold reached at generation {generation}", file=self.stream)

    def generation(self, row: Mapping[str, Any]) -> None:
        """Advance the bar by one generation, or write the generation's line."""
        if self._bar is None:
            self.lines.generation(row)
            return
        self._bar.set_postfix_str(f"best {row['best']:.4g} mean {row['mean']:.4g}", refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def duration(seconds: float) -> str:
    """`1h02m` or `3m05s` (`?` for an unknown time)."""
    if not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m" if hours else f"{minutes}m{secs:02d}s"
