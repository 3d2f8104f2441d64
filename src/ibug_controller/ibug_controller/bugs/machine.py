"""The state machine that Com, Com1, Bug2, Alg1 and Alg2 share (bug-zoo-facts A4-A8), set by a rules row.

The five controllers of the study are one machine, ROTATE_TO_GOAL -> FORWARD -> (hit) WALL_FOLLOWING ->
(leave) ROTATE_TO_GOAL, with ROTATE_180 / TURN_COMP for the reversals of Alg1 and Alg2; they differ only
in the choices of this row (float64 [N_RULES], built by `rules`; each algorithm's module holds its own):

- the hit margin over d_ref (0.1; Bug2 0);
- the leave rule: the wall-side front ray lost ("way free", Com, Com1, Alg2) or the M-line crossed (Bug2,
  Alg1: slope within a tolerance, goal at larger x), with or without the distance memory (closer than at
  the last hit), and the least move from the hit point (x or y);
- the hit-point list (Alg1, Alg2): recognition at a hit and while following, reversal, the 180-degree
  turn; a hit point is stored on leave, the left wall restored on facing the goal;
- ROTATE_TO_GOAL: in place toward the bearing's sign, walls unchecked (Bug2, Alg1), or the arc turn of
  Com (first rotation / goal on the non-wall side in place, else straight then an arc toward the wall),
  with its bearing tolerance, straight ticks and arc radius offset, and what a wall met while turning does
  (a new hit record, Com; back to wall following keeping the old record, Com1 and Alg2).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller.bugs import common as c

# Columns of a rules row.
R_HIT_MARGIN = 0  # hit when d_wall < d_ref + this
R_LEAVE = 1  # LEAVE_FRONT_FREE or LEAVE_M_LINE
R_DISTANCE_MEMORY = 2  # 1: leave only when closer than at the last hit
R_LEAVE_MIN_MOVE = 3  # leave only this far (m, in x or y) from the hit point
R_SLOPE_TOLERANCE = 4  # M-line: |slope - reference slope| below this
R_HIT_POINTS = 5  # 1: Alg1/Alg2's hit-point list and reversals
R_ROTATION = 6  # ROTATE_ARC or ROTATE_IN_PLACE
R_BEARING_TOLERANCE = 7  # ROTATE_TO_GOAL -> FORWARD when |bearing| below this
R_STRAIGHT_TICKS = 8  # arc turn: straight this long before arcing
R_ARC_OFFSET = 9  # arc turn: radius d_ref + this
R_ROTATION_HIT_RECORDS = 10  # arc turn: 1 = a wall met while turning is a new hit record (Com)
N_RULES = 11

LEAVE_FRONT_FREE = 0.0
LEAVE_M_LINE = 1.0
ROTATE_ARC = 0.0
ROTATE_IN_PLACE = 1.0


def rules(
    *,
    leave: float,
    distance_memory: bool,
    leave_min_move_m: float,
    rotation: float,
    bearing_tolerance: float,
    hit_margin_m: float = c.HIT_MARGIN_M,
    slope_tolerance: float = 0.0,
    hit_points: bool = False,
    straight_ticks: float = 0.0,
    arc_offset_m: float = 0.0,
    rotation_hit_records: bool = False,
) -> np.ndarray:
    """One algorithm's rules row (see the module docstring)."""
    row = np.zeros(N_RULES)
    row[R_HIT_MARGIN] = hit_margin_m
    row[R_LEAVE] = leave
    row[R_DISTANCE_MEMORY] = float(distance_memory)
    row[R_LEAVE_MIN_MOVE] = leave_min_move_m
    row[R_SLOPE_TOLERANCE] = slope_tolerance
    row[R_HIT_POINTS] = float(hit_points)
    row[R_ROTATION] = rotation
    row[R_BEARING_TOLERANCE] = bearing_tolerance
    row[R_STRAIGHT_TICKS] = straight_ticks
    row[R_ARC_OFFSET] = arc_offset_m
    row[R_ROTATION_HIT_RECORDS] = float(rotation_hit_records)
    return row


@njit(cache=True)
def may_leave(mem: np.ndarray, i: int, prox: np.ndarray, rho: float, r: np.ndarray) -> bool:
    """The leave rule of `r`: way free or on the M-line, closer than at the hit if required, moved away."""
    if r[R_LEAVE] == LEAVE_M_LINE:
        ok = c.on_m_line(mem, i, r[R_SLOPE_TOLERANCE])
    else:
        ok = c.front_lost(mem, i, prox)
    if r[R_DISTANCE_MEMORY] != 0.0:
        ok = ok and rho < mem[i, c.D_HIT]
    return ok and c.away_from_hit(mem, i, r[R_LEAVE_MIN_MOVE])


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
    r: np.ndarray,
) -> tuple[float, float]:
    """One tick of robot i under the rules row `r`: transitions, then the action -> (v, w) twist units."""
    t, rho, beta = c.begin_tick(mem, i, range_cm, bearing, psi, noise, seed)
    if r[R_LEAVE] == LEAVE_M_LINE and t == 1.0:  # the M-line is fixed on the first tick
        c.set_reference_slope(mem, i, x, y, cfg[c.CFG_CORRECTED_MLINE] != 0.0)
    d = cfg[c.CFG_D]
    hit_points = r[R_HIT_POINTS] != 0.0
    in_place = r[R_ROTATION] == ROTATE_IN_PLACE
    state = int(mem[i, c.STATE])
    if state == c.FORWARD:
        if c.hit_distance(mem, i, prox, angles) < d + r[R_HIT_MARGIN]:
            if hit_points:
                c.hit_with_recognition(mem, hp, i, rho, noise, seed)
            else:
                c.record_hit(mem, i, rho, t)
    elif state == c.WALL_FOLLOWING:
        if may_leave(mem, i, prox, rho, r):
            if hit_points:
                c.store_hit_point(mem, hp, i)
            c.leave_wall(mem, fol, i, beta, t, cfg)
        elif hit_points:
            c.maybe_turn_around(mem, hp, i, psi, noise, seed)
    elif state == c.ROTATE_180 or state == c.TURN_COMP:
        c.turn_around_transitions(mem, i, psi, cfg)
    elif in_place:  # walls are not checked while turning
        if abs(beta) < r[R_BEARING_TOLERANCE]:
            if hit_points:
                c.facing_goal_again(mem, i)
            c.enter(mem, i, c.FORWARD, t)
    else:
        if hit_points and abs(beta) < r[R_BEARING_TOLERANCE]:
            c.facing_goal_again(mem, i)
        d_wall = c.hit_distance(mem, i, prox, angles)
        wall = c.arc_turn_transitions(mem, i, beta, d_wall, d, r[R_BEARING_TOLERANCE])
        if wall and r[R_ROTATION_HIT_RECORDS] != 0.0:
            c.record_hit(mem, i, rho, t)
    state = int(mem[i, c.STATE])
    v = 0.0
    w = 0.0
    if state == c.FORWARD:
        v = 1.0
    elif state == c.WALL_FOLLOWING:
        v, w = c.follow(mem, fol, i, prox, psi, cfg)
    elif state == c.ROTATE_180 or state == c.TURN_COMP:
        w = -mem[i, c.DIRECTION] * c.TURN_W
    elif in_place:
        v, w = c.turn_to_bearing(beta)
    else:
        v, w = c.arc_turn(mem, i, t, d, r[R_STRAIGHT_TICKS], r[R_ARC_OFFSET])
    c.end_tick(mem, i, v, range_cm)
    return v, w
