"""Building blocks shared by the bug algorithms of the zoo (bug-zoo-facts A1, A4-A8), as numba functions.

The memory of N robots is one float64 array [N, N_FIELDS] whose first `ibug.N_FIELDS` columns are I-Bug 2's
own layout (so `ibug.ibug_tick` runs on it unchanged), followed by the zoo's extra columns. The follower
memory is `wall_follower`'s; the hit-point list of Alg1/Alg2 is float64 [N, MAX_HIT_POINTS, 2].

Randomness is counter based: a draw is a pure function of (robot seed, tick, stream), so a robot's noise
never depends on which other robots share its batch, nor on the order of the calls.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ibug_controller import ibug as ib
from ibug_controller.robust_fit import NO_RETURN, wall_distance
from ibug_controller.wall_follower import TURN_W, follow_tick_side, reset_row

# States (one numbering for every algorithm; I-Bug's three first).
ROTATE_TO_GOAL = ib.ROTATE_TO_GOAL
FORWARD = ib.FORWARD
WALL_FOLLOWING = ib.WALL_FOLLOWING
ROTATE_180 = 3
TURN_COMP = 4
STATE_NAMES = (*ib.STATE_NAMES, "ROTATE_180", "TURN_COMP")

# Memory columns: I-Bug's, then the zoo's.
STATE = ib.STATE
FIRST_ROTATE = ib.FIRST_ROTATE
D_HIT = ib.I_H  # goal distance (odometry) at the last hit
H_X = ib.H_X  # last hit point, odometry frame
H_Y = ib.H_Y
LAST_BEARING = ib.LAST_BEARING
T_STATE = ib.T_STATE
ODOM_X = ib.ODOM_X
ODOM_Y = ib.ODOM_Y
GOAL_DX = ib.GOAL_DX
GOAL_DY = ib.GOAL_DY
TICK = ib.TICK
RHO = ib.RHO
BETA = ib.BETA
D_WALL = ib.D_WALL
DIRECTION = ib.N_FIELDS  # +1 = wall on the left, -1 = on the right
REVERSED = ib.N_FIELDS + 1  # Alg1/Alg2 "already reversed" on this obstacle
FN_MISS = ib.N_FIELDS + 2  # the false-negative draw of this wall-following episode (1 = recognition missed)
TURN_YAW = ib.N_FIELDS + 3  # heading when ROTATE_180 began
REF_SLOPE = ib.N_FIELDS + 4  # Bug2/Alg1 M-line slope
N_HIT_POINTS = ib.N_FIELDS + 5  # hit points stored so far (the list keeps the last MAX_HIT_POINTS)
HITS = ib.N_FIELDS + 6  # counters, for inspection and tests
LEAVES = ib.N_FIELDS + 7
REVERSALS = ib.N_FIELDS + 8
N_FIELDS = ib.N_FIELDS + 9

MAX_HIT_POINTS = 128

# Per-robot configuration columns (float64 [N, N_CFG]).
CFG_D = 0  # d_ref: the hit threshold is d_ref + 0.1 (Bug2: d_ref)
CFG_D_WF = 1  # the follower's reference distance
CFG_C90 = 2  # the follower's corner-drive cap
CFG_CORRECTED_MLINE = 3  # 1: Bug2/Alg1 reference slope in one frame (goal offset only)
CFG_WRAPPED_TURN = 4  # 1: ROTATE_180 measures its turn wrapped to [-pi, pi]
CFG_WF_ROTATE_FIRST = 5  # 1: WF first turns to the goal (the January 2018 runs, 02889c1)
CFG_AFTER_RESET_D_WF = 6  # > 0: the follower's d_ref and C90 become these at the first leave (the
CFG_AFTER_RESET_C90 = 7  # class-level follower of A1, in a process that starts with this run)
N_CFG = 8

# Per-robot noise columns (float64 [N, N_NOISE]).
NOISE_ODOMETRY = 0  # sigma of the per-tick odometry step, m
NOISE_DISTANCE = 1  # sigma of the goal distance, m (Com1, Alg2)
NOISE_FN = 2  # false-negative probability of a hit-point recognition, per hit (Alg1, Alg2)
NOISE_FP = 3  # false-positive probability, per tick (Alg1, Alg2)
N_NOISE = 4

# Random streams.
STREAM_ODOMETRY = 0
STREAM_DISTANCE = 1
STREAM_FN = 2
STREAM_FP = 3
_STREAMS_PER_TICK = 16  # each stream uses two sub-streams (a normal needs two uniforms)

HIT_MARGIN_M = ib.HIT_MARGIN_M  # hit when d_wall < d_ref + 0.1
LOST_RANGE_M = 2.0  # the wall-side front ray reads nothing within its 2 m
MATCH_M = 0.5  # a hit point "matches" within +-0.5 m in x and in y
TURN_180_RAD = 3.04


@njit(cache=True)
def _splitmix(z: np.uint64) -> np.uint64:
    z = z + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def uniform(seed: np.uint64, counter: float, stream: int) -> float:
    """A uniform draw in [0, 1), a pure function of (seed, counter, stream)."""
    key = np.uint64(int(counter)) * np.uint64(_STREAMS_PER_TICK) + np.uint64(stream)
    h = _splitmix(seed ^ _splitmix(key))
    return float(h >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def normal(seed: np.uint64, counter: float, stream: int) -> float:
    """A standard normal draw (Box-Muller over two sub-streams of `stream`)."""
    u1 = uniform(seed, counter, 2 * stream)
    u2 = uniform(seed, counter, 2 * stream + 1)
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def normal_batch(seeds: np.ndarray, counter: float, stream: int, out: np.ndarray) -> None:
    """out[k] = `normal(seeds[k], counter, stream)` for every robot k."""
    for k in range(seeds.shape[0]):
        out[k] = normal(seeds[k], counter, stream)


@njit(cache=True)
def reset_robot(mem: np.ndarray, i: int, initial_state: int) -> None:
    """A new episode for row i: I-Bug's reset (first rotation pending, d_hit = 1000), wall on the left."""
    reset_row(mem, i)
    mem[i, STATE] = initial_state
    mem[i, FIRST_ROTATE] = 1.0
    mem[i, D_HIT] = NO_RETURN
    mem[i, DIRECTION] = 1.0


