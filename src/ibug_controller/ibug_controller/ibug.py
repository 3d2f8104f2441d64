"""I-Bug 2 (tudelft/bug_algorithms i_bug_2_controller, ibug-facts §2–§5) as a batched policy.

All robots advance in one numba kernel per tick (no Python loop over robots). The memory of N robots is
two float64 arrays: I-Bug's own [N, N_FIELDS] and the wall follower's (ibug_controller.wall_follower).
Single-robot use (the ROS node) is the same policy with n = 1.

Faithful choices (facts §9): D = D_wf = 0.4, C90 = 0.805, the follower is reset at episode start and on
every leave, the goal vector comes from command dead reckoning (0.035 m per tick at v = 1, +1.9 %), the
hit test uses the deterministic robust fit of ibug_controller.robust_fit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numba import njit

from ibug_controller import wall_follower as wfm
from ibug_controller.robust_fit import NO_RETURN, NOMINAL_WEDGE_ANGLES, wall_distance
from ibug_controller.wall_follower import WallFollowerParams, follow_tick, reset_row

# I-Bug states.
ROTATE_TO_GOAL = 0
FORWARD = 1
WALL_FOLLOWING = 2
STATE_NAMES = ("ROTATE_TO_GOAL", "FORWARD", "WALL_FOLLOWING")

# Columns of I-Bug's memory array.
STATE = 0
FIRST_ROTATE = 1
I_H = 2  # rho at the previous hit point
H_X = 3  # hit position, odometry frame
H_Y = 4
LAST_BEARING = 5
R1 = 6  # RAB range one tick ago (cm)
R2 = 7  # two ticks ago
T_STATE = 8
ODOM_X = 9
ODOM_Y = 10
V_PREV = 11
GOAL_DX = 12
GOAL_DY = 13
TICK = 14
STARTED = 15
RHO = 16  # last goal distance / bearing from odometry (kept for inspection)
BETA = 17
D_WALL = 18
N_FIELDS = 19

# Beam layout of the I-Bug sensor preset (facts §1): ring [front, left, back, right], then the wedge.
N_BEAMS = 24
SIDE_BEAM = 1
WEDGE_FIRST = 4
FRONT_LEFT_BEAM = 23

ODOM_M_PER_V = 0.035  # the bug code's dead-reckoning step per tick at v = 1
BEARING_WINDOW = 0.05
HIT_MARGIN_M = 0.1
LEAVE_MIN_MOVE_M = 0.05
STRAIGHT_TICKS = 20  # ROTATE_TO_GOAL drives straight this long before arcing around the wall end
TURN_W = wfm.TURN_W  # the same in-place rotation command as the follower's
# Twist -> wheel speed of the ARGoS bridge (facts §5), cm/s.
HALF_AXLE_M = 0.07
TWIST_PER_CM_S = 0.029112741


@dataclass(frozen=True)
class IBugParams:
    """D (hit distance - 0.1) and the wall follower's constants (§9 Q2 recommended values)."""

    wall_distance_m: float = 0.4
    follower: WallFollowerParams = WallFollowerParams()


@dataclass
class IBugState:
    """Policy state of N robots (plain arrays, so it can be inspected and copied)."""

    memory: np.ndarray  # [N, N_FIELDS]
    follower: np.ndarray  # [N, wall_follower.N_FIELDS]

    def states(self) -> list[str]:
        """I-Bug's state name per robot (ROTATE_TO_GOAL, FORWARD, WALL_FOLLOWING)."""
        return [STATE_NAMES[int(v)] for v in self.memory[:, STATE]]

    def follower_states(self) -> list[str]:
        """The wall follower's state name per robot."""
        return [wfm.STATE_NAMES[int(v)] for v in self.follower[:, wfm.STATE]]


