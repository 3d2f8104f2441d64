"""The study's published figures (bug-zoo-facts A13) and the statistics we set beside them.

Noise free, 200 environments (`temp2.mat` success, `temp.mat` ratios: path to the first arrival within 1 m
over a padded-grid A*, failures included). WF has no published figure. The App. C logistic regressions of
success on the odometry sigma are given as published (their units are not stated).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

SUCCESS_PERCENT = {"com": 61.5, "com1": 88.5, "bug2": 89.0, "alg1": 88.0, "alg2": 95.0}
MEDIAN_RATIO = {"com": 1.66, "com1": 1.69, "bug2": 2.04, "alg1": 2.30, "alg2": 1.70}
MEAN_RATIO = {"com": 2.76, "com1": 2.47, "bug2": 2.98, "alg1": 3.13, "alg2": 2.37}
# App. C: success ~ logistic(intercept + slope * sigma), odometry noise.
ODOMETRY_LOGISTIC = {
    "com": (0.587, -1.240),
    "com1": (0.800, -3.100),
    "bug2": (0.779, -3.860),
    "alg1": (0.706, -3.480),
    "alg2": (0.847, -3.110),
}
# The targets of issue 21: success within 3 points, median ratio within 15 %.
SUCCESS_TOLERANCE_POINTS = 3.0
MEDIAN_TOLERANCE = 0.15


def logistic_fit(
    levels: Sequence[float], success: Sequence[bool], ridge: float = 1e-6
) -> tuple[float, float]:
    """Maximum-likelihood (intercept, slope) of P(success) = 1 / (1 + exp(-(a + b * level))) by Newton's
    method (a tiny ridge keeps separable data finite); (nan, nan) with fewer than two distinct levels."""
    x = np.asarray(levels, dtype=np.float64)
    y = np.asarray(success, dtype=np.float64)
    if x.size == 0 or np.unique(x).size < 2:
        return math.nan, math.nan
    design = np.column_stack([np.ones_like(x), x])
    beta = np.zeros(2)
    for _ in range(100):
        p = 1.0 / (1.0 + np.exp(-(design @ beta)))
        gradient = design.T @ (y - p) - ridge * beta
        hessian = design.T @ (design * (p * (1.0 - p))[:, None]) + ridge * np.eye(2)
        step = np.linalg.solve(hessian, gradient)
        beta = beta + step
        if np.max(np.abs(step)) < 1e-10:
            break
    return float(beta[0]), float(beta[1])


def against_study(algorithm: str, success_rate: float, median_ratio: float) -> dict[str, Any]:
    """The noise-free figures of one algorithm beside the study's, with the issue's tolerances."""
    if algorithm not in SUCCESS_PERCENT:
        return {}
    success_pct = 100.0 * success_rate
    median_rel = median_ratio / MEDIAN_RATIO[algorithm] - 1.0
    return {
        "study_success_percent": SUCCESS_PERCENT[algorithm],
        "success_delta_points": success_pct - SUCCESS_PERCENT[algorithm],
        "success_within_target": abs(success_pct - SUCCESS_PERCENT[algorithm]) <= SUCCESS_TOLERANCE_POINTS,
        "study_median_ratio": MEDIAN_RATIO[algorithm],
        "median_relative_delta": median_rel,
        "median_within_target": abs(median_rel) <= MEDIAN_TOLERANCE,
        "study_mean_ratio": MEAN_RATIO[algorithm],
    }
