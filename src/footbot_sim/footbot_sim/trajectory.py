"""Trajectory CSV files: header `tick,x_m,y_m`, one row per tick, tick 0 = the start pose.

Writes are atomic (a temporary sibling renamed over the target), so a killed run never leaves a
half-written trajectory. Reading refuses files over `MAX_TRAJECTORY_BYTES` and raises
`TrajectoryFormatError` (a ValueError) naming the file and line for anything malformed.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

HEADER = ("tick", "x_m", "y_m")
MAX_TRAJECTORY_BYTES = 256 << 20  # ~5 M ticks of full-precision rows; an episode has at most a few 1000


class TrajectoryFormatError(ValueError):
    """A malformed trajectory CSV (the message names the file, the line and the problem)."""


def write_trajectory_csv(path: str | Path, xy: np.ndarray) -> Path:
    """Write float64 [T, 2] positions (metres); full float precision so a re-read is exact. Atomic."""
    points = np.asarray(xy, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{path}: trajectory must be an array of shape [T, 2], got {points.shape}")
    path = Path(path)
    lines = [",".join(HEADER)] + [f"{tick},{float(x)!r},{float(y)!r}" for tick, (x, y) in enumerate(points)]
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with tmp.open("w", newline="") as handle:
            handle.write("\n".join(lines) + "\n")
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, f"{path}: cannot write the trajectory ({exc.strerror})") from None
    return path


def read_trajectory_csv(path: str | Path) -> np.ndarray:
    """Read a trajectory CSV back as float64 [T, 2]; errors name the file and line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such trajectory file")
    size = path.stat().st_size
    if size > MAX_TRAJECTORY_BYTES:
        raise TrajectoryFormatError(
            f"{path}: {size} bytes, larger than the {MAX_TRAJECTORY_BYTES}-byte limit"
        )
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TrajectoryFormatError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    # Plain comma-separated numbers: no quoting to honour, so a split per line is the whole format.
    rows = text.splitlines()
    if not rows or tuple(cell.strip() for cell in rows[0].split(",")) != HEADER:
        raise TrajectoryFormatError(f"{path}: line 1: expected header {','.join(HEADER)!r}")
    while rows and not rows[-1].strip():
        rows.pop()  # trailing blank lines
    points = np.empty((len(rows) - 1, 2), dtype=np.float64)
    for i, raw in enumerate(rows[1:]):
        line = i + 2
        row = raw.split(",")
        if len(row) != 3:
            raise TrajectoryFormatError(
                f"{path}: line {line}: expected 3 fields (tick,x_m,y_m), got {len(row)}"
            )
        try:
            tick, x, y = int(row[0]), float(row[1]), float(row[2])
        except ValueError:
            shown = raw if len(raw) <= 60 else raw[:57] + "..."
            raise TrajectoryFormatError(f"{path}: line {line}: not numbers: {shown!r}") from None
        if tick != i:
            raise TrajectoryFormatError(
                f"{path}: line {line}: tick {tick}, expected {i} (ticks count up from 0)"
            )
        if not (math.isfinite(x) and math.isfinite(y)):
            raise TrajectoryFormatError(f"{path}: line {line}: position must be finite")
        points[i] = (x, y)
    return points