@njit(cache=True)
def noise_devs(mem: np.ndarray, i: int, noise: np.ndarray, seed: np.uint64) -> tuple[float, float]:
    """This tick's odometry-step and goal-distance errors (m) of robot i (0 without noise)."""
    t = mem[i, TICK] + 1.0
    odo = 0.0
    rho = 0.0
    if noise[NOISE_ODOMETRY] > 0.0:
        odo = noise[NOISE_ODOMETRY] * normal(seed, t, STREAM_ODOMETRY)
    if noise[NOISE_DISTANCE] > 0.0:
        rho = noise[NOISE_DISTANCE] * normal(seed, t, STREAM_DISTANCE)
    return odo, rho


@njit(cache=True)
def begin_tick(
    mem: np.ndarray, i: int, range_cm: float, bearing: float, psi: float, noise: np.ndarray, seed: np.uint64
) -> tuple[float, float, float]:
    """Tick counter, odometry (noisy step) and the goal's (rho, beta) from it (rho with its noise)."""
    odo, rho_dev = noise_devs(mem, i, noise, seed)
    t = mem[i, TICK] + 1.0
    mem[i, TICK] = t
    rho, beta = ib.goal_vector(mem, i, range_cm, bearing, psi, odo)
    rho += rho_dev
    mem[i, RHO] = rho
    mem[i, BETA] = beta
    return t, rho, beta


