"""The batched engine held against the pymunk ARGoS replica: free-space motion, rays, contact, outcomes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from arena_worlds import arena
from footbot_sim.constants import BODY_RADIUS_M, MAX_WHEEL_CM_S
from footbot_sim.engine import Engine, EpisodeParams
from footbot_sim.environment import Environment, load_environment
from footbot_sim.episode import run_episodes
from footbot_sim.pymunk_engine import PymunkEngine, boundary_segments
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from footbot_sim.world import WorldBatch
from neatgru_controller.formats import load_genome
from neatgru_controller.policy import GenomePolicy

R = BODY_RADIUS_M
PYMUNK_GOAL = (3.5, 3.5)
NO_END = EpisodeParams(success_radius_m=0.0, time_limit_ticks=10**6)


def both(worlds: WorldBatch, sensors, params: EpisodeParams) -> tuple[Engine, PymunkEngine]:
    return Engine(worlds, sensors, params), PymunkEngine(worlds, sensors, params)


def drive(engine, start: np.ndarray, commands: np.ndarray, world_index=None):
    index = np.zeros(len(start), dtype=np.int32) if world_index is None else world_index
    state, obs = engine.reset(index, start)
    poses = []
    for command in commands:
        state, obs = engine.step(state, command)
        poses.append(np.column_stack([state.x, state.y, state.yaw]))
    return state, obs, np.stack(poses)


def test_boundary_segments_trace_the_union_of_the_cells_once() -> None:
    rng = np.random.default_rng(5)
    solid = rng.random((30, 25)) < 0.3
    solid[10, :] = True
    segments = boundary_segments(solid, (0.0, 0.0), 1.0)
    # Every exposed cell face (outside the grid counts as solid) exactly once, straight runs merged.
    padded = np.ones((32, 27), dtype=bool)
    padded[1:-1, 1:-1] = solid
    faces = int((padded[1:, 1:-1] != padded[:-1, 1:-1]).sum() + (padded[1:-1, 1:] != padded[1:-1, :-1]).sum())
    assert sum(math.dist(a, b) for a, b, _, _ in segments) == pytest.approx(faces)
    assert len(segments) < faces
    for a, b, *_neighbours in segments:
        assert (a[0] == b[0]) != (a[1] == b[1])  # axis-aligned, not a point


def test_free_space_trajectories_match_over_3000_ticks() -> None:
    # 20 m of open floor (outside the grid is solid): the robots stay well inside it.
    open_floor = Environment(
        pixels=np.zeros((200, 200), dtype=np.uint8),
        resolution_m=0.1,
        origin_m=(-10.0, -10.0),
        wall_box_px=1,
        start=(0.0, 0.0, 0.0),
        goal=(9.0, 9.0),
        name="open",
    )
    worlds = WorldBatch.from_environments([open_floor])
    rng = np.random.default_rng(99)
    n, ticks = 6, 3000
    start = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-3, 3, n)])
    # Random commands held 1-10 ticks, beyond the clamp too, some NaN (read as 0) and some rests.
    commands = np.repeat(rng.uniform(-45.0, 45.0, size=(ticks // 5, n, 2)), 5, axis=0)
    commands[rng.random((ticks, n, 2)) < 0.02] = np.nan
    commands[rng.random((ticks, n)) < 0.03] = 0.0
    batched, reference = both(worlds, EVOLVED_12, NO_END)
    state, obs, poses = drive(batched, start, commands)
    ref_state, ref_obs, ref_poses = drive(reference, start, commands)
    np.testing.assert_allclose(poses[..., :2], ref_poses[..., :2], rtol=0, atol=1e-4)
    np.testing.assert_allclose(np.cos(poses[..., 2] - ref_poses[..., 2]), 1.0, rtol=0, atol=1e-9)
    for name in ("vx", "vy", "omega", "path_length"):
        np.testing.assert_allclose(getattr(state, name), getattr(ref_state, name), rtol=0, atol=1e-4)
    assert not state.collided.any() and not ref_state.collided.any()
    assert np.ptp(poses[..., 0]) > 1.0  # the robots did travel


@pytest.mark.parametrize("sensors", [EVOLVED_12, IBUG_24], ids=["EVOLVED_12", "IBUG_24"])
def test_proximity_matches_on_poses_that_touch_walls(kim209_dir, sensors) -> None:
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in (1, 2, 3)]
    worlds = WorldBatch.from_environments(envs)
    rng = np.random.default_rng(2024)
    poses, world_index = [], []
    for world in range(worlds.n):
        x, y = rng.uniform(-6.9, 6.9, 40000), rng.uniform(-6.9, 6.9, 40000)
        distance = worlds.wall_distance(world, x, y)
        # Discs overlapping a wall by up to one full-speed substep (what a pressing robot keeps), near ones.
        touching = (distance > R - 0.0034) & (distance < R)
        near = (distance >= R) & (distance < R + 0.05)
        keep = np.flatnonzero(touching)[:150].tolist() + np.flatnonzero(near)[:100].tolist()
        poses.append(np.column_stack([x[keep], y[keep], rng.uniform(-math.pi, math.pi, len(keep))]))
        world_index.append(np.full(len(keep), world, dtype=np.int32))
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
    # Some rays did start inside a wall square and read the next face it enters from outside.
    angles = sensors.angles_array()
    ox = start[:, :1] + R * np.cos(start[:, 2:] + angles)
    oy = start[:, 1:2] + R * np.sin(start[:, 2:] + angles)
    inside = np.array(
        [
            [worlds.is_solid(w, a, b) for a, b in zip(xs, ys, strict=True)]
            for w, xs, ys in zip(index, ox, oy, strict=True)
        ]
    )
    assert inside.sum() > 20 and (obs.proximity[inside] > 0).sum() > 5


@pytest.mark.parametrize("degrees", [0, 3, 10, 30, 45, 60, 85, -20])
def test_sliding_along_a_wall_matches_over_100_ticks(degrees: int) -> None:
    worlds = arena(goal=PYMUNK_GOAL)
    heading = math.radians(degrees)
    # Three walls, from 2 cm off each: toward +X, toward +Y (rotated 90°), toward −X (rotated 180°).
    off = 3.7 - R - 0.02
    start = np.array(
        [[off, -2.0, heading], [-2.0, off, heading + math.pi / 2], [-off, 1.0, heading + math.pi]]
    )
    commands = np.full((100, 3, 2), MAX_WHEEL_CM_S)
    (state, _, poses), (ref, _, ref_poses) = (
        drive(e, start, commands) for e in both(worlds, EVOLVED_12, NO_END)
    )
    np.testing.assert_allclose(poses[..., :2], ref_poses[..., :2], rtol=0, atol=1e-3)
    assert state.collided.all() and ref.collided.all()
    np.testing.assert_allclose(poses[..., 2], ref_poses[..., 2], atol=1e-9)  # contact never turns it


def test_no_tunnelling_through_a_02m_wall_in_either_engine() -> None:
    worlds = arena(goal=PYMUNK_GOAL, extra_walls=tuple((50, c) for c in range(3, 78)))  # X in [0.9, 1.1]
    start = np.column_stack([np.full(5, 0.4), np.linspace(-2, 2, 5), np.linspace(-0.8, 0.8, 5)])
    for speed, params in (
        (MAX_WHEEL_CM_S, EpisodeParams()),
        (3 * MAX_WHEEL_CM_S, EpisodeParams(max_wheel_cm_s=None)),
    ):
        commands = np.full((50, 5, 2), speed)
        for engine in both(worlds, EVOLVED_12, params):
            state, _, poses = drive(engine, start, commands)
            # The overlap kept is at most one substep's advance.
            assert poses[..., 0].max() < 0.9 - R + speed / 100 * 0.01 + 1e-9
            assert state.collided.all()


def test_termination_agrees_with_the_batched_engine() -> None:
    worlds = arena(goal=PYMUNK_GOAL)
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=90)
    start = np.array([[1.0, 1.0, math.pi / 4], [0.0, 0.0, 0.0]])
    commands = np.tile(np.array([[MAX_WHEEL_CM_S, MAX_WHEEL_CM_S], [-4.0, 4.0]]), (100, 1, 1))
    (state, _, poses), (ref, _, ref_poses) = (
        drive(e, start, commands) for e in both(worlds, EVOLVED_12, params)
    )
    assert state.success.tolist() == ref.success.tolist() == [True, False]
    assert state.steps.tolist() == ref.steps.tolist() and state.steps[1] == 90
    np.testing.assert_allclose(poses, ref_poses, atol=1e-9)  # frozen alike after done


def test_pymunk_engine_rejects_bad_commands_and_other_physics() -> None:
    engine = PymunkEngine(arena(goal=PYMUNK_GOAL), EVOLVED_12)
    state, _ = engine.reset(np.zeros(2, dtype=np.int32))
    with pytest.raises(ValueError, match="wheel_cm_s"):
        engine.step(state, np.zeros((2, 3)))
    state, _ = engine.step(state, np.array([[np.nan, np.inf], [0.0, 0.0]]))
    assert state.x.tolist() == [0.0, 0.0] and np.isfinite(state.yaw).all()
    with pytest.raises(ValueError, match="physics"):
        PymunkEngine(arena(goal=PYMUNK_GOAL), EVOLVED_12, EpisodeParams(physics="kinematic"))


def _mcnemar_p(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar test on the discordant pairs: P(as unbalanced | equal success rates)."""
    n = only_a + only_b
    tail = sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2**n
    return min(1.0, 2 * tail)


