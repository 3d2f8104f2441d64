"""Bug2 (bug-zoo-facts A6, `bug_2_controller.py` at 7870bd3): leave the wall on the M-line.

- The M-line slope is fixed on the first tick from the goal offset and, paper-era, the *absolute* start
  position (frames mixed; harmless on the kim mazes, whose start and goal share the diagonal);
  `CFG_CORRECTED_MLINE` uses the goal offset alone.
- ROTATE_TO_GOAL (initial): in place toward the sign of the bearing until |bearing| < 0.05; walls are not
  checked while turning.
- FORWARD (1, 0); a hit is d_wall < d_ref (no + 0.1): hit point and d_hit recorded.
- WALL_FOLLOWING (left wall): leave when the slope to the goal is within 0.1 of the M-line's, the goal
  still lies at larger x, the distance is < d_hit and the robot is more than 0.5 m from the hit point in x
  or y. There is no "back at the hit point: unreachable" exit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

BEARING_TOLERANCE = 0.05
SLOPE_TOLERANCE = 0.1
LEAVE_MIN_MOVE_M = 0.5


@njit(cache=True)
def m_line_start(mem: np.ndarray, i: int, t: float, x: float, y: float, cfg: np.ndarray) -> None:
    """On the first tick, fix the M-line (Bug2 and Alg1)."""
    if t == 1.0:
        c.set_reference_slope(mem, i, x, y, cfg[c.CFG_CORRECTED_MLINE] != 0.0)


@njit(cache=True)
def may_leave(mem: np.ndarray, i: int, rho: float, slope_tolerance: float) -> bool:
    """Bug2's leave rule (Alg1's with its own slope tolerance)."""
    return (
        c.on_m_line(mem, i, slope_tolerance)
        and rho < mem[i, c.D_HIT]
        and c.away_from_hit(mem, i, LEAVE_MIN_MOVE_M)
    )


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
    """One Bug2 tick of robot i -> (v, w) in twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    m_line_start(mem, i, t, x, y, cfg)
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < cfg[c.CFG_D]:
            c.record_hit(mem, i, rho, t)
    elif state == c.WALL_FOLLOWING:
        if may_leave(mem, i, rho, SLOPE_TOLERANCE):
            c.leave_wall(mem, fol, i, beta, t, cfg)
    elif abs(beta) < BEARING_TOLERANCE:
        c.enter(mem, i, c.FORWARD, t)
    state = int(mem[i, c.STATE])
    v = 0.0
    w = 0.0
    if state == c.FORWARD:
        v = 1.0
    elif state == c.WALL_FOLLOWING:
        v, w = c.follow(mem, fol, i, prox, psi, cfg)
    else:
        v, w = c.turn_to_bearing(beta)
    c.end_tick(mem, i, v, range_cm)
    return v, w