@njit(cache=True)
def end_tick(mem: np.ndarray, i: int, v: float, range_cm: float) -> None:
    """Remember the commanded v (the next odometry step) and the RAB ranges."""
    mem[i, ib.R2] = mem[i, ib.R1]
    mem[i, ib.R1] = range_cm
    mem[i, ib.V_PREV] = v


@njit(cache=True)
def side_readings(prox: np.ndarray, direction: float) -> tuple[float, float, float]:
    """(s, f, m): side range and front ray on the wall side, closest wedge obstacle (0 -> 1000)."""
    if direction > 0.0:
        s = ib.no_return(prox[ib.SIDE_BEAM])
        f = ib.no_return(prox[ib.FRONT_LEFT_BEAM])
    else:
        s = ib.no_return(prox[3])  # right
        f = ib.no_return(prox[ib.WEDGE_FIRST])  # front-right, -0.52 rad
    m = NO_RETURN
    for k in range(ib.WEDGE_FIRST, ib.N_BEAMS):
        m = min(m, ib.no_return(prox[k]))
    return s, f, m


@njit(cache=True)
def hit_distance(mem: np.ndarray, i: int, prox: np.ndarray, angles: np.ndarray) -> float:
    """The RANSAC wall distance of the wedge (robust_fit), kept in the memory for inspection."""
    d_wall = wall_distance(prox[ib.WEDGE_FIRST : ib.N_BEAMS], angles)
    mem[i, D_WALL] = d_wall
    return d_wall


@njit(cache=True)
def enter(mem: np.ndarray, i: int, state: int, t: float) -> None:
    """A transition: the new state, stamped with the tick."""
    mem[i, STATE] = state
    mem[i, T_STATE] = t


@njit(cache=True)
def record_hit(mem: np.ndarray, i: int, rho: float, t: float) -> None:
    """A hit: d_hit = rho, hit point = the odometry position, into WALL_FOLLOWING."""
    mem[i, D_HIT] = rho
    mem[i, H_X] = mem[i, ODOM_X]
    mem[i, H_Y] = mem[i, ODOM_Y]
    mem[i, HITS] += 1.0
    enter(mem, i, WALL_FOLLOWING, t)


@njit(cache=True)
def away_from_hit(mem: np.ndarray, i: int, margin: float) -> bool:
    """More than `margin` from the hit point in x or in y (odometry)."""
    return abs(mem[i, ODOM_X] - mem[i, H_X]) > margin or abs(mem[i, ODOM_Y] - mem[i, H_Y]) > margin


@njit(cache=True)
def follower_was_reset(cfg: np.ndarray) -> None:
    """The follower's first reset changes its class-level distances (A1), when the run models that."""
    if cfg[CFG_AFTER_RESET_D_WF] > 0.0:
        cfg[CFG_D_WF] = cfg[CFG_AFTER_RESET_D_WF]
        cfg[CFG_C90] = cfg[CFG_AFTER_RESET_C90]


@njit(cache=True)
def leave_wall(mem: np.ndarray, fol: np.ndarray, i: int, beta: float, t: float, cfg: np.ndarray) -> None:
    """Leave the wall: remember the bearing, reset the follower, back to ROTATE_TO_GOAL."""
    mem[i, LAST_BEARING] = beta
    reset_row(fol, i)
    follower_was_reset(cfg)
    mem[i, LEAVES] += 1.0
    enter(mem, i, ROTATE_TO_GOAL, t)


@njit(cache=True)
def arc_turn(
    mem: np.ndarray, i: int, t: float, d: float, straight_ticks: float, arc_offset: float
) -> tuple[float, float]:
    """ROTATE_TO_GOAL's action in Com, Com1 and Alg2 (A4): turn away from the wall in place on the first
    rotation or with the goal on the non-wall side, else straight for `straight_ticks`, then arc toward the
    wall side with radius d + `arc_offset`."""
    direction = mem[i, DIRECTION]
    if mem[i, FIRST_ROTATE] != 0.0 or direction * mem[i, LAST_BEARING] < 0.0:
        return 0.0, -direction * TURN_W
    if t - mem[i, T_STATE] < straight_ticks:
        return 1.0, 0.0
    return 1.0, direction / (d + arc_offset)


