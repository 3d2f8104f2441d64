"""The numba kernel behind `policy.network_inputs`: sensor readings -> network inputs in one pass.

The formulas (and their order of operations) are those of the numpy reference in `policy`, without
fastmath, so the inputs are bit for bit the same; one compiled loop replaces some twenty numpy calls
per tick, which dominated small batches.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from neatgru_controller.task_io import N_BEARING_INPUTS

RANGE_SCALE_CM = 1350.0  # v1 = R / 1350, saturating at 1 beyond 13.5 m
PROXIMITY_RANGE_M = 0.1  # length of the evolved controller's proximity rays
TWO_PI = 2.0 * math.pi


@njit(cache=True)
def fill_inputs(
    range_cm: np.ndarray, bearing: np.ndarray, proximity: np.ndarray, use_bearing: bool, values: np.ndarray
) -> None:
    """values[r] = bias, range input and (bearing task) right, left and the proximity inputs."""
    n_rays = proximity.shape[1] if use_bearing else 0
    for r in range(values.shape[0]):
        values[r, 0] = 1.0
        rc = range_cm[r]
        values[r, 1] = 1.0 if rc > RANGE_SCALE_CM else rc / RANGE_SCALE_CM
        for c in range(2, values.shape[1]):
            values[r, c] = 0.0
        if not use_bearing:
            continue
        b = bearing[r]
        if b < 0:
            left = abs(b) / TWO_PI
            right = 1.0 - left
        else:
            right = b / TWO_PI
            left = 1.0 - right
        values[r, 2] = right
        values[r, 3] = left
        for i in range(n_rays):
            p = proximity[r, i]
            # 0 means "nothing seen"; otherwise nearer obstacles give larger inputs.
            values[r, N_BEARING_INPUTS + i] = 0.0 if p == 0.0 else 1.0 - p / PROXIMITY_RANGE_M
