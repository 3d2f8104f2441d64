"""The batched engine: kinematics, clamping, robustness, contact, termination, determinism."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M, DT_S, MAX_WHEEL_CM_S, WHEEL_BASE_M
from footbot_sim.engine import PARALLEL_MIN_ROBOTS, Engine, EpisodeParams
from footbot_sim.environment import Environment
from footbot_sim.sensors import EVOLVED_12, RANGE_ONLY
from footbot_sim.world import WorldBatch
from neatnav.cli import main as neatnav

R = BODY_RADIUS_M


def arena(extra_walls: tuple = (), size_px: int = 81) -> WorldBatch:
    """A walled 8 m square (3 px border, 0.2 m squares), origin (−4, −4): inner faces at ±3.7."""
    pixels = np.zeros((size_px, size_px), dtype=np.uint8)
    pixels[:3] = pixels[-3:] = 1
    pixels[:, :3] = pixels[:, -3:] = 1
    for r, c in extra_walls:
        pixels[r, c] = 1
    env = Environment(pixels=pixels, resolution_m=0.1, origin_m=(-4.0, -4.0), wall_box_px=2,
                      start=(0.0, 0.0, 0.0), goal=(3.0, 3.0), name="arena")  # fmt: skip
    return WorldBatch.from_environments([env])


def run(engine: Engine, start: np.ndarray, wheels: np.ndarray, ticks: int):
    state, obs = engine.reset(np.zeros(len(start), dtype=np.int32), start)
    for _ in range(ticks):
        state, obs = engine.step(state, wheels)
    return state, obs


def test_free_space_kinematics_are_chipmunk_euler() -> None:
    engine = Engine(arena(), RANGE_ONLY, EpisodeParams(time_limit_ticks=10**6))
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


def test_wheels_are_clamped_unless_the_clamp_is_none() -> None:
    start = np.array([[0.0, 0.0, 0.0]])
    fast = np.array([[100.0, 100.0]])
    clamped, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams()), start, fast, 1)
    assert clamped.x[0] == pytest.approx(MAX_WHEEL_CM_S / 100 * DT_S, abs=1e-15)
    free, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams(max_wheel_cm_s=None)), start, fast, 1)
    assert free.x[0] == pytest.approx(0.1, abs=1e-15)
    # Clamping is per wheel: (−100, 100) turns in place at the clamped rate.
    spin, _ = run(Engine(arena(), RANGE_ONLY, EpisodeParams()), start, np.array([[-100.0, 100.0]]), 1)
    assert spin.x[0] == 0.0 and spin.yaw[0] == pytest.approx(2 * MAX_WHEEL_CM_S / 100 / WHEEL_BASE_M * DT_S)


def test_non_finite_commands_read_as_zero() -> None:
    engine = Engine(arena(), EVOLVED_12)
    start = np.array([[0.0, 0.0, 0.0]] * 4)
    wheels = np.array([[np.nan, np.nan], [np.inf, -np.inf], [np.nan, 20.0], [20.0, 20.0]])
    state, obs = run(engine, start, wheels, 3)
    assert (
        np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.yaw)) and np.all(np.isfinite(obs.proximity))
    )
    assert state.x[0] == state.x[1] == 0.0 and state.yaw[0] == state.yaw[1] == 0.0
    # (NaN, 20) drives as (0, 20): a left turn of the same arc as the reference robot.
    assert state.yaw[2] == pytest.approx(3 * 20.0 / (100 * WHEEL_BASE_M) * DT_S)
    assert state.path_length[3] == pytest.approx(3 * 0.02, abs=1e-12)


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
    for name in ("x", "y", "yaw", "steps", "path_length"):
        np.testing.assert_array_equal(getattr(state, name), getattr(before, name))
    assert after.steps.tolist() == [1, 1] and after.x[0] > state.x[0]


def test_driving_into_a_wall_stops_at_the_surface_and_sets_the_crash_flag() -> None:
    engine = Engine(arena(), EVOLVED_12, EpisodeParams(time_limit_ticks=10**6, max_wheel_cm_s=None))
    start = np.array([[3.0, 0.0, 0.0], [3.0, 1.03, 0.0], [0.0, -3.0, -math.pi / 2]])
    # Full speed, and 10x full speed (unclamped) which must not tunnel either.
    wheels = np.array([[MAX_WHEEL_CM_S] * 2, [10 * MAX_WHEEL_CM_S] * 2, [MAX_WHEEL_CM_S] * 2])
    state, obs = run(engine, start, wheels, 40)
    np.testing.assert_allclose(state.x[:2], 3.7 - R, atol=1e-12)
    np.testing.assert_allclose(state.y[:2], [0.0, 1.03], atol=1e-12)  # no sideways drift
    assert state.y[2] == pytest.approx(-3.7 + R, abs=1e-12)
    assert state.collided.all()
    # Ray i starts on the body surface, R·(1 − cos a_i) short of the face it looks at.
    for i in (0, 1, 11):
        angle = math.pi / 24 + i * math.pi / 6
        assert obs.proximity[0, i] == pytest.approx(R * (1 - math.cos(angle)) / math.cos(angle), abs=1e-12)


def test_no_tunnelling_through_a_thin_wall_at_full_speed() -> None:
    # A one-pixel line (a 0.2 m wall: X in [0.9, 1.1]) across the arena.
    worlds = arena(extra_walls=tuple((50, c) for c in range(3, 78)))
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(time_limit_ticks=10**6, max_wheel_cm_s=None))
    yaws = np.linspace(-1.2, 1.2, 9)
    start = np.column_stack([np.full(9, 0.5), np.linspace(-2, 2, 9), yaws])
    for speed in (MAX_WHEEL_CM_S, 500.0):
        state, _ = run(engine, start, np.full((9, 2), speed), 60)
        assert np.all(state.x < 0.9 - R + 1e-12) and state.collided.all()


def test_diagonal_contact_slides_along_the_wall() -> None:
    engine = Engine(arena(), EVOLVED_12, EpisodeParams(time_limit_ticks=10**6))
    heading = math.radians(30)
    start = np.array([[3.4, -2.0, heading]])
    state, _ = run(engine, start, np.array([[MAX_WHEEL_CM_S] * 2]), 40)
    step_m = MAX_WHEEL_CM_S / 100 * DT_S
    # Frictionless projection: against the face the robot keeps the tangential part of each step.
    ticks_to_wall = (3.7 - R - 3.4) / (step_m * math.cos(heading))
    assert state.x[0] == pytest.approx(3.7 - R, abs=1e-12)
    expected_y = -2.0 + step_m * math.sin(heading) * 40
    assert state.y[0] == pytest.approx(expected_y, abs=1e-9)
    assert ticks_to_wall < 40 and state.collided[0]
    assert state.path_length[0] < 40 * step_m


def test_inner_corner_holds_the_robot_without_penetration() -> None:
    worlds = arena()
    engine = Engine(worlds, EVOLVED_12, EpisodeParams(success_radius_m=0.0, time_limit_ticks=10**6))
    start = np.array([[3.0, 3.0, math.pi / 4], [3.2, 2.0, math.pi / 3]])
    state, _ = run(engine, start, np.array([[MAX_WHEEL_CM_S] * 2] * 2), 80)
    np.testing.assert_allclose(state.x, 3.7 - R, atol=1e-12)
    np.testing.assert_allclose(state.y, 3.7 - R, atol=1e-12)
    assert np.all(worlds.wall_distance(0, state.x, state.y) >= R - 1e-12)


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
    # 0.7 m to cover at 0.03435 m/tick: done at the first tick inside, distance < 0.5.
    expected_steps = math.floor(0.7 / (MAX_WHEEL_CM_S / 1000)) + 1
    assert state.success.tolist() == [True, False] and state.done.all()
    assert state.steps.tolist() == [expected_steps, 30]
    distance = math.hypot(3.0 - state.x[0], 3.0 - state.y[0])
    assert distance < 0.5 <= distance + MAX_WHEEL_CM_S / 1000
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
    argv = ["bench", "sim", "--envs", str(kim209_dir), "--robots", "6", "--ticks", "3", "--repeats", "1",
            "--pymunk-robots", "2", "--pymunk-ticks", "2"]  # fmt: skip
    assert neatnav(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["robots"] == 6 and report["environments"] == 209
    assert report["ratio"] == pytest.approx(
        report["robot_steps_per_s"] / report["pymunk_loop_steps_per_s"], rel=0.01
    )
    assert neatnav(["bench", "sim", "--robots", "0"]) == 2
    assert "--robots must be >= 1" in capsys.readouterr().err
