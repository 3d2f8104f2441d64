"""The ARGoS dynamics2d model of the batched engine (argos-dynamics-facts §2-§3): drive, lag, friction."""

from __future__ import annotations

import math

import numpy as np
import pytest
from arena_worlds import arena
from footbot_sim.constants import BODY_RADIUS_M, MAX_WHEEL_CM_S
from footbot_sim.engine import Engine, EpisodeParams
from footbot_sim.environment import Environment
from footbot_sim.sensors import RANGE_ONLY
from footbot_sim.world import WorldBatch

R = BODY_RADIUS_M
# The facts' float constants, written independently of footbot_sim.constants.
CM = float(np.float32(0.01))
WHEEL_BASE = float(np.float32(0.14))
H = 0.01
CAP = 15.0 * H / (float(np.float32(1.6)) + 0.08)  # 0.0892857 m/s per substep
V_FULL = MAX_WHEEL_CM_S * CM
MU = 0.07
NO_END = EpisodeParams(success_radius_m=0.0, time_limit_ticks=10**6)


def open_floor() -> WorldBatch:
    env = Environment(
        pixels=np.zeros((200, 200), dtype=np.uint8),
        resolution_m=0.1,
        origin_m=(-10.0, -10.0),
        wall_box_px=1,
        start=(0.0, 0.0, 0.0),
        goal=(9.0, 9.0),
        name="open",
    )
    return WorldBatch.from_environments([env])


def closed_form_tick(pose: list[float], left: float, right: float) -> list[float]:
    """The facts' closed form in free space: [x, y, yaw, vx, vy, ω] after one tick of (left, right) cm/s."""
    x, y, yaw, vx, vy, omega = pose
    left = 0.0 if not math.isfinite(left) else left
    right = 0.0 if not math.isfinite(right) else right
    v = (left * CM + right * CM) * 0.5
    target = (v * math.cos(yaw), v * math.sin(yaw), (right * CM - left * CM) / WHEEL_BASE)
    for _ in range(10):
        x, y, yaw = x + vx * H, y + vy * H, yaw + omega * H
        dvx, dvy = target[0] - vx, target[1] - vy
        length = math.hypot(dvx, dvy)
        if length > CAP:
            dvx, dvy = dvx * CAP / length, dvy * CAP / length
        vx, vy, omega = vx + dvx, vy + dvy, target[2]
    return [x, y, yaw, vx, vy, omega]


def drive(engine: Engine, start: np.ndarray, commands: np.ndarray):
    state, _ = engine.reset(np.zeros(len(start), dtype=np.int32), start)
    states = []
    for command in commands:
        state, _ = engine.step(state, command)
        states.append(state)
    return states


