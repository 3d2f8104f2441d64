"""I-Bug 2 state machine (ibug-facts §2–§4) on hand-built observations: first rotation, hit, leave on a local
range minimum, the hit-point range check, the leave manoeuvre and the bridge's twist -> wheels mapping."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
import pytest
from ibug_controller.ibug import IBugPolicy, twist_to_wheels
from ibug_controller.robust_fit import NOMINAL_WEDGE_ANGLES

from ibug_controller import ibug as ib

GOAL_BEARING0 = math.pi / 4  # the start pose of the kim environments faces +x with the goal at +45°


class Obs(NamedTuple):
    """Same fields as footbot_sim.engine.Observation."""

    proximity: np.ndarray
    range_cm: np.ndarray
    bearing: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    collided: np.ndarray
    done: np.ndarray


def ibug_sensors() -> SimpleNamespace:
    angles = (0.0, math.pi / 2, math.pi, -math.pi / 2) + tuple(-0.52 + k * 0.0525 for k in range(20))
    return SimpleNamespace(ray_angles=angles, range=True, bearing=True, ray_length_m=2.0)


def wall_ahead(distance: float) -> np.ndarray:
    """Readings of a wall square to the heading at `distance` from the body surface."""
    prox = np.zeros(24)
    prox[4:] = distance / np.cos(NOMINAL_WEDGE_ANGLES)
    prox[4:][prox[4:] >= 2.0] = 0.0
    return prox


def following_readings() -> np.ndarray:
    """Side 0.4 m and front-left 0.8 m: parallel to a wall on the left, nothing ahead."""
    prox = np.zeros(24)
    prox[ib.SIDE_BEAM] = 0.4
    prox[ib.FRONT_LEFT_BEAM] = 0.8
    return prox


class Bot:
    """One robot driven by hand: each tick() is one controller step on the given readings."""

    def __init__(self) -> None:
        self.policy = IBugPolicy(ibug_sensors())
        self.state = self.policy.reset(1)

    def tick(
        self, prox: np.ndarray | None = None, range_cm: float = 1000.0, yaw: float = 0.0
    ) -> tuple[float, float]:
        obs = Obs(
            proximity=(np.zeros(24) if prox is None else prox)[None, :],
            range_cm=np.array([range_cm]),
            bearing=np.array([GOAL_BEARING0 - yaw]),
            x=np.zeros(1),
            y=np.zeros(1),
            yaw=np.array([yaw]),
            collided=np.zeros(1, bool),
            done=np.zeros(1, bool),
        )
        self.state, wheels = self.policy.act(self.state, obs)
        v, w = self.policy.last_twist[0]
        assert wheels[0] == pytest.approx(twist_to_wheels(np.array([v]), np.array([w]))[0])
        return float(v), float(w)

    @property
    def name(self) -> str:
        return self.state.states()[0]

    @property
    def mem(self) -> np.ndarray:
        return self.state.memory[0]


def bot_facing_goal() -> Bot:
    """After the first tick (turn clockwise), yaw = the goal direction: FORWARD."""
    bot = Bot()
    assert bot.tick(yaw=0.0) == (0.0, -2.5)
    assert bot.name == "ROTATE_TO_GOAL"
    assert bot.tick(yaw=GOAL_BEARING0) == (1.0, 0.0)
    assert bot.name == "FORWARD"
    return bot


def bot_following(range_cm: float = 1000.0) -> Bot:
    """FORWARD, hit a wall at 0.45 m, then follow it toward the goal for a few ticks (odometry moves)."""
    bot = bot_facing_goal()
    for _ in range(3):
        bot.tick(yaw=GOAL_BEARING0, range_cm=range_cm)
    bot.tick(prox=wall_ahead(0.45), yaw=GOAL_BEARING0, range_cm=range_cm)
    assert bot.name == "WALL_FOLLOWING"
    for _ in range(4):  # follower: START -> ALIGN (turn), then FOLLOW (v = 1)
        bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=range_cm)
    assert bot.state.follower_states() == ["FOLLOW"]
    return bot


def test_first_tick_turns_clockwise_even_with_the_goal_on_the_left() -> None:
    bot = Bot()
    for _ in range(5):
        assert bot.tick(yaw=0.0) == (0.0, -2.5)  # yaw held at 0: never within ±0.05 of the goal
    assert bot.name == "ROTATE_TO_GOAL"
    assert bot.mem[ib.FIRST_ROTATE] == 1.0


def test_odometry_is_command_dead_reckoning() -> None:
    bot = bot_facing_goal()
    for _ in range(10):
        bot.tick(yaw=GOAL_BEARING0)  # FORWARD: v = 1; odometry advances 0.035 m per tick on the yaw
    # 10 integrations of v = 1 (the first FORWARD tick integrates the previous v = 0)
    assert math.hypot(bot.mem[ib.ODOM_X], bot.mem[ib.ODOM_Y]) == pytest.approx(10 * 0.035)
    assert bot.mem[ib.RHO] == pytest.approx(10.0 - 10 * 0.035)
    assert bot.mem[ib.BETA] == pytest.approx(0.0, abs=1e-9)


def test_hit_when_wall_closer_than_d_plus_margin() -> None:
    bot = bot_facing_goal()
    bot.tick(prox=wall_ahead(0.7), yaw=GOAL_BEARING0)
    assert bot.name == "FORWARD"  # 0.7 m: not a hit
    assert bot.mem[ib.D_WALL] == pytest.approx(0.7, abs=0.005)
    rho_before = bot.mem[ib.RHO]
    v, w = bot.tick(prox=wall_ahead(0.45), yaw=GOAL_BEARING0)
    assert bot.name == "WALL_FOLLOWING"
    assert bot.mem[ib.I_H] == pytest.approx(rho_before - 0.035)  # rho at the hit point
    assert (bot.mem[ib.H_X], bot.mem[ib.H_Y]) == (bot.mem[ib.ODOM_X], bot.mem[ib.ODOM_Y])
    assert (v, w) == (0.0, -2.5)  # the follower starts by aligning (turn clockwise in place)


def test_leave_on_a_local_range_minimum_after_moving_closer() -> None:
    bot = bot_following(range_cm=500.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=490.0)
    assert bot.name == "WALL_FOLLOWING"  # still decreasing: no minimum yet
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=495.0)  # 500 > 490 <= 495
    assert bot.name == "ROTATE_TO_GOAL"
    assert bot.state.follower_states() == ["START"]  # the follower is reset on every leave
    assert bot.mem[ib.LAST_BEARING] == pytest.approx(bot.mem[ib.BETA])


def test_plateau_counts_as_a_minimum() -> None:
    bot = bot_following(range_cm=500.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=490.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=490.0)
    assert bot.name == "ROTATE_TO_GOAL"


def test_no_leave_unless_closer_than_the_hit_point() -> None:
    bot = bot_following(range_cm=500.0)
    bot.state.memory[0, ib.I_H] = bot.mem[ib.RHO] - 1.0  # pretend the hit point was 1 m closer
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=490.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0, range_cm=495.0)
    assert bot.name == "WALL_FOLLOWING"


def test_no_leave_before_moving_away_from_the_hit_point() -> None:
    bot = bot_facing_goal()
    bot.tick(prox=wall_ahead(0.45), yaw=GOAL_BEARING0, range_cm=500.0)
    # the follower aligns (turns in place: no odometry) while the range shows a minimum
    bot.tick(prox=wall_ahead(0.45), yaw=GOAL_BEARING0, range_cm=490.0)
    bot.tick(prox=wall_ahead(0.45), yaw=GOAL_BEARING0, range_cm=495.0)
    assert bot.name == "WALL_FOLLOWING"


def test_leave_toward_the_wall_side_drives_straight_then_arcs_left() -> None:
    bot = bot_following(range_cm=500.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 - 0.3, range_cm=490.0)
    cmd = bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 - 0.3, range_cm=495.0)
    assert bot.name == "ROTATE_TO_GOAL" and bot.mem[ib.LAST_BEARING] > 0  # goal on the wall's side
    cmds = [cmd] + [bot.tick(yaw=GOAL_BEARING0 - 0.3) for _ in range(25)]
    assert cmds[:20] == [(1.0, 0.0)] * 20
    assert cmds[20] == pytest.approx((1.0, 1.0 / 0.8))  # radius D + 0.4 = 0.8 m


def test_leave_with_goal_away_from_the_wall_turns_clockwise_then_forward() -> None:
    bot = bot_following(range_cm=500.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 + 0.3, range_cm=490.0)
    cmd = bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 + 0.3, range_cm=495.0)
    assert bot.mem[ib.LAST_BEARING] < 0 and cmd == (0.0, -2.5)
    yaw = GOAL_BEARING0 + 0.3
    for _ in range(10):
        yaw -= 0.0859
        if bot.tick(yaw=yaw) == (1.0, 0.0):
            break
    assert bot.name == "FORWARD"


def test_rehit_while_rotating_keeps_the_old_hit_point() -> None:
    bot = bot_following(range_cm=500.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 + 0.3, range_cm=490.0)
    bot.tick(prox=following_readings(), yaw=GOAL_BEARING0 + 0.3, range_cm=495.0)
    i_h = bot.mem[ib.I_H]
    assert bot.name == "ROTATE_TO_GOAL"
    bot.tick(prox=wall_ahead(0.3), yaw=GOAL_BEARING0 + 0.3, range_cm=495.0)
    assert bot.name == "WALL_FOLLOWING"
    assert bot.mem[ib.I_H] == i_h


def test_done_robots_get_zero_command_and_frozen_memory() -> None:
    policy = IBugPolicy(ibug_sensors())
    state = policy.reset(2)
    obs = Obs(
        np.zeros((2, 24)),
        np.full(2, 900.0),
        np.full(2, 0.5),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2, bool),
        np.array([False, True]),
    )
    state, wheels = policy.act(state, obs)
    assert np.all(wheels[1] == 0.0) and state.memory[1, ib.TICK] == 0.0
    assert wheels[0, 0] > 0 > wheels[0, 1]  # clockwise turn in place: left forward, right backward


def test_twist_to_wheels_is_the_bridge_formula() -> None:
    wheels = twist_to_wheels(np.array([1.0, 0.0, 1.0]), np.array([0.0, 2.5, 1.25]))
    assert wheels[0] == pytest.approx([34.349, 34.349], abs=1e-3)  # v = 1 -> 34.35 cm/s
    assert wheels[1] == pytest.approx([-6.011, 6.011], abs=1e-3)
    # a 0.8 m arc: the outer (right) wheel exceeds the 34.35 clamp, the bridge does not saturate
    assert wheels[2, 1] == pytest.approx(37.35, abs=0.01)
    radius = 0.14 / 2 * (wheels[2, 1] + wheels[2, 0]) / (wheels[2, 1] - wheels[2, 0])
    assert radius == pytest.approx(0.8)


def test_policy_rejects_other_sensor_layouts() -> None:
    with pytest.raises(ValueError, match="24"):
        IBugPolicy(SimpleNamespace(ray_angles=(0.0,) * 12, range=True, bearing=True))


def test_inner_corner_while_wall_following_turns_in_place() -> None:
    bot = bot_following()
    blocked = following_readings()
    blocked[4:12] = 0.42  # a wall ahead on the right half of the wedge: m < D_wf + 0.1
    assert bot.tick(prox=blocked, yaw=GOAL_BEARING0) == (0.0, -2.5)
    assert bot.name == "WALL_FOLLOWING" and bot.state.follower_states() == ["ALIGN"]


def test_outer_corner_while_wall_following_drives_around_the_wall_end() -> None:
    bot = bot_following()
    lost = np.zeros(24)  # nothing on the left or ahead any more: the wall ended
    cmds = [bot.tick(prox=lost, yaw=GOAL_BEARING0) for _ in range(30)]
    assert bot.name == "WALL_FOLLOWING" and bot.state.follower_states() == ["CORNER"]
    assert cmds[0] == (1.0, 0.0)
    assert cmds[-1] == pytest.approx((1.0, 1.0 / (0.4 + 0.3)))  # arc of radius s_lost + 0.3 around the end
