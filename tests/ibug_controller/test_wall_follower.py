"""Wall follower (ibug-facts §4.6) on hand-built sensor values: align, follow, inner and outer corners."""

from __future__ import annotations

import numpy as np
import pytest
from ibug_controller.wall_follower import ALIGNED, S_LOST, WallFollower, WallFollowerParams

NO = 1000.0  # "no return"


def tick(wf: WallFollower, t: int, s: float, f: float, m: float, psi: float = 0.0) -> tuple[float, float]:
    twist = wf.step(np.array([s]), np.array([f]), np.array([m]), np.array([psi]), t)
    return float(twist[0, 0]), float(twist[0, 1])


def test_start_goes_to_align_and_turns_clockwise_in_place() -> None:
    wf = WallFollower(1)
    assert tick(wf, 1, s=NO, f=1.0, m=0.45) == (0.0, -2.5)
    assert wf.states() == ["ALIGN"]


def test_align_until_parallel_then_follow_at_full_speed() -> None:
    wf = WallFollower(1)
    tick(wf, 1, s=NO, f=1.0, m=0.45)
    tick(wf, 2, s=0.9, f=1.0, m=0.45)  # |s - f/2| = 0.4: not parallel yet
    assert wf.states() == ["ALIGN"]
    v, w = tick(wf, 3, s=0.42, f=0.8, m=0.8)  # |0.42 - 0.4| < 0.1: parallel
    assert wf.states() == ["FOLLOW"]
    assert v == 1.0 and abs(w) == 0.15


def _following(distance: float = 0.4) -> WallFollower:
    wf = WallFollower(1, WallFollowerParams(distance_m=distance))
    tick(wf, 1, s=0.4, f=0.8, m=0.8)
    tick(wf, 2, s=0.4, f=0.8, m=0.8)
    assert wf.states() == ["FOLLOW"]
    return wf


@pytest.mark.parametrize(
    ("s", "f", "expected_w"),
    [
        (0.40, 0.80, -0.15),  # h = 0.4 = D_wf, nose toward the wall (s > f/2 - 0.05): steer right
        (0.33, 0.80, +0.15),  # h ≈ 0.33, in the band, but s < f/2 - 0.05: steer left
        (0.75, 1.50, +0.15),  # h ≈ 0.75 > D_wf: too far, steer toward the wall (left)
        (0.20, 0.40, -0.15),  # h ≈ 0.2 < D_wf with f < 1.8: steer away
        (0.20, 1.90, +0.15),  # h ≈ 0.18 < D_wf but f > 1.8: steer left
    ],
)
def test_follow_steering_is_bang_bang(s: float, f: float, expected_w: float) -> None:
    wf = _following()
    assert tick(wf, 3, s=s, f=f, m=1.0) == (1.0, expected_w)
    assert wf.states() == ["FOLLOW"]


def test_inner_corner_obstacle_ahead_goes_back_to_align() -> None:
    wf = _following()
    v, w = tick(wf, 3, s=0.4, f=0.8, m=0.45)  # m < D_wf + 0.1
    assert wf.states() == ["ALIGN"]
    assert (v, w) == (0.0, -2.5)


def test_outer_corner_drives_straight_then_arcs_around_the_wall_end() -> None:
    wf = _following()
    tick(wf, 3, s=0.37, f=0.8, m=0.8)  # s' = 0.37 is remembered as s_lost
    cmds = [tick(wf, 4 + k, s=NO, f=NO, m=NO) for k in range(40)]
    assert wf.states() == ["CORNER"]
    assert wf.memory[0, ALIGNED] == 1.0
    straight = 0
    while cmds[straight] == (1.0, 0.0):
        straight += 1
    # C90 = 0.805 m at the follower's assumed 0.35 m/s: about 23 ticks.
    assert 23 <= straight <= 24
    assert cmds[straight] == pytest.approx((1.0, 1.0 / (0.37 + 0.3)))
    assert all(c == cmds[straight] for c in cmds[straight:])


def test_outer_corner_without_side_return_arcs_at_the_reference_distance() -> None:
    wf = _following()
    tick(wf, 3, s=NO, f=0.8, m=0.8)  # the side beam sees nothing just before the wall ends
    cmds = [tick(wf, 4 + k, s=NO, f=NO, m=NO) for k in range(30)]
    # first arc tick uses s_lost = 1000 (a near-straight arc), after that D_wf replaces it
    assert wf.memory[0, S_LOST] == pytest.approx(0.4)
    assert cmds[-1] == pytest.approx((1.0, 1.0 / (0.4 + 0.3)))


def test_corner_returns_to_follow_when_parallel_again() -> None:
    wf = _following()
    tick(wf, 3, s=0.4, f=NO, m=NO)
    assert wf.states() == ["CORNER"]
    tick(wf, 4, s=0.4, f=0.8, m=0.8, psi=0.5)  # |psi - psi_lost| < 1.5 and parallel
    assert wf.states() == ["FOLLOW"]


def test_corner_blocked_ahead_goes_to_align() -> None:
    wf = _following()
    tick(wf, 3, s=0.4, f=NO, m=NO)
    v, w = tick(wf, 4, s=NO, f=NO, m=0.3)
    assert wf.states() == ["ALIGN"] and (v, w) == (0.0, -2.5)


def test_robots_are_independent_and_reset_per_row() -> None:
    wf = WallFollower(2)
    twist = wf.step(np.array([0.4, NO]), np.array([0.8, 1.0]), np.array([0.8, 0.45]), np.zeros(2), 1)
    twist = wf.step(np.array([0.4, NO]), np.array([0.8, 1.0]), np.array([0.8, 0.45]), np.zeros(2), 2)
    assert wf.states() == ["FOLLOW", "ALIGN"]
    assert twist[0, 0] == 1.0 and tuple(twist[1]) == (0.0, -2.5)
    wf.reset(np.array([0]))
    assert wf.states() == ["START", "ALIGN"]
