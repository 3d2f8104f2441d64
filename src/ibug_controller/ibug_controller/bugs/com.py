"""Com (bug-zoo-facts A4, `com_bug_controller.py` at 7870bd3): leave the wall as soon as the way ahead is
free, with no distance memory.

- ROTATE_TO_GOAL (initial): turn away from the wall in place on the first rotation or with the goal on
  the non-wall side, else straight for 23 ticks then arc toward the wall, radius d_ref + 0.2; FORWARD
  when |bearing| < 0.1 rad; a wall within d_ref + 0.1 is a new hit (inferred: Com1 is said to differ by
  *not* recording it).
- FORWARD (1, 0); a hit is RANSAC d_wall < d_ref + 0.1: the hit point is recorded.
- WALL_FOLLOWING (left wall): leave when the front-left ray reads nothing within 2 m and the robot is more
  than 0.05 m from the hit point in x or y.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

BEARING_TOLERANCE = 0.1  # 0.05 at 02889c1
STRAIGHT_TICKS = 23.0
ARC_OFFSET_M = 0.2
LEAVE_MIN_MOVE_M = 0.05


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
    """One Com tick of robot i -> (v, w) in twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    d = cfg[c.CFG_D]
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < d + c.HIT_MARGIN_M:
            c.record_hit(mem, i, rho, t)
    elif state == c.WALL_FOLLOWING:
        if c.front_lost(mem, i, prox) and c.away_from_hit(mem, i, LEAVE_MIN_MOVE_M):
            c.leave_wall(mem, fol, i, beta, t, cfg)
    elif c.arc_turn_transitions(mem, i, beta, c.hit_distance(mem, i, prox, angles), d, BEARING_TOLERANCE):
        c.record_hit(mem, i, rho, t)
    state = int(mem[i, c.STATE])
    v = 0.0
    w = 0.0
    if state == c.FORWARD:
        v = 1.0
    elif state == c.WALL_FOLLOWING:
        v, w = c.follow(mem, fol, i, prox, psi, cfg)
    else:
        v, w = c.arc_turn(mem, i, t, d, STRAIGHT_TICKS, ARC_OFFSET_M)
    c.end_tick(mem, i, v, range_cm)
    return v, w
