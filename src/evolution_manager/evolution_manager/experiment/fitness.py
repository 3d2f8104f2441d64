"""Fitness functions of the paper (facts §7) and the aggregation of trials per genome.

All functions work on arrays shaped [..., n_trials] so that a whole generation is scored at once.
"""

from __future__ import annotations

import numpy as np
from footbot_sim.metrics import traj_astar_ratio

# The no-bearing generator's constant sqrt(14^2 + 14^2), kept even in the 10 m arena (facts §7).
NO_BEARING_L_M = float(np.sqrt(14.0**2 + 14.0**2))
CRASH_DIVISOR = 10.0
AGGREGATIONS = ("mean", "median")


def bearing_fitness(
    success: np.ndarray, collided: np.ndarray, path_length_m: np.ndarray, astar_m: np.ndarray
) -> np.ndarray:
    """f1 = 1/sqrt(T) if the target was reached else 0; divided by 10 after any crash; >= 0.

    T = (path + 1 m) / A* (footbot_sim.metrics.traj_astar_ratio, original A* convention).
    """
    ratio = traj_astar_ratio(path_length_m, astar_m)
    reached = np.asarray(success, dtype=bool)
    # Guard the sqrt only where it is used: a failed robot scores 0 whatever its ratio.
    score = np.where(reached, 1.0 / np.sqrt(np.where(reached, ratio, 1.0)), 0.0)
    score = np.where(np.asarray(collided, dtype=bool), score / CRASH_DIVISOR, score)
    return np.maximum(score, 0.0)


def no_bearing_fitness(final_distance_m: np.ndarray, collided: np.ndarray) -> np.ndarray:
    """f2 = (L - d)^3 with L = 19.799 m; after a crash (L - d)/10 is cubed."""
    margin = NO_BEARING_L_M - np.asarray(final_distance_m, dtype=np.float64)
    margin = np.where(np.asarray(collided, dtype=bool), margin / CRASH_DIVISOR, margin)
    return margin**3


def aggregate_trials(per_trial: np.ndarray, how: str = "mean") -> np.ndarray:
    """One fitness per genome from [n_genomes, n_trials]: the paper's mean or HEAD's median."""
    values = np.asarray(per_trial, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] == 0:
        raise ValueError(f"aggregate_trials: expected [n_genomes, n_trials>0], got shape {values.shape}")
    if how == "mean":
        return values.mean(axis=1)
    if how == "median":
        # numpy's median averages the two middle values for an even count, as HEAD does.
        return np.median(values, axis=1)
    raise ValueError(f"aggregation: unknown value {how!r} (expected one of {', '.join(AGGREGATIONS)})")