def test_free_space_motion_is_the_closed_form_of_the_facts() -> None:
    rng = np.random.default_rng(3)
    n, ticks = 6, 300
    start = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-3, 3, n)])
    commands = np.repeat(rng.uniform(-MAX_WHEEL_CM_S, MAX_WHEEL_CM_S, (ticks // 3, n, 2)), 3, axis=0)
    commands[rng.random((ticks, n)) < 0.1] = 0.0  # "rest" commands
    commands[rng.random((ticks, n, 2)) < 0.02] = np.nan
    states = drive(Engine(open_floor(), RANGE_ONLY, NO_END), start, commands)
    for k in range(n):
        pose = [*start[k], 0.0, 0.0, 0.0]
        for tick in range(ticks):
            pose = closed_form_tick(pose, *commands[tick, k])
            s = states[tick]
            assert (s.x[k], s.y[k], s.vx[k], s.vy[k], s.omega[k]) == pytest.approx(
                (pose[0], pose[1], pose[3], pose[4], pose[5]), abs=1e-12
            )
            assert math.cos(s.yaw[k] - pose[2]) == pytest.approx(1.0, abs=1e-12)


def test_from_rest_the_drive_lags_its_commands() -> None:
    engine = Engine(open_floor(), RANGE_ONLY, NO_END)
    start = np.zeros((2, 3))
    ahead, spin = np.array([MAX_WHEEL_CM_S] * 2), np.array([-MAX_WHEEL_CM_S, MAX_WHEEL_CM_S])
    first, second = drive(engine, start, np.array([[ahead, spin]] * 2))
    # Three capped substeps to full speed (the first moves with the old velocity, 0): ≈ 76 % of the move.
    assert first.x[0] == pytest.approx(H * (6 * CAP + 6 * V_FULL), abs=1e-15)
    assert first.vx[0] == pytest.approx(V_FULL, abs=1e-15)
    assert second.x[0] - first.x[0] == pytest.approx(10 * H * V_FULL, abs=1e-15)
    # ω is reached after one substep: 90 % of the kinematic turn in the first tick, then all of it.
    omega = 2 * V_FULL / WHEEL_BASE
    assert first.yaw[1] == pytest.approx(9 * H * omega, abs=1e-15)
    assert second.yaw[1] - first.yaw[1] == pytest.approx(10 * H * omega, abs=1e-15)
    assert first.x[1] == 0.0 and first.y[1] == 0.0


def test_velocity_changes_by_at_most_the_joint_limit_and_zero_wheels_mean_rest() -> None:
    engine = Engine(open_floor(), RANGE_ONLY, NO_END)
    states = drive(
        engine,
        np.zeros((1, 3)),
        np.array([[[MAX_WHEEL_CM_S] * 2]] * 3 + [[[-MAX_WHEEL_CM_S] * 2]] + [[[0.0, 0.0]]] * 2),
    )
    cruising, reversed_, stopping, stopped = states[2], states[3], states[4], states[5]
    # Full forward to full reverse: 2·v = 0.687 m/s of change takes 8 substeps of 0.0893 m/s.
    speeds = [V_FULL - CAP * k for k in range(8)]
    assert reversed_.x[0] - cruising.x[0] == pytest.approx(H * (sum(speeds) - 2 * V_FULL), abs=1e-14)
    assert reversed_.vx[0] == pytest.approx(-V_FULL, abs=1e-15)
    # Both wheels at 0: the target is rest, reached within the tick (the first substep still moves).
    assert stopping.vx[0] == 0.0 and stopping.x[0] < reversed_.x[0]
    assert stopped.x[0] == stopping.x[0]


@pytest.mark.parametrize("degrees", [10, 20, 30, 45, 60, 80])
def test_pushing_into_a_wall_slides_at_v_times_sin_minus_mu_cos(degrees: int) -> None:
    theta = math.radians(degrees)
    engine = Engine(arena(), RANGE_ONLY, NO_END)
    # Facing the +X face (3.7) at θ from its inward normal, from 0.05 m away; 100 ticks of full speed.
    start = np.array([[3.7 - R - 0.05, -3.0, theta]])
    states = drive(engine, start, np.array([[[MAX_WHEEL_CM_S] * 2]] * 100))
    final = states[-1]
    assert final.collided[0] and final.vx[0] == 0.0
    assert final.vy[0] == pytest.approx(V_FULL * (math.sin(theta) - MU * math.cos(theta)), abs=1e-12)
    # A flat wall of many squares: no seam kicks the robot, the speed is steady from tick to tick.
    assert states[-30].vy[0] == final.vy[0]
    assert 0.0 < final.x[0] - (3.7 - R) <= V_FULL * H
    assert final.yaw[0] == pytest.approx(theta, abs=1e-15)  # contact never turns the robot


@pytest.mark.parametrize("degrees", [1.0, 3.5])
def test_below_four_degrees_the_robot_sticks(degrees: float) -> None:
    engine = Engine(arena(), RANGE_ONLY, NO_END)
    start = np.array([[3.7 - R - 0.05, 0.0, math.radians(degrees)]])
    states = drive(engine, start, np.array([[[MAX_WHEEL_CM_S] * 2]] * 60))
    assert states[-1].vx[0] == states[-1].vy[0] == 0.0
    assert (states[-1].x[0], states[-1].y[0]) == (states[-20].x[0], states[-20].y[0])


def test_turning_against_a_wall_turns_as_in_free_space() -> None:
    # The heading is the wheels' business: pressing into a wall while turning changes nothing of it.
    commands = np.array([[[MAX_WHEEL_CM_S, 0.8 * MAX_WHEEL_CM_S]]] * 80)
    start = np.array([[3.7 - R - 0.02, 0.0, 0.3]])
    pressed = drive(Engine(arena(), RANGE_ONLY, NO_END), start, commands)
    free = drive(Engine(open_floor(), RANGE_ONLY, NO_END), start, commands)
    assert pressed[-1].collided[0] and not free[-1].collided[0]
    np.testing.assert_array_equal([s.yaw[0] for s in pressed], [s.yaw[0] for s in free])


def test_rounding_a_convex_corner_meets_one_corner() -> None:
    # A 0.2 m wall X in [-0.1, 0.1], Y up to 2.0: sliding along its -X face at 45°, the robot rounds its end.
    worlds = arena(extra_walls=tuple((40, c) for c in range(20, 60)))
    states = drive(
        Engine(worlds, RANGE_ONLY, NO_END),
        np.array([[-0.5, 1.0, math.pi / 4]]),
        np.array([[[MAX_WHEEL_CM_S] * 2]] * 80),
    )
    ys = np.array([s.y[0] for s in states])
    xs = np.array([s.x[0] for s in states])
    sliding = (xs > -0.1 - R) & (ys < 2.0)
    # Along the face: the slide law, the overlap kept; past the end: free again, heading 45° unchanged.
    assert sliding.sum() > 20
    slide_m = H * 10 * V_FULL * (math.sin(math.pi / 4) - MU * math.cos(math.pi / 4))
    np.testing.assert_allclose(np.diff(ys[sliding])[1:], slide_m, atol=1e-12)
    assert xs[-1] > 0.5 and states[-1].vx[0] == pytest.approx(states[-1].vy[0], abs=1e-12)
