"""Com1 (bug-zoo-facts A5, code name `i_bug`, `i_bug_controller.py` at 7870bd3): Com with a distance memory.

- At each hit (FORWARD, d_wall < d_ref + 0.1) d_hit = the goal distance from odometry (with the distance
  noise: a Gaussian draw around it each tick, sigma in m).
- Leave when the front-left ray reads nothing within 2 m, the distance is < d_hit and the robot is more
  than 0.05 m from the hit point in x or y.
- ROTATE_TO_GOAL: tolerance 0.05 rad, 20 ticks straight, arc radius d_ref + 0.4; a wall met while turning
  returns to WALL_FOLLOWING without a new hit record (d_hit stays that of the last hit, 1000 before any).
This is I-Bug 1 of ibug-facts §4.5.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

BEARING_TOLERANCE = 0.05
STRAIGHT_TICKS = 20.0
ARC_OFFSET_M = 0.4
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
    """One Com1 tick of robot i -> (v, w) in twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    d = cfg[c.CFG_D]
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < d + c.HIT_MARGIN_M:
            c.record_hit(mem, i, rho, t)
    elif state == c.WALL_FOLLOWING:
        closer = rho < mem[i, c.D_HIT]
        if c.front_lost(mem, i, prox) and closer and c.away_from_hit(mem, i, LEAVE_MIN_MOVE_M):
            c.leave_wall(mem, fol, i, beta, t, cfg)
    else:
        c.arc_turn_transitions(mem, i, beta, c.hit_distance(mem, i, prox, angles), d, BEARING_TOLERANCE)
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
