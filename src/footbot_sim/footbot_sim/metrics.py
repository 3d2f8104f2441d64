"""Episode metrics of the paper: trajectory/A* ratio (facts §6) and summary helpers."""

from __future__ import annotations

from typing import Any

import numpy as np

STOP_RADIUS_OFFSET_M = 1.0  # the paper adds the 1 m test stop radius to every path, training included


def traj_astar_ratio(path_length_m: Any, astar_original_m: Any) -> np.ndarray:
    """T = (path + 1 m) / L*, element-wise; computed whether or not the robot finished.

    The project's one trajectory ratio: the bearing fitness, the test metrics and the experiment files
    all use it (ValueError on an A* length that is not finite and > 0, or a negative path).
    """
    path = np.asarray(path_length_m, dtype=np.float64)
    astar = np.asarray(astar_original_m, dtype=np.float64)
    if np.any(~np.isfinite(astar)) or np.any(astar <= 0):
        raise ValueError(f"astar_original_m: A* lengths must be finite and > 0, got min {np.min(astar)}")
    if np.any(path < 0):
        raise ValueError("path_length_m: path lengths must be >= 0")
    return (path + STOP_RADIUS_OFFSET_M) / astar


def mean(values: Any) -> float:
    """Mean as a float; NaN for no values (instead of numpy's warning)."""
    arr = np.asarray(values, dtype=np.float64)
    return float(arr.mean()) if arr.size else float("nan")


def median(values: Any) -> float:
    """Median as a float; NaN for no values (instead of numpy's warning)."""
    arr = np.asarray(values, dtype=np.float64)
    return float(np.median(arr)) if arr.size else float("nan")


def success_rate(success: Any) -> float:
    """Fraction (0..1) of successful episodes."""
    arr = np.asarray(success, dtype=bool)
    return float(arr.mean()) if arr.size else float("nan")


def summarize_episodes(success: Any, path_length_m: Any, astar_original_m: Any) -> dict[str, float]:
    """n, success rate and mean / median trajectory ratio over all episodes (failures included)."""
    ratios = traj_astar_ratio(path_length_m, astar_original_m)
    return {
        "n": int(np.asarray(success).size),
        "success_rate": success_rate(success),
        "traj_astar_mean": mean(ratios),
        "traj_astar_median": median(ratios),
    }
