"""The bug algorithms' left-hand wall follower (ibug-facts §4.6), batched over robots.

Inputs per tick are the bug-code sensor values: s = left side range, f = front-left range (+27.4°),
m = minimum of the 20-beam front wedge (all with 0 already mapped to 1000 = no return), ψ = raw yaw and
the tick counter t. Output is a twist (v, w) in the bridge's units (§5: v = 1 ≈ 34.35 cm/s).

The memory of N robots is one float64 array [N, N_FIELDS]; `follow_tick` advances one row and is meant to
be called from other numba kernels (I-Bug does), `follow_batch` advances all rows. Faithful quirks kept on
purpose: headings compared without wrapping, the bang-bang FOLLOW steering, the CORNER turn that
practically never runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

# Follower states.
START = 0
ALIGN = 1
FOLLOW = 2
CORNER = 3
STATE_NAMES = ("START", "ALIGN", "FOLLOW", "CORNER")

# Columns of the memory array.
STATE = 0
F_PREV = 1
S_PREV = 2
PSI_PREV = 3
PSI_LOST = 4
S_LOST = 5
PSI_TURN = 6
CORNER_DIST = 7
ALIGNED = 8
T_STATE = 9
N_FIELDS = 10

LOST_RANGE_M = 2.0  # f beyond this = the wall in front-left is gone (an outer corner)
TURN_W = 2.5  # in-place rotation command (twist units)
STEER_W = 0.15  # FOLLOW's bang-bang steering
BAND_M = 0.1  # tolerance around the reference distance
ASSUMED_SPEED_M_S = 0.35  # the follower's idea of the speed at v = 1 (ticks = distance / 0.35 * 10)
SIN60 = math.sin(math.pi / 3.0)
COS60 = 0.5


@dataclass(frozen=True)
class WallFollowerParams:
    """Reference distance D_wf and corner-drive cap C90 (§9 Q2 recommended values)."""

    distance_m: float = 0.4
    corner_cap_m: float = 0.805


def new_memory(n: int) -> np.ndarray:
    """Memory for n robots, every row freshly reset (state START, all memories 0)."""
    return np.zeros((n, N_FIELDS), dtype=np.float64)


@njit(cache=True)
def reset_row(mem: np.ndarray, i: int) -> None:
    """Reset row i of the memory (state START, all memories 0); works on rows of any width."""
    for k in range(mem.shape[1]):
        mem[i, k] = 0.0


@njit(cache=True)
def _parallel(s: float, f: float) -> bool:
    return abs(s - f / 2.0) < BAND_M


@njit(cache=True)
def follow_tick(
    mem: np.ndarray, i: int, s: float, f: float, m: float, psi: float, t: float, d_wf: float, c90: float
) -> tuple[float, float]:
    """One tick of robot i, wall on the left (I-Bug's only side): `follow_tick_side` with direction +1."""
    return follow_tick_side(mem, i, s, f, m, psi, t, d_wf, c90, 1.0)


@njit(cache=True)
def follow_tick_side(
    mem: np.ndarray,
    i: int,
    s: float,
    f: float,
    m: float,
    psi: float,
    t: float,
    d_wf: float,
    c90: float,
    direction: float,
) -> tuple[float, float]:
    """One tick of robot i: transitions (a later check overrides an earlier one), then the action.

    `direction` +1 keeps the wall on the left, -1 on the right (bug-zoo-facts A1: the caller passes the
    side range and front ray of that side; in-place turns are -direction * 2.5, away from the wall, and
    arcs +direction / r, toward it). Every angle test is mirrored by `direction` (inferred: the facts give
    the left-hand form); with +1 the arithmetic is exactly the left-hand follower's.
    """
    state = int(mem[i, STATE])
    # --- transitions: only the current state's branch runs; every transition stamps t_state
    if state == START:
        mem[i, PSI_PREV] = psi
        state = ALIGN
        mem[i, T_STATE] = t
    elif state == ALIGN:
        if _parallel(s, f):
            state = FOLLOW
            mem[i, T_STATE] = t
        if f > LOST_RANGE_M:
            mem[i, S_LOST] = mem[i, S_PREV] - 0.2
            mem[i, PSI_LOST] = mem[i, PSI_PREV]
            mem[i, PSI_TURN] = psi + direction * 1.5
            mem[i, ALIGNED] = 0.0
            mem[i, CORNER_DIST] = mem[i, S_LOST] * math.sin(
                direction * (mem[i, PSI_TURN] - mem[i, PSI_LOST]) - 0.52
            )
            state = CORNER
            mem[i, T_STATE] = t
    elif state == FOLLOW:
        if m < d_wf + BAND_M:  # obstacle ahead: an inner corner
            mem[i, PSI_PREV] = psi
            mem[i, PSI_TURN] = psi
            state = ALIGN
            mem[i, T_STATE] = t
        if f > LOST_RANGE_M:  # the wall ended: an outer corner
            mem[i, S_LOST] = mem[i, S_PREV]
            mem[i, PSI_LOST] = mem[i, PSI_PREV]
            mem[i, PSI_TURN] = psi + direction * 1.5
            mem[i, CORNER_DIST] = c90
            mem[i, ALIGNED] = 1.0
            state = CORNER
            mem[i, T_STATE] = t
    elif state == CORNER:
        if _parallel(s, f) and abs(psi - mem[i, PSI_LOST]) < 1.5:
            state = FOLLOW
            mem[i, T_STATE] = t
        if m < d_wf + BAND_M:
            mem[i, S_LOST] = mem[i, S_PREV]
            mem[i, PSI_LOST] = mem[i, PSI_PREV]
            mem[i, CORNER_DIST] = mem[i, S_LOST] * math.sin(
                direction * (mem[i, PSI_TURN] - mem[i, PSI_LOST]) - 0.52
            )
            state = ALIGN
            mem[i, T_STATE] = t
    mem[i, STATE] = state

    # --- action in the state just entered (w > 0 below = toward the wall side, multiplied by direction)
    v = 0.0
    w = 0.0
    if state == ALIGN:
        w = -TURN_W
    elif state == FOLLOW:
        v = 1.0
        h = s * f * SIN60 / math.sqrt(s * s + f * f - 2.0 * s * f * COS60)
        if abs(h - d_wf) < BAND_M:
            w = -STEER_W if s > f / 2.0 - 0.05 else STEER_W
        elif h > d_wf:
            w = STEER_W
        else:
            w = -STEER_W if f < 1.8 else STEER_W
    elif state == CORNER:
        if mem[i, ALIGNED] == 0.0:
            if direction * (psi - mem[i, PSI_TURN]) > -1.5:
                w = -TURN_W
            else:
                mem[i, ALIGNED] = 1.0
                mem[i, T_STATE] = t
        mem[i, CORNER_DIST] = min(mem[i, CORNER_DIST], c90)
        if mem[i, ALIGNED] != 0.0:
            if t - mem[i, T_STATE] < mem[i, CORNER_DIST] / ASSUMED_SPEED_M_S * 10.0:
                v = 1.0
                w = 0.0
            else:
                v = 1.0
                w = 1.0 / (mem[i, S_LOST] + 0.3)
                if mem[i, S_LOST] > 999.0:  # no side return when the wall was lost
                    mem[i, S_LOST] = d_wf
    mem[i, F_PREV] = f
    mem[i, S_PREV] = s
    mem[i, PSI_PREV] = psi
    return v, direction * w


@njit(cache=True)
def follow_batch(
    mem: np.ndarray,
    s: np.ndarray,
    f: np.ndarray,
    m: np.ndarray,
    psi: np.ndarray,
    t: float,
    d_wf: float,
    c90: float,
    twist_out: np.ndarray,
) -> None:
    """One tick for every row; twist_out[i] = (v, w)."""
    for i in range(mem.shape[0]):
        v, w = follow_tick(mem, i, s[i], f[i], m[i], psi[i], t, d_wf, c90)
        twist_out[i, 0] = v
        twist_out[i, 1] = w


class WallFollower:
    """Python face of the kernel, for tests and for reuse outside I-Bug."""

    def __init__(self, n: int, params: WallFollowerParams | None = None) -> None:
        self.params = params or WallFollowerParams()
        self.memory = new_memory(n)

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Restart the follower of every robot, or of `rows` only."""
        if rows is None:
            self.memory[:] = 0.0
        else:
            self.memory[rows] = 0.0

    def states(self) -> list[str]:
        """The follower's state name per robot."""
        return [STATE_NAMES[int(v)] for v in self.memory[:, STATE]]

    def step(self, s: np.ndarray, f: np.ndarray, m: np.ndarray, psi: np.ndarray, t: float) -> np.ndarray:
        """Advance every robot one tick; returns the twist [N, 2] = (v, w)."""
        twist = np.zeros((self.memory.shape[0], 2))
        follow_batch(
            self.memory,
            np.asarray(s, dtype=np.float64),
            np.asarray(f, dtype=np.float64),
            np.asarray(m, dtype=np.float64),
            np.asarray(psi, dtype=np.float64),
            float(t),
            self.params.distance_m,
            self.params.corner_cap_m,
            twist,
        )
        return twist