def twist_to_wheels(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(v, w) twist units -> (left, right) wheel speeds in cm/s, the bridge's formula (no saturation)."""
    left = (v - HALF_AXLE_M * w) / TWIST_PER_CM_S
    right = (v + HALF_AXLE_M * w) / TWIST_PER_CM_S
    return np.stack([left, right], axis=-1)


@njit(cache=True)
def no_return(r: float) -> float:
    """A raw reading (0 = nothing hit) as the bug code sees it: 0 becomes NO_RETURN (1000)."""
    return NO_RETURN if r <= 0.0 else r


@njit(cache=True)
def wrap(angle: float) -> float:
    """`angle` wrapped to [-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


@njit(cache=True)
def _reset_row(mem: np.ndarray, i: int) -> None:
    reset_row(mem, i)  # the follower's row reset zeroes any row width
    mem[i, STATE] = ROTATE_TO_GOAL
    mem[i, FIRST_ROTATE] = 1.0
    mem[i, I_H] = NO_RETURN


@njit(cache=True)
def goal_vector(
    mem: np.ndarray, i: int, range_cm: float, bearing: float, psi: float, odo_dev: float = 0.0
) -> tuple[float, float]:
    """Odometry update, then (rho m, beta rad) of the goal in the body frame (facts §2).

    `odo_dev` is added to this tick's dead-reckoning step (the odometry noise of bug-zoo-facts A1: the step
    is drawn from N(0.035 v, sigma)); at 0 the step is exactly the noise-free one.
    """
    if mem[i, STARTED] == 0.0:
        # First tick: the goal offset is taken from ground truth (RAB range and bearing at the start).
        dist = range_cm / 100.0
        mem[i, GOAL_DX] = dist * math.cos(psi + bearing)
        mem[i, GOAL_DY] = dist * math.sin(psi + bearing)
        mem[i, R1] = range_cm
        mem[i, STARTED] = 1.0
        return NO_RETURN, 2.0 * NO_RETURN
    step = ODOM_M_PER_V * mem[i, V_PREV] + odo_dev  # integrates commands even when the robot is blocked
    mem[i, ODOM_X] += step * math.cos(psi)
    mem[i, ODOM_Y] += step * math.sin(psi)
    dx = mem[i, GOAL_DX] - mem[i, ODOM_X]
    dy = mem[i, GOAL_DY] - mem[i, ODOM_Y]
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - psi)


@njit(cache=True)
def ibug_tick(
    mem: np.ndarray,
    fol: np.ndarray,
    i: int,
    prox: np.ndarray,
    range_cm: float,
    bearing: float,
    psi: float,
    nominal_angles: np.ndarray,
    d: float,
    d_wf: float,
    c90: float,
    odo_dev: float = 0.0,
    rho_dev: float = 0.0,
) -> tuple[float, float]:
    """One I-Bug 2 tick of robot i: transitions, then the action of the state just entered -> (v, w).

    `odo_dev` (m, this tick's odometry step error) and `rho_dev` (m, added to the goal distance) are the
    noise hooks of the bug zoo (ibug_controller.bugs); at 0 the tick is the noise-free I-Bug 2.
    """
    t = mem[i, TICK] + 1.0
    mem[i, TICK] = t
    rho, beta = goal_vector(mem, i, range_cm, bearing, psi, odo_dev)
    rho += rho_dev
    s = no_return(prox[SIDE_BEAM])
    f = no_return(prox[FRONT_LEFT_BEAM])
    m = NO_RETURN
    for k in range(WEDGE_FIRST, N_BEAMS):
        m = min(m, no_return(prox[k]))
    state = int(mem[i, STATE])
    # d_wall only matters outside wall following; skipping the fit there saves most of its cost.
    d_wall = NO_RETURN
    if state != WALL_FOLLOWING:
        d_wall = wall_distance(prox[WEDGE_FIRST:N_BEAMS], nominal_angles)
    mem[i, RHO] = rho
    mem[i, BETA] = beta
    mem[i, D_WALL] = d_wall

    if state == FORWARD:
        if d_wall < d + HIT_MARGIN_M:
            mem[i, I_H] = rho
            mem[i, H_X] = mem[i, ODOM_X]
            mem[i, H_Y] = mem[i, ODOM_Y]
            state = WALL_FOLLOWING
            mem[i, T_STATE] = t
    elif state == WALL_FOLLOWING:
        r1 = mem[i, R1]
        local_min = r1 < mem[i, R2] and r1 <= range_cm  # also true on a plateau (facts §4.5)
        closer = rho < mem[i, I_H]
        moved = (
            abs(mem[i, ODOM_X] - mem[i, H_X]) >= LEAVE_MIN_MOVE_M
            or abs(mem[i, ODOM_Y] - mem[i, H_Y]) >= LEAVE_MIN_MOVE_M
        )
        if local_min and closer and moved:
            mem[i, LAST_BEARING] = beta
            reset_row(fol, i)
            state = ROTATE_TO_GOAL
            mem[i, T_STATE] = t
    else:  # ROTATE_TO_GOAL
        if abs(beta) < BEARING_WINDOW:
            mem[i, FIRST_ROTATE] = 0.0
            state = FORWARD
            mem[i, T_STATE] = t
        if d_wall < d + HIT_MARGIN_M:
            # i_H and H are not updated on this path: a re-hit keeps the old hit point.
            mem[i, FIRST_ROTATE] = 0.0
            state = WALL_FOLLOWING
            mem[i, T_STATE] = t
    mem[i, STATE] = state

    v = 0.0
    w = 0.0
    if state == FORWARD:
        v = 1.0
    elif state == WALL_FOLLOWING:
        v, w = follow_tick(fol, i, s, f, m, psi, t, d_wf, c90)
    elif mem[i, FIRST_ROTATE] != 0.0 or mem[i, LAST_BEARING] < 0.0:
        w = -TURN_W  # always clockwise, even when the goal is to the left
    elif t - mem[i, T_STATE] < STRAIGHT_TICKS:
        v = 1.0
    else:
        v = 1.0
        w = 1.0 / (d + 0.4)  # arc around the wall end the robot just left
    mem[i, R2] = mem[i, R1]
    mem[i, R1] = range_cm
    mem[i, V_PREV] = v
    return v, w


@njit(cache=True)
def ibug_batch(
    mem: np.ndarray,
    fol: np.ndarray,
    prox: np.ndarray,
    range_cm: np.ndarray,
    bearing: np.ndarray,
    yaw: np.ndarray,
    done: np.ndarray,
    nominal_angles: np.ndarray,
    d: float,
    d_wf: float,
    c90: float,
    twist_out: np.ndarray,
) -> None:
    """`ibug_tick` for every robot not done, writing (v, w) twist units to float64 `twist_out` [N, 2].

    `mem` [N, N_FIELDS] and `fol` [N, wall_follower.N_FIELDS] advance in place; done robots get (0, 0).
    `prox` is float64 [N, 24] (the IBUG_24 beams, m); `range_cm`, `bearing` (rad), `yaw` (rad) are [N].
    """
    for i in range(mem.shape[0]):
        if done[i]:
            twist_out[i, 0] = 0.0
            twist_out[i, 1] = 0.0
            continue
        v, w = ibug_tick(mem, fol, i, prox[i], range_cm[i], bearing[i], yaw[i], nominal_angles, d, d_wf, c90)
        twist_out[i, 0] = v
        twist_out[i, 1] = w


@njit(cache=True)
def reset_batch(mem: np.ndarray, fol: np.ndarray) -> None:
    """Reset every row of I-Bug's memory (ROTATE_TO_GOAL, first rotation pending) and the follower's."""
    for i in range(mem.shape[0]):
        _reset_row(mem, i)
        reset_row(fol, i)


def ibug_sensors(sensors: Any, owner: str) -> Any:
    """`sensors` (None: the preset IBUG_24) checked to be I-Bug's: 24 beams, goal range and bearing."""
    if sensors is None:
        from footbot_sim.sensors import IBUG_24

        sensors = IBUG_24
    n_rays = len(sensors.ray_angles)
    if n_rays != N_BEAMS or not sensors.range or not sensors.bearing:
        raise ValueError(
            f"{owner}: sensors must be the 24-beam preset IBUG_24 (range and bearing), got {n_rays} rays"
        )
    return sensors


IBUG_OBSERVATION = ("proximity", "range_cm", "bearing", "yaw", "done")  # the fields I-Bug reads


def observation_arrays(obs: Any, *names: str) -> list[np.ndarray]:
    """The named fields of a footbot_sim observation as the kernels take them (C-contiguous float64;
    `done` bool)."""
    kinds = {"done": np.bool_}
    return [np.ascontiguousarray(getattr(obs, k), dtype=kinds.get(k, np.float64)) for k in names]


class IBugPolicy:
    """I-Bug 2 as a footbot_sim BatchedPolicy: reset(n) -> IBugState; act(state, obs) -> wheels cm/s.

    `sensors` must be the 24-beam preset `IBUG_24` (2 m beams, range and bearing). The wheel speeds come
    from the ROS bridge formula and are not saturated (its 0.8 m arcs need 37.3 cm/s on the outer wheel),
    so the policy carries `episode_settings = {"max_wheel_cm_s": None}`: `run_episodes` and
    `run_experiment` then run it unclamped whatever `EpisodeParams` the caller passes.
    """

    # The I-Bug bridge does not saturate the wheels (ibug-facts §5): footbot_sim.policy.episode_params_for.
    episode_settings: Mapping[str, Any] = MappingProxyType({"max_wheel_cm_s": None})

    def __init__(self, sensors: Any = None, params: IBugParams | None = None) -> None:
        sensors = ibug_sensors(sensors, type(self).__name__)
        self.sensors = sensors
        self.params = params or IBugParams()
        self.last_twist: np.ndarray = np.zeros((0, 2))  # (v, w) of the last act, for inspection

    def reset(self, n: int) -> IBugState:
        """Fresh memory for n robots (a new episode)."""
        state = IBugState(np.zeros((n, N_FIELDS)), wfm.new_memory(n))
        reset_batch(state.memory, state.follower)
        return state

    def act(self, pstate: IBugState, obs: Any) -> tuple[IBugState, np.ndarray]:
        """One tick for every robot: (state, wheel speeds float64 [N, 2] in cm/s, not saturated)."""
        n = pstate.memory.shape[0]
        twist = np.zeros((n, 2))
        prox, range_cm, bearing, yaw, done = observation_arrays(obs, *IBUG_OBSERVATION)
        ibug_batch(
            pstate.memory,
            pstate.follower,
            prox,
            range_cm,
            bearing,
            yaw,
            done,
            NOMINAL_WEDGE_ANGLES,
            self.params.wall_distance_m,
            self.params.follower.distance_m,
            self.params.follower.corner_cap_m,
            twist,
        )
        self.last_twist = twist
        return pstate, twist_to_wheels(twist[:, 0], twist[:, 1])
