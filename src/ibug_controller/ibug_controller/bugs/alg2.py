"""Alg2 (bug-zoo-facts A8, `alg_2_controller.py` at 7870bd3): Com1's leave rule plus Alg1's hit points.

- Leave when the wall-side front ray reads nothing within 2 m, the distance (with its optional Gaussian
  noise) is < d_hit and the robot is more than 0.05 m from the hit point; the hit point is then stored.
- ROTATE_TO_GOAL like Com1's but 23 ticks straight and arc radius d_ref + 0.3, tolerance 0.05; a wall met
  while turning returns to WALL_FOLLOWING without a new hit record.
- Alg1's hit-point recognition and reversals (immediate at a hit, ROTATE_180 / TURN_COMP while following),
  with the per-hit false negative and per-tick false positive.
With p_FN = 1 it behaves as Com1 (paper §5.3).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

BEARING_TOLERANCE = 0.05
STRAIGHT_TICKS = 23.0
ARC_OFFSET_M = 0.3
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
    """One Alg2 tick of robot i -> (v, w) in twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    d = cfg[c.CFG_D]
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < d + c.HIT_MARGIN_M:
            c.hit_with_recognition(mem, hp, i, rho, noise, seed)
    elif state == c.WALL_FOLLOWING:
        closer = rho < mem[i, c.D_HIT]
        if c.front_lost(mem, i, prox) and closer and c.away_from_hit(mem, i, LEAVE_MIN_MOVE_M):
            c.store_hit_point(mem, hp, i)
            c.leave_wall(mem, fol, i, beta, t, cfg)
        else:
            c.maybe_turn_around(mem, hp, i, psi, noise, seed)
    elif state == c.ROTATE_180 or state == c.TURN_COMP:
        c.turn_around_transitions(mem, i, psi, cfg)
    else:
        if abs(beta) < BEARING_TOLERANCE:
            c.facing_goal_again(mem, i)
        c.arc_turn_transitions(mem, i, beta, c.hit_distance(mem, i, prox, angles), d, BEARING_TOLERANCE)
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
        v, w = c.arc_turn(mem, i, t, d, STRAIGHT_TICKS, ARC_OFFSET_M)
    c.end_tick(mem, i, v, range_cm)
    return v, w
