"""The batched engine: clamping, robustness, state, contact, termination, threads, determinism.

The ARGoS drive and contact law themselves are in test_argos_dynamics.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from arena_worlds import arena
from footbot_sim.constants import (
    ARGOS_CM_TO_M,
    ARGOS_MAX_DV_M_S,
    BODY_RADIUS_M,
    DT_S,
    MAX_WHEEL_CM_S,
    WHEEL_BASE_M,
)
from footbot_sim.engine import PARALLEL_MIN_ROBOTS, STATE_ARRAYS, Engine, EpisodeParams
from footbot_sim.sensors import EVOLVED_12, RANGE_ONLY
from neatnav.cli import main as neatnav

R = BODY_RADIUS_M


def run(engine: Engine, start: np.ndarray, wheels: np.ndarray, ticks: int):
    state, obs = engine.reset(np.zeros(len(start), dtype=np.int32), start)
    for _ in range(ticks):
        state, obs = engine.step(state, wheels)
    return state, obs


def full_speed_tick_m(speed_cm_s: float = MAX_WHEEL_CM_S) -> float:
    """Metres per tick at a steady forward speed under the ARGoS drive (0.01f cm -> m)."""
    return speed_cm_s * ARGOS_CM_TO_M * DT_S


def test_free_space_kinematic_option_is_chipmunk_euler() -> None:
    params = EpisodeParams(time_limit_ticks=10**6, physics="kinematic")
    engine = Engine(arena(), RANGE_ONLY, params)
    start = np.array([[-1.0, -1.0, 0.3], [0.0, 0.0, 1.0], [0.5, -0.5, -2.0]])
    wheels = np.array([[20.0, 20.0], [-10.0, 10.0], [15.0, 25.0]])
    state, _ = run(engine, start, wheels, 10)
    # Reference: v·(cos ψ, sin ψ)·dt with the heading at the start of each tick, then ψ += ω·dt.
    for k in range(3):
        x, y, yaw = start[k]
        speed = wheels[k].sum() / 200.0
        omega = (wheels[k, 1] - wheels[k, 0]) / (100.0 * WHEEL_BASE_M)
        length = 0.0
        for _ in range(10):
            x, y = x + speed * math.cos(yaw) * DT_S, y + speed * math.sin(yaw) * DT_S
            yaw += omega * DT_S
            length += abs(speed) * DT_S
        assert state.x[k] == pytest.approx(x, abs=1e-12)
        assert state.y[k] == pytest.approx(y, abs=1e-12)
        assert math.cos(state.yaw[k] - yaw) == pytest.approx(1.0, abs=1e-12)
        assert state.path_length[k] == pytest.approx(length, abs=1e-12)
    assert np.all((state.yaw >= -math.pi) & (state.yaw < math.pi))
    assert state.steps.tolist() == [10, 10, 10] and not state.collided.any()
    with pytest.raises(ValueError, match="physics"):
        EpisodeParams(physics="ode")


def test_wheels_are_clamped_unless_the_clamp_is_none() -> None:
    start = np.array([[0.0, 0.0, 0.0]])
    fast = np.array([[100.0, 100.0]])
    clamped, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams()), start, fast, 30)
    assert clamped.vx[0] == pytest.approx(MAX_WHEEL_CM_S * ARGOS_CM_TO_M, abs=1e-15)
    free, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams(max_wheel_cm_s=None)), start, fast, 30)
    assert free.vx[0] == pytest.approx(100.0 * ARGOS_CM_TO_M, abs=1e-15)
    # Clamping is per wheel: (−100, 100) turns in place at the clamped rate.
    spin, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams()), start, np.array([[-100.0, 100.0]]), 1)
    assert spin.x[0] == 0.0 and spin.omega[0] == pytest.approx(2 * MAX_WHEEL_CM_S / 100 / WHEEL_BASE_M)


def test_non_finite_commands_read_as_zero() -> None:
    engine = Engine(arena(), EVOLVED_12)
    start = np.array([[0.0, 0.0, 0.0]] * 4)
    wheels = np.array([[np.nan, np.nan], [np.inf, -np.inf], [np.nan, 20.0], [20.0, 20.0]])
    state, obs = run(engine, start, wheels, 3)
    assert (
        np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.yaw)) and np.all(np.isfinite(obs.proximity))
    )
    assert state.x[0] == state.x[1] == 0.0 and state.yaw[0] == state.yaw[1] == 0.0
    assert state.vx[0] == state.vx[1] == 0.0 and state.omega[0] == state.omega[1] == 0.0
    # (NaN, 20) drives as (0, 20): the same target as a left turn of the reference robot.
    same, _ = run(engine, start[:1], np.array([[0.0, 20.0]]), 3)
    assert (state.x[2], state.y[2], state.yaw[2]) == (same.x[0], same.y[0], same.yaw[0])
    assert state.yaw[2] > 0.0 and state.path_length[3] > 0.0


def test_wrong_command_shape_raises_value_error() -> None:
    engine = Engine(arena(), EVOLVED_12)
    state, _ = engine.reset(np.zeros(3, dtype=np.int32))
    for bad in (np.zeros((3,)), np.zeros((2, 2)), np.zeros((3, 3)), [["a", "b"]] * 3):
        with pytest.raises(ValueError, match="wheel_cm_s"):
            engine.step(state, bad)
    with pytest.raises(ValueError, match="world_index"):
        engine.reset(np.array([0, 1]))
    with pytest.raises(ValueError, match="start"):
        engine.reset(np.zeros(2, dtype=np.int32), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="time_limit_ticks"):
        EpisodeParams(time_limit_ticks=0)


def test_step_returns_a_new_state_and_leaves_the_input_alone() -> None:
    engine = Engine(arena(), EVOLVED_12)
    state, _ = engine.reset(np.zeros(2, dtype=np.int32))
    before = state.copy()
    after, _ = engine.step(state, np.full((2, 2), 30.0))
    for name in STATE_ARRAYS:
        np.testing.assert_array_equal(getattr(state, name), getattr(before, name))
    assert after.steps.tolist() == [1, 1] and after.x[0] > state.x[0] and after.vx[0] > 0.0
    # The velocity is state: the same pose with the velocity of `after` moves on under a zero command.
    coasting = after.copy()
    coasting.x[:], coasting.y[:] = state.x, state.y
    moved, _ = engine.step(coasting, np.zeros((2, 2)))
    assert moved.x[0] > state.x[0] and moved.vx[0] == 0.0


def test_driving_into_a_wall_stops_with_the_overlap_kept_and_sets_the_crash_flag() -> None:
    engine = Engine(arena(), EVOLVED_12, EpisodeParams(time_limit_ticks=10**6, max_wheel_cm_s=None))
    # Robot 0 starts from rest so that its 85th substep crosses the face by 3 mm (6 substeps' worth of
    # the capped acceleration, then 80 at full speed).
    h = DT_S / 10
    contact_x = 3.7 - R - (6 * ARGOS_MAX_DV_M_S * h + 80 * MAX_WHEEL_CM_S * ARGOS_CM_TO_M * h - 0.003)
    start = np.array([[contact_x, 0.0, 0.0], [3.0, 1.03, 0.0], [0.0, -3.0, -math.pi / 2]])
    # Full speed, and 10x full speed (unclamped) which must not tunnel either.
    wheels = np.array([[MAX_WHEEL_CM_S] * 2, [10 * MAX_WHEEL_CM_S] * 2, [MAX_WHEEL_CM_S] * 2])
    speeds = np.array([MAX_WHEEL_CM_S, 10 * MAX_WHEEL_CM_S, MAX_WHEEL_CM_S]) * ARGOS_CM_TO_M
    state, _ = run(engine, start, wheels, 30)
    later, obs = run(engine, start, wheels, 40)
    # No push-out: the substep that hit leaves an overlap of at most one substep's advance, then the robot
    # only stops approaching (the same pose 10 ticks later).
    overlap = np.array([state.x[0], state.x[1], -state.y[2]]) - (3.7 - R)
    assert np.all(overlap > 0.0) and np.all(overlap <= speeds * DT_S / 10)
    np.testing.assert_array_equal(later.x, state.x)
    np.testing.assert_array_equal(later.y, state.y)
    assert later.y[0] == 0.0 and later.y[1] == 1.03  # head-on: no sideways drift
    assert later.collided.all() and np.all(later.vx[:2] == 0.0)
    # Ray 0 (7.5°) starts inside the first wall square and reads the face of the one behind it (3.8), box by
    # box; ray 11 (−22.5°) starts outside and reads the wall's face (3.7).
    for i, face in ((0, 3.8), (11, 3.7)):
        angle = math.pi / 24 + i * math.pi / 6
        ray_start = later.x[0] + R * math.cos(angle)
        assert face - 0.1 < ray_start < face
        assert obs.proximity[0, i] == pytest.approx((face - ray_start) / math.cos(angle), abs=1e-12)


def test_no_tunnelling_through_a_thin_wall_at_full_speed() -> None:
    # A one-pixel line (a 0.2 m wall: X in [0.9, 1.1]) across the arena.
    worlds = arena(extra_walls=tuple((50, c) for c in range(3, 78)))
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(time_limit_ticks=10**6, max_wheel_cm_s=None))
    yaws = np.linspace(-1.2, 1.2, 9)
    start = np.column_stack([np.full(9, 0.5), np.linspace(-2, 2, 9), yaws])
    for speed in (MAX_WHEEL_CM_S, 500.0):
        state, _ = run(engine, start, np.full((9, 2), speed), 60)
        assert np.all(state.x < 0.9 - R + speed * ARGOS_CM_TO_M * DT_S / 10) and state.collided.all()


def test_inner_corner_holds_the_robot_without_push_out() -> None:
    worlds = arena()
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(success_radius_m=0.0, time_limit_ticks=10**6))
    start = np.array([[3.0, 3.0, math.pi / 4], [3.2, 2.0, math.pi / 3]])
    state, _ = run(engine, start, np.array([[MAX_WHEEL_CM_S] * 2] * 2), 80)
    later, _ = run(engine, start, np.array([[MAX_WHEEL_CM_S] * 2] * 2), 90)
    step_m = full_speed_tick_m() / 10
    for overlap in (state.x - (3.7 - R), state.y - (3.7 - R)):
        assert np.all((overlap > 0.0) & (overlap <= step_m))
    np.testing.assert_array_equal(later.x, state.x)
    np.testing.assert_array_equal(later.y, state.y)
    np.testing.assert_array_equal(later.yaw, start[:, 2])  # contact never turns the robot


def test_crash_flag_is_sticky_and_contact_free_robots_stay_clean() -> None:
    engine = Engine(arena(), EVOLVED_12, EpisodeParams(time_limit_ticks=10**6))
    state, _ = engine.reset([0, 0], np.array([[3.68 - R, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    state, _ = engine.step(state, np.array([[MAX_WHEEL_CM_S] * 2, [MAX_WHEEL_CM_S] * 2]))
    assert state.collided.tolist() == [True, False]
    for _ in range(20):
        state, _ = engine.step(state, np.array([[-MAX_WHEEL_CM_S] * 2, [0.0, 0.0]]))
    assert state.x[0] < 3.0 and state.collided.tolist() == [True, False]


def test_success_and_time_limit_end_episodes_and_done_robots_freeze() -> None:
    params = EpisodeParams(success_radius_m=0.5, time_limit_ticks=30)
    engine = Engine(arena(), EVOLVED_12, params)
    # Robot 0 heads for the goal (3, 3) from 1.2 m away; robot 1 turns in place until the time limit.
    start = np.array([[3.0 - 1.2 / math.sqrt(2), 3.0 - 1.2 / math.sqrt(2), math.pi / 4], [0.0, 0.0, 0.0]])
    wheels = np.array([[MAX_WHEEL_CM_S] * 2, [-5.0, 5.0]])
    state, _ = engine.reset([0, 0], start)
    history = []
    for _ in range(40):
        state, obs = engine.step(state, wheels)
        history.append((state.x.copy(), state.steps.copy()))
    # 0.7 m to cover: the first tick loses 3 substeps of acceleration (0.00838 m), then 0.03435 m/tick;
    # done at the first tick inside, distance < 0.5.
    lag_m = DT_S / 10 * (6 * MAX_WHEEL_CM_S * ARGOS_CM_TO_M - 6 * ARGOS_MAX_DV_M_S)
    expected_steps = math.floor((0.7 + lag_m) / full_speed_tick_m()) + 1
    assert state.success.tolist() == [True, False] and state.done.all()
    assert state.steps.tolist() == [expected_steps, 30]
    distance = math.hypot(3.0 - state.x[0], 3.0 - state.y[0])
    assert distance < 0.5 <= distance + full_speed_tick_m()
    assert history[-1][0][0] == history[expected_steps - 1][0][0]  # frozen after done
    assert obs.done.all()


def test_parallel_and_serial_kernels_agree_bit_for_bit() -> None:
    worlds = arena(extra_walls=tuple((40, c) for c in range(20, 60)))
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(time_limit_ticks=10**6))
    n = PARALLEL_MIN_ROBOTS + 40
    rng = np.random.default_rng(7)
    start = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)])
    start = start[worlds.wall_distance(0, start[:, 0], start[:, 1]) > R + 0.01]
    assert len(start) >= PARALLEL_MIN_ROBOTS  # the big batch takes the threaded kernel
    commands = rng.uniform(-40, 40, size=(50, len(start), 2))
    big, big_obs = engine.reset(np.zeros(len(start), dtype=np.int32), start)
    small = [engine.reset([0], start[k : k + 1]) for k in range(len(start))]
    for tick in range(50):
        big, big_obs = engine.step(big, commands[tick])
        small = [engine.step(s, commands[tick, k : k + 1]) for k, (s, _) in enumerate(small)]
    for k, (s, o) in enumerate(small):
        assert (s.x[0], s.y[0], s.yaw[0], s.collided[0]) == (big.x[k], big.y[k], big.yaw[k], big.collided[k])
        np.testing.assert_array_equal(o.proximity[0], big_obs.proximity[k])
    assert big.collided.any() and not big.collided.all()


def test_runs_are_deterministic() -> None:
    engine = Engine(arena(), EVOLVED_12)
    rng = np.random.default_rng(11)
    commands = rng.uniform(-40, 40, size=(100, 200, 2))
    finals = []
    for _ in range(2):
        state, obs = engine.reset(np.zeros(200, dtype=np.int32))
        for command in commands:
            state, obs = engine.step(state, command)
        finals.append(np.concatenate([state.x, state.y, state.yaw, obs.proximity.ravel()]))
    np.testing.assert_array_equal(finals[0], finals[1])


def test_bench_sim_prints_one_json_object(kim209_dir, capsys) -> None:
    # Functional smoke test only: speed figures belong to `neatnav bench sim` itself, not to tests.
    argv = [
        "bench",
        "sim",
        "--envs",
        str(kim209_dir),
        "--robots",
        "6",
        "--ticks",
        "3",
        "--repeats",
        "1",
        "--pymunk-robots",
        "2",
        "--pymunk-ticks",
        "2",
    ]
    assert neatnav(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["robots"] == 6 and report["environments"] == 209
    assert report["ratio"] == pytest.approx(
        report["robot_steps_per_s"] / report["pymunk_loop_steps_per_s"], rel=0.01
    )
    assert neatnav(["bench", "sim", "--robots", "0"]) == 2
    assert "--robots must be >= 1" in capsys.readouterr().err
