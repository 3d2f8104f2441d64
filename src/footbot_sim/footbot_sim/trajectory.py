"""Trajectory CSV files: header `tick,x_m,y_m`, one row per tick, tick 0 = the start pose."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

HEADER = ("tick", "x_m", "y_m")


def write_trajectory_csv(path: str | Path, xy: np.ndarray) -> Path:
    """Write float64 [T, 2] positions (metres); full float precision so a re-read is exact."""
    points = np.asarray(xy, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"{path}: trajectory must be an array of shape [T, 2], got {points.shape}")
    path = Path(path)
    with path.open("w", newline="") as handle:
        handle.write(",".join(HEADER) + "\n")
        for tick, (x, y) in enumerate(points):
            handle.write(f"{tick},{float(x)!r},{float(y)!r}\n")
    return path


def read_trajectory_csv(path: str | Path) -> np.ndarray:
    """Read a trajectory CSV back as float64 [T, 2]; errors name the file and line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such trajectory file")
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    if not rows or tuple(cell.strip() for cell in rows[0]) != HEADER:
        raise ValueError(f"{path}: line 1: expected header {','.join(HEADER)!r}")
    points = np.empty((len(rows) - 1, 2), dtype=np.float64)
    for i, row in enumerate(rows[1:]):
        line = i + 2
        if len(row) != 3:
            raise ValueError(f"{path}: line {line}: expected 3 fields (tick,x_m,y_m), got {len(row)}")
        try:
            tick, x, y = int(row[0]), float(row[1]), float(row[2])
        except ValueError:
            raise ValueError(f"{path}: line {line}: not numbers: {','.join(row)!r}") from None
        if tick != i:
            raise ValueError(f"{path}: line {line}: tick {tick}, expected {i} (ticks count up from 0)")
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"{path}: line {line}: position must be finite")
        points[i] = (x, y)
    return points
