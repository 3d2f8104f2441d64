"""Alg1 (bug-zoo-facts A7, `alg_1_controller.py` at 7870bd3): Bug2 with a hit-point list and reversals.

- Bug2's machinery with slope tolerance 0.02, hit threshold d_ref + 0.1 and the 0.5 m hit-point distance.
- A hit point is appended when the robot *leaves* its obstacle; a position matches a stored point within
  +-0.5 m in x and y.
- At a hit that matches a stored point (a true match not missed by the per-hit false-negative draw, or a
  per-tick false positive) the direction is reversed at once (the follower's align state turns the robot)
  and "already reversed" is set.
- While wall following, back at a stored point, not reversed yet and more than 0.5 m from the current hit
  point: reverse and ROTATE_180 (in place until the heading changed by > 3.04 rad), one tick of TURN_COMP,
  back to WALL_FOLLOWING.
- ROTATE_TO_GOAL -> FORWARD puts the wall on the left again and clears the reversal.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import bug2
from ibug_controller.bugs import common as c

BEARING_TOLERANCE = bug2.BEARING_TOLERANCE
SLOPE_TOLERANCE = 0.02


@njit(cache=True)
def tick(
    mem: np.ndarray,
    fol: np.ndarray,
    hp: np.ndarray,
    i: int,
    prox: np.ndarray,
    range_cm: float,
    bearing: float,
    x: float,
    y: float,
    psi: float,
    angles: np.ndarray,
    cfg: np.ndarray,
    noise: np.ndarray,
    seed: np.uint64,
) -> tuple[float, float]:
    """One Alg1 tick of robot i -> (v, w) in twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    bug2.m_line_start(mem, i, t, x, y, cfg)
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < cfg[c.CFG_D] + c.HIT_MARGIN_M:
            c.hit_with_recognition(mem, hp, i, rho, noise, seed)
    elif state == c.WALL_FOLLOWING:
        if bug2.may_leave(mem, i, rho, SLOPE_TOLERANCE):
            c.store_hit_point(mem, hp, i)
            c.leave_wall(mem, fol, i, beta, t, cfg)
        else:
            c.maybe_turn_around(mem, hp, i, psi, noise, seed)
    elif state == c.ROTATE_180 or state == c.TURN_COMP:
        c.turn_around_transitions(mem, i, psi, cfg)
    elif abs(beta) < BEARING_TOLERANCE:
        c.facing_goal_again(mem, i)
        c.enter(mem, i, c.FORWARD, t)
    state = int(mem[i, c.STATE])
    v = 0.0
    w = 0.0
    if state == c.FORWARD:
        v = 1.0
    elif state == c.WALL_FOLLOWING:
        v, w = c.follow(mem, fol, i, prox, psi, cfg)
    elif state == c.ROTATE_180 or state == c.TURN_COMP:
        w = -mem[i, c.DIRECTION] * c.TURN_W
    else:
        v, w = c.turn_to_bearing(beta)
    c.end_tick(mem, i, v, range_cm)
    return v, w
