"""The batched engine held against the pymunk (Chipmunk) reference: rays, free-space motion, contact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M, DT_S, MAX_WHEEL_CM_S
from footbot_sim.engine import Engine, EpisodeParams
from footbot_sim.environment import Environment, load_environment
from footbot_sim.pymunk_engine import PymunkEngine, merged_boxes
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from footbot_sim.world import WorldBatch

R = BODY_RADIUS_M
# Chipmunk lets one substep's advance (full speed: 0.03435 m / 20) overlap until its bias removes it.
PYMUNK_PENETRATION_TOL_M = 2e-3


def both(worlds: WorldBatch, sensors, params: EpisodeParams) -> tuple[Engine, PymunkEngine]:
    return Engine(worlds, sensors, params), PymunkEngine(worlds, sensors, params)


def arena(extra_walls: tuple = ()) -> WorldBatch:
    """Walled 8 m square, origin (−4, −4), inner faces at ±3.7 (0.2 m squares)."""
    pixels = np.zeros((81, 81), dtype=np.uint8)
    pixels[:3] = pixels[-3:] = 1
    pixels[:, :3] = pixels[:, -3:] = 1
    for r, c in extra_walls:
        pixels[r, c] = 1
    env = Environment(pixels=pixels, resolution_m=0.1, origin_m=(-4.0, -4.0), wall_box_px=2,
                      start=(0.0, 0.0, 0.0), goal=(3.5, 3.5), name="arena")  # fmt: skip
    return WorldBatch.from_environments([env])


def drive(engine, start: np.ndarray, commands: np.ndarray):
    state, obs = engine.reset(np.zeros(len(start), dtype=np.int32), start)
    poses = []
    for command in commands:
        state, obs = engine.step(state, command)
        poses.append(np.column_stack([state.x, state.y, state.yaw]))
    return state, obs, np.stack(poses)


def test_merged_boxes_cover_exactly_the_solid_cells() -> None:
    rng = np.random.default_rng(5)
    solid = rng.random((30, 25)) < 0.3
    solid[10, :] = True
    covered = np.zeros(solid.shape, dtype=int)
    boxes = merged_boxes(solid)
    for i0, j0, i1, j1 in boxes:
        covered[i0:i1, j0:j1] += 1
    np.testing.assert_array_equal(covered, solid.astype(int))  # every cell once, nothing else
    assert len(boxes) < solid.sum()


@pytest.mark.parametrize("sensors", [EVOLVED_12, IBUG_24], ids=["EVOLVED_12", "IBUG_24"])
def test_proximity_matches_pymunk_segment_queries(kim209_dir, sensors) -> None:
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in (1, 2, 3)]
    worlds = WorldBatch.from_environments(envs)
    rng = np.random.default_rng(2024)
    poses, world_index = [], []
    for world in range(worlds.n):
        x, y = rng.uniform(-6.9, 6.9, 2000), rng.uniform(-6.9, 6.9, 2000)
        free = worlds.wall_distance(world, x, y) > R + 1e-4
        if sensors is EVOLVED_12:  # keep poses near walls so that most short rays see something
            free &= worlds.wall_distance(world, x, y) < R + 0.08
        x, y = x[free][:300], y[free][:300]
        poses.append(np.column_stack([x, y, rng.uniform(-math.pi, math.pi, x.size)]))
        world_index.append(np.full(x.size, world, dtype=np.int32))
    start, index = np.concatenate(poses), np.concatenate(world_index)
    batched, reference = both(worlds, sensors, EpisodeParams())
    _, obs = batched.reset(index, start)
    _, ref = reference.reset(index, start)
    hits = ref.proximity > 0
    assert hits.mean() > 0.2  # the comparison is about hits, not only empty readings
    np.testing.assert_array_equal(obs.proximity > 0, hits)
    np.testing.assert_allclose(obs.proximity, ref.proximity, rtol=0, atol=1e-9)
    np.testing.assert_allclose(obs.range_cm, ref.range_cm, rtol=0, atol=1e-9)
    np.testing.assert_allclose(obs.bearing, ref.bearing, rtol=0, atol=1e-12)


def test_free_space_trajectories_match_pymunk() -> None:
    # 20 m of open floor (outside the grid is solid): nothing is reachable in 200 ticks.
    open_floor = Environment(pixels=np.zeros((200, 200), dtype=np.uint8), resolution_m=0.1,
                             origin_m=(-10.0, -10.0), wall_box_px=1, start=(0.0, 0.0, 0.0),
                             goal=(9.0, 9.0), name="open")  # fmt: skip
    worlds = WorldBatch.from_environments([open_floor])
    rng = np.random.default_rng(99)
    n, ticks = 16, 200
    start = np.column_stack([rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)])
    commands = rng.uniform(-45.0, 45.0, size=(ticks, n, 2))  # beyond the clamp too
    commands[rng.random((ticks, n, 2)) < 0.02] = np.nan  # read as 0 by both
    for params in (
        EpisodeParams(time_limit_ticks=10**6),
        EpisodeParams(time_limit_ticks=10**6, max_wheel_cm_s=None),
    ):
        batched, reference = both(worlds, EVOLVED_12, params)
        state, obs, poses = drive(batched, start, commands)
        ref_state, ref_obs, ref_poses = drive(reference, start, commands)
        np.testing.assert_allclose(poses[..., :2], ref_poses[..., :2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.cos(poses[..., 2] - ref_poses[..., 2]), 1.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(state.path_length, ref_state.path_length, rtol=0, atol=1e-9)
        assert not state.collided.any() and not ref_state.collided.any()
        assert np.ptp(poses[..., 0]) > 1.0  # the robots did travel


def test_driving_into_a_wall_stops_both_and_sets_the_crash_flag() -> None:
    worlds = arena()
    params = EpisodeParams(time_limit_ticks=10**6)
    start = np.array([[3.0, 0.0, 0.0], [0.0, -3.0, -math.pi / 2], [-3.0, 1.0, math.pi]])
    commands = np.full((40, 3, 2), MAX_WHEEL_CM_S)
    finals = []
    for engine in both(worlds, EVOLVED_12, params):
        state, _, poses = drive(engine, start, commands)
        depth = R - np.stack([worlds.wall_distance(0, p[:, 0], p[:, 1]) for p in poses])
        tolerance = 1e-12 if isinstance(engine, Engine) else PYMUNK_PENETRATION_TOL_M
        assert depth.max() <= tolerance
        assert state.collided.all()
        finals.append(np.column_stack([state.x, state.y]))
    expected = np.array([[3.7 - R, 0.0], [0.0, -3.7 + R], [-3.7 + R, 1.0]])
    np.testing.assert_allclose(finals[0], expected, atol=1e-12)
    np.testing.assert_allclose(finals[1], expected, atol=1e-5)  # pymunk's bias settles to ~µm


def test_diagonal_contact_slides_along_the_wall_in_both() -> None:
    worlds = arena()
    params = EpisodeParams(time_limit_ticks=10**6)
    heading = math.radians(30)
    start = np.array([[3.4, -2.0, heading], [-2.0, 3.3, math.radians(120)]])
    commands = np.full((60, 2, 2), MAX_WHEEL_CM_S)
    (state, _, poses), (ref, _, ref_poses) = (
        drive(e, start, commands) for e in both(worlds, EVOLVED_12, params)
    )
    step_m = MAX_WHEEL_CM_S / 100 * DT_S
    # Frictionless in both: along the wall each robot keeps the tangential part of its motion.
    assert state.y[0] - (-2.0) == pytest.approx(60 * step_m * math.sin(heading), abs=1e-9)
    assert state.x[1] - (-2.0) == pytest.approx(60 * step_m * math.cos(math.radians(120)), abs=1e-9)
    np.testing.assert_allclose(poses[..., :2], ref_poses[..., :2], atol=PYMUNK_PENETRATION_TOL_M)
    assert state.collided.all() and ref.collided.all()


def test_no_tunnelling_through_a_02m_wall_in_either_engine() -> None:
    worlds = arena(extra_walls=tuple((50, c) for c in range(3, 78)))  # X in [0.9, 1.1]
    start = np.column_stack([np.full(5, 0.4), np.linspace(-2, 2, 5), np.linspace(-0.8, 0.8, 5)])
    for speed, params in (
        (MAX_WHEEL_CM_S, EpisodeParams()),
        (3 * MAX_WHEEL_CM_S, EpisodeParams(max_wheel_cm_s=None)),
    ):
        commands = np.full((50, 5, 2), speed)
        for engine in both(worlds, EVOLVED_12, params):
            state, _, poses = drive(engine, start, commands)
            # At 3x speed a pymunk substep overlaps 5 mm; crossing would put the centre beyond 1.1 + R.
            assert poses[..., 0].max() < 0.9 - R + 3 * PYMUNK_PENETRATION_TOL_M
            assert state.collided.all()


def test_termination_agrees_with_the_batched_engine() -> None:
    worlds = arena()
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=90)
    start = np.array([[1.0, 1.0, math.pi / 4], [0.0, 0.0, 0.0]])
    commands = np.tile(np.array([[MAX_WHEEL_CM_S, MAX_WHEEL_CM_S], [-4.0, 4.0]]), (100, 1, 1))
    (state, _, poses), (ref, _, ref_poses) = (
        drive(e, start, commands) for e in both(worlds, EVOLVED_12, params)
    )
    assert state.success.tolist() == ref.success.tolist() == [True, False]
    assert (
        state.steps.tolist()
        == ref.steps.tolist()
        == [int(math.floor((2.5 * math.sqrt(2) - 1) / 0.03435)) + 1, 90]
    )
    np.testing.assert_allclose(poses, ref_poses, atol=1e-9)  # frozen alike after done


def test_pymunk_engine_rejects_bad_commands() -> None:
    engine = PymunkEngine(arena(), EVOLVED_12)
    state, _ = engine.reset(np.zeros(2, dtype=np.int32))
    with pytest.raises(ValueError, match="wheel_cm_s"):
        engine.step(state, np.zeros((2, 3)))
    state, _ = engine.step(state, np.array([[np.nan, np.inf], [0.0, 0.0]]))
    assert state.x.tolist() == [0.0, 0.0] and np.isfinite(state.yaw).all()
