"""The shared wall follower on either side (bug-zoo-facts A1/A2): direction -1 is the mirror image of +1,
and direction +1 is the left-hand follower of I-Bug, bit for bit."""

from __future__ import annotations

import numpy as np
from ibug_controller.wall_follower import N_FIELDS, follow_tick, follow_tick_side


def _readings(rng: np.random.Generator, n: int) -> list[tuple[float, float, float, float]]:
    out = []
    for _ in range(n):
        s, f, m = (1000.0 if rng.random() < 0.15 else rng.uniform(0.2, 1.9) for _ in range(3))
        out.append((s, f, m, rng.uniform(-3.0, 3.0)))
    return out


def test_right_hand_is_the_mirror_of_left_hand() -> None:
    rng = np.random.default_rng(5)
    left = np.zeros((1, N_FIELDS))
    right = np.zeros((1, N_FIELDS))
    states = set()
    for t, (s, f, m, psi) in enumerate(_readings(rng, 3000), start=1):
        vl, wl = follow_tick_side(left, 0, s, f, m, psi, float(t), 0.4, 0.805, 1.0)
        vr, wr = follow_tick_side(right, 0, s, f, m, -psi, float(t), 0.4, 0.805, -1.0)
        assert vl == vr and wl == -wr
        states.add(int(left[0, 0]))
    assert states == {1, 2, 3}  # align, follow and corner all visited


def test_left_hand_is_the_ibug_follower_bit_for_bit() -> None:
    rng = np.random.default_rng(6)
    a = np.zeros((1, N_FIELDS))
    b = np.zeros((1, N_FIELDS))
    for t, (s, f, m, psi) in enumerate(_readings(rng, 2000), start=1):
        assert follow_tick(a, 0, s, f, m, psi, float(t), 0.4, 0.805) == follow_tick_side(
            b, 0, s, f, m, psi, float(t), 0.4, 0.805, 1.0
        )
    assert np.array_equal(a, b)
