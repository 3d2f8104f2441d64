"""WF, wall following only (bug-zoo-facts A3, `wall_following_controller.py` at 7870bd3).

FORWARD at v = 1 until the closest wedge obstacle is under d_ref + 0.1, then WALL_FOLLOWING (left wall) for
the rest of the run: no goal logic, so it reaches the goal only when the wall path passes within 1 m of it.
`CFG_WF_ROTATE_FIRST` is the January 2018 version (02889c1): first turn in place toward the true RAB
bearing (tolerance 0.05 rad), then FORWARD.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

BEARING_TOLERANCE = 0.05  # the 02889c1 rotation


@njit(cache=True)
def initial_state(cfg: np.ndarray) -> int:
    """FORWARD (7870bd3) or ROTATE_TO_GOAL (02889c1)."""
    return c.ROTATE_TO_GOAL if cfg[c.CFG_WF_ROTATE_FIRST] != 0.0 else c.FORWARD


@njit(cache=True)
def tick(
    mem: np.ndarray,
    fol: np.ndarray,
    i: int,
    prox: np.ndarray,
    range_cm: float,
    bearing: float,
    psi: float,
    cfg: np.ndarray,
    noise: np.ndarray,
    seed: np.uint64,
) -> tuple[float, float]:
    """One WF tick of robot i -> (v, w) in twist units."""
    t, _, _ = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)  # odometry kept, never used
    state = int(mem[i, c.STATE])
    if state == c.ROTATE_TO_GOAL:
        if abs(bearing) < BEARING_TOLERANCE:  # the true RAB bearing
            c.enter(mem, i, c.FORWARD, t)
    elif state == c.FORWARD:
        _, _, m = c.side_readings(prox, 1.0)
        if m < cfg[c.CFG_D] + c.HIT_MARGIN_M:
            c.record_hit(mem, i, mem[i, c.RHO], t)
    state = int(mem[i, c.STATE])
    v = 0.0
    w = 0.0
    if state == c.ROTATE_TO_GOAL:
        v, w = c.turn_to_bearing(bearing)
    elif state == c.FORWARD:
        v = 1.0
    else:
        v, w = c.follow(mem, fol, i, prox, psi, cfg)
    c.end_tick(mem, i, v, range_cm)
    return v, w