@njit(cache=True)
def arc_turn_transitions(
    mem: np.ndarray, i: int, beta: float, d_wall: float, d: float, tolerance: float
) -> bool:
    """ROTATE_TO_GOAL's transitions in Com, Com1 and Alg2: FORWARD when facing the goal, then (the later
    check wins) WALL_FOLLOWING when a wall is within d + 0.1. Returns True on the wall case."""
    t = mem[i, TICK]
    if abs(beta) < tolerance:
        mem[i, FIRST_ROTATE] = 0.0
        enter(mem, i, FORWARD, t)
    if d_wall < d + HIT_MARGIN_M:
        mem[i, FIRST_ROTATE] = 0.0
        enter(mem, i, WALL_FOLLOWING, t)
        return True
    return False


@njit(cache=True)
def follow(
    mem: np.ndarray, fol: np.ndarray, i: int, prox: np.ndarray, psi: float, cfg: np.ndarray
) -> tuple[float, float]:
    """One tick of the shared wall follower on the robot's current wall side."""
    direction = mem[i, DIRECTION]
    s, f, m = side_readings(prox, direction)
    return follow_tick_side(fol, i, s, f, m, psi, mem[i, TICK], cfg[CFG_D_WF], cfg[CFG_C90], direction)


@njit(cache=True)
def front_lost(mem: np.ndarray, i: int, prox: np.ndarray) -> bool:
    """The wall-side front ray reads nothing within 2 m (Com's "way to the goal is free")."""
    _, f, _ = side_readings(prox, mem[i, DIRECTION])
    return f > LOST_RANGE_M


# --- the M-line (Bug2, Alg1; A6)


@njit(cache=True)
def set_reference_slope(mem: np.ndarray, i: int, x0: float, y0: float, corrected: bool) -> None:
    """First tick: the M-line slope, goal offset mixed with the absolute start (paper-era) or not."""
    dx = mem[i, GOAL_DX] if corrected else mem[i, GOAL_DX] - x0
    dy = mem[i, GOAL_DY] if corrected else mem[i, GOAL_DY] - y0
    mem[i, REF_SLOPE] = dy / dx if dx != 0.0 else math.inf


@njit(cache=True)
def on_m_line(mem: np.ndarray, i: int, tolerance: float) -> bool:
    """The slope from the odometry position to the goal is within `tolerance` of the M-line's, and the goal
    still lies at larger x (A6: the code assumes the goal in +x)."""
    dx = mem[i, GOAL_DX] - mem[i, ODOM_X]
    if dx <= 0.0:
        return False
    slope = (mem[i, GOAL_DY] - mem[i, ODOM_Y]) / dx
    return abs(slope - mem[i, REF_SLOPE]) < tolerance


@njit(cache=True)
def turn_to_bearing(beta: float) -> tuple[float, float]:
    """Bug2's ROTATE_TO_GOAL action: in place toward the sign of the bearing."""
    return 0.0, TURN_W if beta > 0.0 else -TURN_W


# --- the hit-point list and reversals (Alg1, Alg2; A7)


@njit(cache=True)
def matches_hit_point(mem: np.ndarray, hp: np.ndarray, i: int) -> bool:
    """The odometry position is within +-0.5 m (x and y) of a stored hit point."""
    n = min(int(mem[i, N_HIT_POINTS]), MAX_HIT_POINTS)
    x = mem[i, ODOM_X]
    y = mem[i, ODOM_Y]
    for k in range(n):  # noqa: SIM110 (a plain loop: numba compiles no generator into any())
        if abs(x - hp[i, k, 0]) <= MATCH_M and abs(y - hp[i, k, 1]) <= MATCH_M:
            return True
    return False


