"""Append-only CSV tables of a run, and their truncation to a checkpoint on resume."""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from evolution_manager.run.atomic import atomic_write_text, named_os_error


class CsvLog:
    """One CSV file written a row at a time (flushed, so a kill loses at most the row being written)."""

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._handle = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115 (kept open)
        self._writer = csv.DictWriter(self._handle, fieldnames=self.columns, extrasaction="raise")
        if new:
            self._writer.writeheader()
            self._handle.flush()

    def write(self, row: dict[str, Any]) -> None:
        """Append one row (missing columns stay empty)."""
        try:
            self._writer.writerow({k: _cell(row.get(k, "")) for k in self.columns})
            self._handle.flush()
        except OSError as exc:
            raise named_os_error(exc, self.path) from None

    def sync(self) -> None:
        """Make every row so far durable (before a checkpoint refers to them)."""
        try:
            self._handle.flush()
            os.fsync(self._handle.fileno())
        except OSError as exc:
            raise named_os_error(exc, self.path) from None

    def close(self) -> None:
        """Flush and close the file."""
        if not self._handle.closed:
            self._handle.close()


def _cell(value: Any) -> Any:
    # repr-exact floats: the resume test compares fitness columns for identity.
    return repr(float(value)) if isinstance(value, float) else value


def read_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file as dicts of strings."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def truncated_text(path: Path, columns: Sequence[str], keep_through: int, *, required: int | None) -> str:
    """The CSV without rows after generation `keep_through` (and without a half-written last line).

    `required`: the table must hold exactly the generations 1..required (generations.csv); raises
    ValueError naming the file and line when it does not, so a corrupt run is never resumed.
    """
    path = Path(path)
    if not path.exists():
        if required:
            raise ValueError(f"{path}: missing, but the checkpoint is at generation {required}")
        return ""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]  # a row cut short by the kill
    if not lines and keep_through == 0:
        lines = [",".join(columns) + "\r\n"]  # nothing written yet (a kill or a full disk): a fresh start
    reader = csv.reader(io.StringIO("".join(lines)))
    header = next(reader, None)
    if header != list(columns):
        raise ValueError(f"{path}: line 1: header {header} does not match the expected columns")
    kept: list[list[str]] = []
    for line_no, row in enumerate(reader, start=2):
        try:
            generation = int(row[0])
        except (IndexError, ValueError):
            raise ValueError(f"{path}: line {line_no}: malformed row {row!r}") from None
        if len(row) != len(columns):
            if generation <= keep_through:
                raise ValueError(f"{path}: line {line_no}: {len(row)} fields, expected {len(columns)}")
            continue
        if generation <= keep_through:
            kept.append(row)
    if required is not None and [int(r[0]) for r in kept] != list(range(1, required + 1)):
        raise ValueError(f"{path}: rows do not cover generations 1..{required} of the checkpoint")
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\r\n")
    writer.writerow(columns)
    writer.writerows(kept)
    return out.getvalue()


def rewrite(path: Path, text: str) -> None:
    """Replace a CSV file with `text`, atomically."""
    atomic_write_text(path, text)
