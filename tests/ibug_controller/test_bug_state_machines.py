"""The zoo's state machines (bug-zoo-facts A3-A8) on constructed cases: hits, leaves, the M-line crossing,
a repeated hit point and its reversal, the 180-degree turn, and the per-algorithm ROTATE_TO_GOAL."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bugbot import GOAL_BEARING0, Bot, facing_goal, following, hit_and_follow, wall_ahead, wall_lost
from ibug_controller.bugs import common as c
from ibug_controller.bugs.policy import BugParams, noise_row


def test_wf_drives_forward_then_follows_the_wall_for_ever() -> None:
    bot = Bot("wf")
    assert bot.tick() == (1.0, 0.0) and bot.name == "FORWARD"
    bot.tick(prox=wall_ahead(0.6))
    assert bot.name == "FORWARD"  # closest wedge obstacle 0.6 >= d_ref + 0.1
    bot.tick(prox=wall_ahead(0.45))
    assert bot.name == "WALL_FOLLOWING"
    for _ in range(40):  # no goal logic: the wall lost, the goal close, still following
        bot.tick(prox=wall_lost(), range_cm=50.0)
        assert bot.name == "WALL_FOLLOWING"


def test_wf_rotate_first_variant_turns_toward_the_goal() -> None:
    bot = Bot("wf", params=BugParams(variants=("wf-rotate-first",)))
    assert bot.tick(yaw=0.0) == (0.0, 2.5)  # the true bearing is +45 degrees: counter-clockwise
    assert bot.name == "ROTATE_TO_GOAL"
    bot.tick(yaw=GOAL_BEARING0 - 0.03)
    assert bot.name == "FORWARD"


@pytest.mark.parametrize(("algorithm", "tolerance"), [("com", 0.1), ("com1", 0.05), ("alg2", 0.05)])
def test_first_rotation_is_clockwise_and_the_bearing_tolerance_is_per_algorithm(
    algorithm: str, tolerance: float
) -> None:
    bot = Bot(algorithm)
    assert bot.tick(yaw=0.0) == (0.0, -2.5)
    bot.tick(yaw=GOAL_BEARING0 - 0.08)  # bearing 0.08: inside Com's 0.1, outside 0.05
    assert bot.name == ("FORWARD" if tolerance > 0.08 else "ROTATE_TO_GOAL")


def test_com_hit_records_the_hit_point_and_leaves_when_the_front_ray_loses_the_wall() -> None:
    bot = facing_goal("com")
    bot.tick(prox=wall_ahead(0.7))
    assert bot.name == "FORWARD" and bot.mem[c.D_WALL] == pytest.approx(0.7, abs=0.005)
    bot.tick(prox=wall_ahead(0.45))  # d_wall < d_ref + 0.1: a hit
    assert bot.name == "WALL_FOLLOWING" and bot.mem[c.HITS] == 1
    assert (bot.mem[c.H_X], bot.mem[c.H_Y]) == bot.odometry()
    bot.tick(prox=wall_lost(), yaw=0.0)
    assert bot.name == "WALL_FOLLOWING"  # not yet 0.05 m from the hit point
    for _ in range(4):
        bot.tick(prox=following(), yaw=0.0)
    assert bot.odometry()[0] - bot.mem[c.H_X] > 0.05
    bot.tick(prox=wall_lost(), yaw=0.0)
    assert bot.name == "ROTATE_TO_GOAL" and bot.follower == "START"  # the follower is reset on leave
    assert bot.mem[c.LAST_BEARING] == pytest.approx(bot.mem[c.BETA])


@pytest.mark.parametrize(
    ("algorithm", "straight", "radius"), [("com", 23, 0.6), ("com1", 20, 0.8), ("alg2", 23, 0.7)]
)
def test_after_a_leave_drive_straight_then_arc_around_the_wall_end(
    algorithm: str, straight: int, radius: float
) -> None:
    bot = facing_goal(algorithm)
    hit_and_follow(bot, ticks=6)
    bot.tick(prox=wall_lost(), yaw=0.0, range_cm=500.0)  # goal at +45 degrees: on the wall side
    assert bot.name == "ROTATE_TO_GOAL" and bot.mem[c.LAST_BEARING] > 0
    twists = [bot.tick(yaw=0.0, range_cm=500.0) for _ in range(straight + 2)]
    assert all(t == (1.0, 0.0) for t in twists[: straight - 1])
    assert twists[-1] == pytest.approx((1.0, 1.0 / radius))


def test_com1_leaves_only_closer_than_at_the_hit() -> None:
    bot = facing_goal("com1")
    hit_and_follow(bot)
    d_hit = bot.mem[c.D_HIT]
    for _ in range(10):  # follow away from the goal: farther than at the hit
        bot.tick(prox=following(), yaw=GOAL_BEARING0 + math.pi)
    bot.tick(prox=wall_lost(), yaw=GOAL_BEARING0 + math.pi)
    assert bot.name == "WALL_FOLLOWING" and bot.mem[c.RHO] > d_hit
    for _ in range(25):  # back toward the goal, past the hit point
        bot.tick(prox=following(), yaw=GOAL_BEARING0)
    bot.tick(prox=wall_lost(), yaw=GOAL_BEARING0)
    assert bot.name == "ROTATE_TO_GOAL" and bot.mem[c.RHO] < d_hit


@pytest.mark.parametrize(("algorithm", "new_record"), [("com", True), ("com1", False), ("alg2", False)])
def test_a_wall_met_while_turning_back(algorithm: str, new_record: bool) -> None:
    bot = facing_goal(algorithm)
    hit_and_follow(bot, ticks=6)
    bot.tick(prox=wall_lost(), yaw=0.0)
    assert bot.name == "ROTATE_TO_GOAL"
    d_hit = bot.mem[c.D_HIT]
    for _ in range(3):
        bot.tick(yaw=0.0)
    bot.tick(prox=wall_ahead(0.45), yaw=0.0)
    assert bot.name == "WALL_FOLLOWING"
    assert bot.mem[c.HITS] == (2 if new_record else 1)
    assert (bot.mem[c.D_HIT] != d_hit) == new_record


def _bug2_on_the_m_line(algorithm: str) -> Bot:
    """Goal at (7.07, 7.07) from the start; forward along the M-line, then a hit at 0.35 m."""
    bot = Bot(algorithm)
    assert bot.tick(yaw=0.0) == (0.0, 2.5)  # Bug2 turns toward the bearing's sign: counter-clockwise
    bot.tick(yaw=GOAL_BEARING0)
    assert bot.name == "FORWARD"
    for _ in range(10):
        bot.tick(yaw=GOAL_BEARING0)
    return bot


@pytest.mark.parametrize("algorithm", ["bug2", "alg1"])
def test_bug2_hit_threshold(algorithm: str) -> None:
    bot = _bug2_on_the_m_line(algorithm)
    bot.tick(prox=wall_ahead(0.45))
    assert bot.name == ("FORWARD" if algorithm == "bug2" else "WALL_FOLLOWING")  # Bug2: d_ref, no + 0.1
    bot.tick(prox=wall_ahead(0.35))
    assert bot.name == "WALL_FOLLOWING"


def _around_an_obstacle(bot: Bot) -> int:
    """Follow down, right, then up across the M-line; the tick (of the up leg) at which the robot left."""
    for yaw, ticks in ((-math.pi / 2, 20), (0.0, 40)):
        for _ in range(ticks):
            bot.tick(prox=following(), yaw=yaw)
            assert bot.name == "WALL_FOLLOWING"
    for k in range(60):
        bot.tick(prox=following(), yaw=math.pi / 2)
        if bot.name != "WALL_FOLLOWING":
            return k
    raise AssertionError("never left the wall")


def test_bug2_leaves_on_the_m_line_closer_than_at_the_hit_point() -> None:
    bot = _bug2_on_the_m_line("bug2")
    bot.tick(prox=wall_ahead(0.35))
    hx, hy = bot.mem[c.H_X], bot.mem[c.H_Y]
    assert hx == pytest.approx(hy)  # the hit point lies on the M-line
    _around_an_obstacle(bot)
    x, y = bot.odometry()
    slope = (bot.mem[c.GOAL_DY] - y) / (bot.mem[c.GOAL_DX] - x)
    assert abs(slope - bot.mem[c.REF_SLOPE]) < 0.1 and bot.mem[c.REF_SLOPE] == pytest.approx(1.0)
    assert bot.mem[c.RHO] < bot.mem[c.D_HIT] and abs(x - hx) > 0.5
    assert bot.name == "ROTATE_TO_GOAL" and bot.follower == "START"
    v, w = bot.tick(prox=wall_ahead(0.2))  # in place toward the goal (clockwise here), walls unchecked
    assert (v, w) == (0.0, math.copysign(2.5, bot.mem[c.BETA])) and bot.mem[c.BETA] < 0
    assert bot.name == "ROTATE_TO_GOAL"


def test_alg1_slope_tolerance_is_tighter_and_the_leave_stores_the_hit_point() -> None:
    leave_tick = {}
    for algorithm in ("bug2", "alg1"):
        bot = _bug2_on_the_m_line(algorithm)
        bot.tick(prox=wall_ahead(0.35))
        leave_tick[algorithm] = _around_an_obstacle(bot)
    assert leave_tick["alg1"] > leave_tick["bug2"]  # 0.02 instead of 0.1: nearer the line
    assert bot.mem[c.N_HIT_POINTS] == 1
    assert tuple(bot.state.hit_points[0, 0]) == (bot.mem[c.H_X], bot.mem[c.H_Y])


def _left_at(bot: Bot) -> tuple[float, float]:
    """Hit, follow and leave (Alg2's front-lost rule); returns the stored hit point."""
    hit_and_follow(bot, ticks=6)
    for _ in range(6):
        bot.tick(prox=following(), yaw=GOAL_BEARING0)
    bot.tick(prox=wall_lost(), yaw=GOAL_BEARING0)
    assert bot.name == "ROTATE_TO_GOAL" and bot.mem[c.N_HIT_POINTS] == 1
    return float(bot.state.hit_points[0, 0, 0]), float(bot.state.hit_points[0, 0, 1])


@pytest.mark.parametrize("algorithm", ["alg1", "alg2"])
def test_a_repeated_hit_point_reverses_the_direction_at_once(algorithm: str) -> None:
    bot = facing_goal(algorithm)
    bot.tick(prox=wall_ahead(0.45))
    hx, hy = bot.mem[c.H_X], bot.mem[c.H_Y]
    bot.state.hit_points[0, 0] = (hx + 0.3, hy - 0.4)  # an earlier obstacle's hit point, within 0.5 m
    bot.mem[c.N_HIT_POINTS] = 1
    bot.mem[c.STATE] = c.FORWARD  # hit again here
    bot.tick(prox=wall_ahead(0.45))
    assert bot.name == "WALL_FOLLOWING" and bot.mem[c.DIRECTION] == -1 and bot.mem[c.REVERSED] == 1
    v, w = bot.tick(prox=wall_ahead(0.45))  # the follower now keeps the wall on the right
    assert (v, w) == (0.0, 2.5)  # align: turn away from the right wall, counter-clockwise
    bot.tick(prox=following("right"))
    assert bot.follower == "FOLLOW"


def test_alg2_leave_stores_the_hit_point_and_facing_the_goal_restores_the_left_wall() -> None:
    bot = facing_goal("alg2")
    hx, hy = _left_at(bot)
    assert (hx, hy) == (bot.mem[c.H_X], bot.mem[c.H_Y])
    bot.mem[c.DIRECTION] = -1.0  # as after a reversal
    bot.mem[c.REVERSED] = 1.0
    bot.tick(yaw=GOAL_BEARING0)
    assert bot.name == "FORWARD" and bot.mem[c.DIRECTION] == 1 and bot.mem[c.REVERSED] == 0


def _turning_around(algorithm: str, yaw0: float, variants: tuple[str, ...] = ()) -> tuple[Bot, int]:
    """Wall following at a stored hit point 1 m from this obstacle's: ROTATE_180; ticks until TURN_COMP."""
    bot = facing_goal(algorithm, params=BugParams(variants=variants))
    hit_and_follow(bot, ticks=4)
    x, y = bot.odometry()
    bot.state.hit_points[0, 0] = (x + 1.0, y + 1.0)
    bot.mem[c.N_HIT_POINTS] = 1
    bot.place(x + 1.1, y + 0.9)
    yaw = yaw0
    v, w = bot.tick(prox=following(), yaw=yaw)
    assert bot.name == "ROTATE_180" and bot.mem[c.DIRECTION] == -1 and (v, w) == (0.0, 2.5)
    for k in range(1, 80):
        yaw = math.atan2(math.sin(yaw + 0.0859), math.cos(yaw + 0.0859))  # the engine's yaw in [-pi, pi)
        twist = bot.tick(prox=following("right"), yaw=yaw)
        if bot.name != "ROTATE_180":
            assert bot.name == "TURN_COMP" and twist == (0.0, 2.5)  # one tick of TURN_COMP, still turning
            bot.tick(prox=following("right"), yaw=yaw)
            assert bot.name == "WALL_FOLLOWING"
            return bot, k
    raise AssertionError("never finished the turn")


@pytest.mark.parametrize("algorithm", ["alg1", "alg2"])
def test_back_at_a_stored_hit_point_turn_180_degrees(algorithm: str) -> None:
    bot, ticks = _turning_around(algorithm, yaw0=-1.0)
    assert ticks == math.floor(3.04 / 0.0859) + 1  # until the heading changed by more than 3.04 rad
    assert bot.mem[c.REVERSED] == 1
    bot.tick(prox=following("right"))  # already reversed: no second turn on the same obstacle
    assert bot.name == "WALL_FOLLOWING"


def test_the_180_degree_turn_compares_raw_headings_unless_wrapped() -> None:
    _, raw = _turning_around("alg1", yaw0=3.0)  # crossing +-pi: the raw difference jumps past 3.04
    _, wrapped = _turning_around("alg1", yaw0=3.0, variants=("wrapped-turn",))
    assert raw == 2 and wrapped == math.floor(3.04 / 0.0859) + 1


@pytest.mark.parametrize(("p_fn", "p_fp", "reversed_"), [(1.0, 0.0, False), (0.0, 1.0, True)])
def test_false_negatives_and_positives(p_fn: float, p_fp: float, reversed_: bool) -> None:
    noise = noise_row("fn", p_fn) + noise_row("fp", p_fp)
    bot = facing_goal("alg2", noise=noise)
    bot.tick(prox=wall_ahead(0.45))
    if p_fn:  # a true match, missed
        bot.state.hit_points[0, 0] = (bot.mem[c.H_X], bot.mem[c.H_Y])
        bot.mem[c.N_HIT_POINTS] = 1
        bot.mem[c.STATE] = c.FORWARD
        bot.tick(prox=wall_ahead(0.45))
    assert (bot.mem[c.DIRECTION] == -1) == reversed_  # p_FP = 1: any hit is "recognised"


def test_ibug2_in_the_zoo_is_ibug_policy() -> None:
    from ibug_controller.ibug import IBugPolicy
    from test_ibug_state_machine import Obs, ibug_sensors

    reference = IBugPolicy(ibug_sensors())
    ref_state = reference.reset(1)
    bot = Bot("ibug2")
    rng = np.random.default_rng(3)
    for _ in range(300):
        prox = np.where(rng.random(24) < 0.5, rng.uniform(0.1, 1.9, 24), 0.0)
        yaw, range_cm = rng.uniform(-math.pi, math.pi), rng.uniform(100, 1500)
        twist = bot.tick(prox=prox, yaw=yaw, range_cm=range_cm)
        obs = Obs(
            prox[None],
            np.array([range_cm]),
            np.array([GOAL_BEARING0 - yaw]),
            np.zeros(1),
            np.zeros(1),
            np.array([yaw]),
            np.zeros(1, bool),
            np.zeros(1, bool),
        )
        ref_state, _ = reference.act(ref_state, obs)
        assert twist == tuple(reference.last_twist[0])
    assert np.array_equal(bot.state.memory[0, : ref_state.memory.shape[1]], ref_state.memory[0])
