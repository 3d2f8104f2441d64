"""Checkpoints of an in-memory search (`evolve`), as neat-python's `Checkpointer` / `restore_checkpoint`.

    from evolution_manager import Checkpointer, evolve, restore_checkpoint

    evolve(fitness, generations=100, seed=1, reporters=[Checkpointer(10, filename_prefix="ckpt-")])
    # ... later, or after a crash: continue from generation 50 up to 100, exactly as if never stopped
    result = evolve(fitness, generations=100, resume=restore_checkpoint("ckpt-50.json"))

A checkpoint is one JSON file, `EvolveResult.state_dict()` (the population with its RNG, the best genome,
the rows so far), written atomically; nothing is pickled, so a checkpoint from anyone is safe to load.
Floats are written exactly, so a restored search continues bit for bit. (Run directories of `neatnav
evolve` have their own checkpoints: evolution_manager.run.checkpoint.)
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from evolution_manager.api import EvolveResult, EvolveStateError
from evolution_manager.run.atomic import atomic_write_json
from evolution_manager.run.reporters import Reporter


def save_checkpoint(result: EvolveResult, path: str | Path) -> Path:
    """Write `result` (an `evolve` result or a Checkpointer's state) to the JSON file `path`, atomically."""
    path = Path(path)
    atomic_write_json(path, result.state_dict())
    return path


def restore_checkpoint(path: str | Path) -> EvolveResult:
    """The search saved in `path`, ready for `evolve(..., resume=...)` (EvolveStateError naming the file)."""
    path = Path(path)
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise EvolveStateError(f"{path}: unreadable checkpoint ({exc})") from None
    except RecursionError:
        raise EvolveStateError(f"{path}: unreadable checkpoint (nested too deeply)") from None
    return EvolveResult.from_state(state, str(path))


class Checkpointer(Reporter):
    """A reporter that saves the search every `generation_interval` generations and/or every
    `time_interval_seconds` seconds (None turns either off), to `{filename_prefix}{generation}.json`,
    and at the end of the search. As neat-python's Checkpointer (also `Checkpointer.restore_checkpoint`)."""

    restore_checkpoint = staticmethod(restore_checkpoint)

    def __init__(
        self,
        generation_interval: int | None = 100,
        time_interval_seconds: float | None = 300.0,
        filename_prefix: str | Path = "neatnav-checkpoint-",
    ) -> None:
        if generation_interval is not None and (
            isinstance(generation_interval, bool)
            or not isinstance(generation_interval, int)
            or generation_interval < 1
        ):
            raise ValueError(
                "Checkpointer: generation_interval must be an integer >= 1 or None, "
                f"got {generation_interval!r}"
            )
        if time_interval_seconds is not None and not time_interval_seconds > 0:
            raise ValueError(
                f"Checkpointer: time_interval_seconds must be > 0 or None, got {time_interval_seconds!r}"
            )
        self.generation_interval = generation_interval
        self.time_interval_seconds = time_interval_seconds
        self.filename_prefix = str(filename_prefix)
        self.written: list[Path] = []  # every checkpoint written, in order
        self._state: Callable[[], EvolveResult] | None = None
        self._last_generation = 0
        self._last_time = time.monotonic()

    def attach(self, generations: int | None, state: Callable[[], Any]) -> None:
        """`evolve` starts: `state()` returns its current EvolveResult."""
        self._state = state
        self._last_generation = state().generation
        self._last_time = time.monotonic()

    def path(self, generation: int) -> Path:
        """The file of the checkpoint after `generation`."""
        return Path(f"{self.filename_prefix}{generation}.json")

    def checkpoint(self, generation: int) -> None:
        """Save when a generation or time interval has passed since the last checkpoint."""
        due_generations = (
            self.generation_interval is not None
            and generation - self._last_generation >= self.generation_interval
        )
        due_time = (
            self.time_interval_seconds is not None
            and time.monotonic() - self._last_time >= self.time_interval_seconds
        )
        if due_generations or due_time:
            self.save(generation)

    def event(self, generation: int, name: str) -> None:
        """At the end of the search, save its last generation (if not saved yet)."""
        if name == "finish" and generation > self._last_generation:
            self.save(generation)

    def save(self, generation: int) -> Path:
        """Write the checkpoint of the current state (after `generation`) now."""
        if self._state is None:
            raise RuntimeError("Checkpointer: not attached to a search (pass it to evolve(reporters=...))")
        path = save_checkpoint(self._state(), self.path(generation))
        self.written.append(path)
        self._last_generation, self._last_time = generation, time.monotonic()
        return path