@pytest.mark.slow
def test_the_authors_genomes_succeed_alike_in_both_engines(kim209_dir, genomes_dir) -> None:
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in range(1, 61)]
    worlds = WorldBatch.from_environments(envs)
    genomes = [load_genome(genomes_dir / "bearing_neat_gru" / f"g{i}") for i in range(1, 6)]
    world_index = np.tile(np.arange(60), 5).astype(np.int32)  # robot g * 60 + e: genome g in maze e
    net_index = np.repeat(np.arange(5), 60)
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=3000)
    policy = GenomePolicy.from_genomes(genomes, net_index, "bearing")
    batched = run_episodes(worlds, EVOLVED_12, params, policy, world_index).success
    engine = PymunkEngine(worlds, EVOLVED_12, params)
    state, obs = engine.reset(world_index)
    pstate, command = policy.reset(world_index.size), np.zeros((world_index.size, 2))
    while not state.done.all():
        state, obs = engine.step(state, command)
        pstate, command = policy.act(pstate, obs)
    reference = state.success
    # Outcomes in one maze are chaotic (two ARGoS runs part after ~1500 ticks): compare rates, paired.
    only_batched, only_reference = int((batched & ~reference).sum()), int((reference & ~batched).sum())
    assert _mcnemar_p(only_batched, only_reference) >= 0.05, (only_batched, only_reference)
    assert batched.mean() >= 0.9 and reference.mean() >= 0.9
    assert (batched == reference).mean() >= 0.9
