"""d_wall, the "real distance to wall" that triggers an I-Bug hit (ibug-facts §3).

The original fits a line through the front-wedge returns with scikit-learn's RANSAC (random, unseeded).
We replace it by a deterministic exhaustive RANSAC: every pair of kept beams is a candidate line, the one
with most inliers wins (ties: smaller squared residual on its inliers), then a least-squares refit on the
winner's inliers gives the slope. With ≤ 20 beams that is at most 190 candidates, cheap in numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NO_RETURN = 1000.0  # the bug code's value for "nothing within range" (receive_rostopics maps 0 to it)
MIN_KEPT_BEAMS = 6  # with 5 or fewer returns d_wall is NO_RETURN
KEEP_BELOW_M = 2.0  # beams with a return under this are used by the fit

# The bug code assumes the 20 wedge beams evenly spaced over [-0.52, +0.52] (the real ones are not).
NOMINAL_WEDGE_ANGLES = np.linspace(-0.52, 0.52, 20)


@njit(cache=True)
def wall_distance(wedge_raw: np.ndarray, nominal_angles: np.ndarray) -> float:
    """d_wall from the raw wedge readings (metres from the body surface, 0 = nothing hit)."""
    n_beams = wedge_raw.shape[0]
    xs = np.empty(n_beams)
    ys = np.empty(n_beams)
    thetas = np.empty(n_beams)
    n = 0
    for k in range(n_beams):
        r = wedge_raw[k]
        if r <= 0.0 or r >= KEEP_BELOW_M:  # 0 means "no return" (mapped to 1000 by the original)
            continue
        xs[n] = r * math.sin(nominal_angles[k])
        ys[n] = r  # the original regresses the raw range on the lateral offset
        thetas[n] = nominal_angles[k]
        n += 1
    if n < MIN_KEPT_BEAMS:
        return NO_RETURN
    slope = _robust_slope(xs[:n], ys[:n])
    alpha = math.atan(slope)
    total = 0.0
    for k in range(n):
        total += ys[k] * math.cos(alpha + thetas[k])
    return total / n


@njit(cache=True)
def _robust_slope(xs: np.ndarray, ys: np.ndarray) -> float:
    """Slope of Y on X: exhaustive 2-point RANSAC, threshold = median absolute deviation of Y."""
    n = xs.shape[0]
    threshold = np.median(np.abs(ys - np.median(ys)))
    threshold = max(threshold, 1e-9)  # a zero MAD would make the pair itself an outlier by rounding
    best_count = -1
    best_sse = np.inf
    best_i = 0
    best_j = 1
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx = xs[j] - xs[i]
            if dx == 0.0:
                continue  # a vertical candidate has no slope in Y(X)
            a = (ys[j] - ys[i]) / dx
            b = ys[i] - a * xs[i]
            count = 0
            sse = 0.0
            for k in range(n):
                res = abs(ys[k] - (a * xs[k] + b))
                if res <= threshold:
                    count += 1
                    sse += res * res
            if count > best_count or (count == best_count and sse < best_sse):
                best_count = count
                best_sse = sse
                best_i = i
                best_j = j
    if best_count < 0:
        return 0.0  # all X equal: no line, treat the wall as square to the heading
    # Least-squares refit on the winner's inliers, as RANSAC's final estimator does.
    dx = xs[best_j] - xs[best_i]
    a = (ys[best_j] - ys[best_i]) / dx
    b = ys[best_i] - a * xs[best_i]
    sx = 0.0
    sy = 0.0
    sxx = 0.0
    sxy = 0.0
    m = 0
    for k in range(n):
        if abs(ys[k] - (a * xs[k] + b)) <= threshold:
            sx += xs[k]
            sy += ys[k]
            sxx += xs[k] * xs[k]
            sxy += xs[k] * ys[k]
            m += 1
    denom = m * sxx - sx * sx
    if m < 2 or denom <= 1e-15:
        return a
    return (m * sxy - sx * sy) / denom
