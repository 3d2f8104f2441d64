"""The numba kernel behind `policy.network_inputs`: sensor readings -> network inputs in one pass.

The formulas (and their order of operations) are those of the numpy reference in `policy`, without
fastmath, so the inputs are bit for bit the same; one compiled loop replaces some twenty numpy calls
per tick, which dominated small batches.
"""

from __future__ import annotations

import math

import numpy as np
from footbot_sim.jit import hot
from numba import njit

from neatgru_controller.task_io import N_BEARING_INPUTS

RANGE_SCALE_CM = 1350.0  # v1 = R / 1350, saturating at 1 beyond 13.5 m
PROXIMITY_RANGE_M = 0.1  # length of the evolved controller's proximity rays
TWO_PI = 2.0 * math.pi


@hot()
def fill_input_row(
    range_cm: float, bearing: float, proximity_row: np.ndarray, use_bearing: bool, values_row: np.ndarray
) -> None:
    """One robot's inputs: bias, range input and (bearing task) right, left and the proximity inputs.

    The one definition of the input mapping: `fill_inputs` (the per-tick policy) and the whole-episode
    kernel (`neatgru_controller.episode_kernel`) both call it.
    """
    values_row[0] = 1.0
    values_row[1] = 1.0 if range_cm > RANGE_SCALE_CM else range_cm / RANGE_SCALE_CM
    for c in range(2, values_row.shape[0]):
        values_row[c] = 0.0
    if not use_bearing:
        return
    if bearing < 0:
        left = abs(bearing) / TWO_PI
        right = 1.0 - left
    else:
        right = bearing / TWO_PI
        left = 1.0 - right
    values_row[2] = right
    values_row[3] = left
    for i in range(proximity_row.shape[0]):
        p = proximity_row[i]
        # 0 means "nothing seen"; otherwise nearer obstacles give larger inputs.
        values_row[N_BEARING_INPUTS + i] = 0.0 if p == 0.0 else 1.0 - p / PROXIMITY_RANGE_M


@njit(cache=True)
def fill_inputs(
    range_cm: np.ndarray, bearing: np.ndarray, proximity: np.ndarray, use_bearing: bool, values: np.ndarray
) -> None:
    """values[r] = `fill_input_row` of robot r, for every robot (proximity [N, rays] in the bearing task)."""
    no_rays = np.empty(0)
    for r in range(values.shape[0]):
        row = proximity[r] if use_bearing else no_rays
        fill_input_row(range_cm[r], bearing[r], row, use_bearing, values[r])