@njit(cache=True)
def store_hit_point(mem: np.ndarray, hp: np.ndarray, i: int) -> None:
    """Append the current obstacle's hit point (done on leave; past MAX_HIT_POINTS the oldest goes)."""
    k = int(mem[i, N_HIT_POINTS]) % MAX_HIT_POINTS
    hp[i, k, 0] = mem[i, H_X]
    hp[i, k, 1] = mem[i, H_Y]
    mem[i, N_HIT_POINTS] += 1.0


@njit(cache=True)
def draw_false_negative(mem: np.ndarray, i: int, noise: np.ndarray, seed: np.uint64) -> None:
    """One false-negative draw per hit, kept for the whole wall-following episode."""
    p = noise[NOISE_FN]
    mem[i, FN_MISS] = 1.0 if p > 0.0 and uniform(seed, mem[i, TICK], STREAM_FN) < p else 0.0


@njit(cache=True)
def recognised(mem: np.ndarray, hp: np.ndarray, i: int, noise: np.ndarray, seed: np.uint64) -> bool:
    """A stored hit point is recognised here: a true match not missed (false negative), or a false positive
    (a per-tick draw)."""
    if matches_hit_point(mem, hp, i) and mem[i, FN_MISS] == 0.0:
        return True
    p = noise[NOISE_FP]
    return p > 0.0 and uniform(seed, mem[i, TICK], STREAM_FP) < p


@njit(cache=True)
def reverse_direction(mem: np.ndarray, i: int) -> None:
    """Follow the wall the other way from now on (the follower's align state turns the robot)."""
    mem[i, DIRECTION] = -mem[i, DIRECTION]
    mem[i, REVERSED] = 1.0
    mem[i, REVERSALS] += 1.0


@njit(cache=True)
def hit_with_recognition(
    mem: np.ndarray, hp: np.ndarray, i: int, rho: float, noise: np.ndarray, seed: np.uint64
) -> None:
    """Alg1/Alg2 hit: record it, draw its false negative, reverse at once if the point is recognised."""
    record_hit(mem, i, rho, mem[i, TICK])
    draw_false_negative(mem, i, noise, seed)
    if recognised(mem, hp, i, noise, seed):
        reverse_direction(mem, i)


@njit(cache=True)
def maybe_turn_around(
    mem: np.ndarray, hp: np.ndarray, i: int, psi: float, noise: np.ndarray, seed: np.uint64
) -> None:
    """While wall following: back at a stored hit point, not reversed yet and > 0.5 m from this obstacle's
    hit point -> reverse and turn 180 degrees in place."""
    if mem[i, REVERSED] == 0.0 and away_from_hit(mem, i, MATCH_M) and recognised(mem, hp, i, noise, seed):
        reverse_direction(mem, i)
        mem[i, TURN_YAW] = psi
        enter(mem, i, ROTATE_180, mem[i, TICK])


@njit(cache=True)
def turn_around_transitions(mem: np.ndarray, i: int, psi: float, cfg: np.ndarray) -> None:
    """ROTATE_180 until the heading changed by more than 3.04 rad (raw yaw difference, paper-era; wrapped
    with CFG_WRAPPED_TURN), then one tick of TURN_COMP, then WALL_FOLLOWING."""
    state = int(mem[i, STATE])
    if state == ROTATE_180:
        change = psi - mem[i, TURN_YAW]
        if cfg[CFG_WRAPPED_TURN] != 0.0:
            change = ib.wrap(change)
        if abs(change) > TURN_180_RAD:
            enter(mem, i, TURN_COMP, mem[i, TICK])
    elif state == TURN_COMP:
        enter(mem, i, WALL_FOLLOWING, mem[i, TICK])


@njit(cache=True)
def facing_goal_again(mem: np.ndarray, i: int) -> None:
    """ROTATE_TO_GOAL -> FORWARD in Alg1/Alg2: the wall is kept on the left again, reversal cleared."""
    mem[i, DIRECTION] = 1.0
    mem[i, REVERSED] = 0.0
