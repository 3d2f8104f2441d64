"""run_episodes (the ARGoS-order loop), EpisodeResults, scripted policies and metrics helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.constants import ARGOS_CM_TO_M, ARGOS_MAX_DV_M_S, DT_S, MAX_WHEEL_CM_S
from footbot_sim.engine import EpisodeParams, Observation
from footbot_sim.environment import empty_arena, load_environment
from footbot_sim.episode import run_episodes
from footbot_sim.metrics import mean, median, success_rate, summarize_episodes, traj_astar_ratio
from footbot_sim.policy import BatchedPolicy, ConstantPolicy, RandomWalkPolicy
from footbot_sim.sensors import EVOLVED_12, RANGE_ONLY
from footbot_sim.world import WorldBatch

STEP_M = MAX_WHEEL_CM_S * ARGOS_CM_TO_M * DT_S  # metres per tick at full speed
# The first tick from rest: the 15 N joint needs 3 substeps to reach full speed (the first still moves at 0).
FIRST_STEP_M = DT_S / 10 * (6 * ARGOS_MAX_DV_M_S + 6 * MAX_WHEEL_CM_S * ARGOS_CM_TO_M)


class RecordingPolicy:
    """Full speed ahead; remembers every observation it was shown."""

    def __init__(self) -> None:
        self.seen: list[Observation] = []

    def reset(self, n: int) -> int:
        self.seen = []
        return n

    def act(self, pstate: int, obs: Observation) -> tuple[int, np.ndarray]:
        self.seen.append(obs)
        return pstate, np.full((pstate, 2), MAX_WHEEL_CM_S)


class BadShapePolicy:
    def reset(self, n: int) -> None:
        return None

    def act(self, pstate: None, obs: Observation) -> tuple[None, np.ndarray]:
        return None, np.zeros((obs.x.shape[0], 3))


def test_tick_one_uses_the_zero_command_and_trajectories_have_start_plus_ticks() -> None:
    worlds = WorldBatch.from_environments([empty_arena()])
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=50)
    start = np.array([[-2.5, -2.5, math.pi / 4], [-2.5, -2.5, -3 * math.pi / 4]])
    policy = RecordingPolicy()
    results = run_episodes(worlds, RANGE_ONLY, params, policy, [0, 0], start=start, record_trajectories=True)
    assert results.trajectories is not None
    first, second = results.trajectories
    assert first.shape == (results.steps[0] + 1, 2) and second.shape == (51, 2)
    np.testing.assert_array_equal(first[0], start[0, :2])
    np.testing.assert_array_equal(first[1], start[0, :2])  # tick 1: zero command, no motion
    np.testing.assert_allclose(np.hypot(*(first[2] - first[1])), FIRST_STEP_M, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*(first[3] - first[2])), STEP_M, atol=1e-12)
    # Robot 1 backs away from the goal until the time limit; robot 0 has not reached (4, 4) by then.
    assert results.steps.tolist() == [50, 50] and not results.success.any()
    assert len(policy.seen) == 49  # acts after every tick except the last
    np.testing.assert_allclose(results.path_length_m[0], FIRST_STEP_M + 48 * STEP_M, atol=1e-9)
    polyline = [np.hypot(*np.diff(t, axis=0).T).sum() for t in results.trajectories]
    np.testing.assert_allclose(results.path_length_m, polyline, atol=1e-12)
    ends = np.array([first[-1], second[-1]])
    np.testing.assert_allclose(results.final_distance_m, np.hypot(4 - ends[:, 0], 4 - ends[:, 1]), atol=1e-12)


def test_finished_episodes_end_at_the_first_point_inside_the_radius() -> None:
    worlds = WorldBatch.from_environments([empty_arena()])
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=3000)
    # Straight at the goal (4, 4) from 2 m: must cover > 1 m -> 30 moving ticks after the idle tick 1 (the
    # first of them 0.026 m, from rest).
    start = np.array([[4 - math.sqrt(2), 4 - math.sqrt(2), math.pi / 4]])
    ticks = []
    results = run_episodes(
        worlds,
        EVOLVED_12,
        params,
        RecordingPolicy(),
        [0],
        start=start,
        record_trajectories=True,
        progress=lambda t, d, n: ticks.append((t, d, n)),
    )
    expected = 1 + 1 + math.floor((1.0 - FIRST_STEP_M) / STEP_M) + 1
    assert results.success.tolist() == [True] and results.steps.tolist() == [expected]
    trajectory = results.trajectories[0]
    distances = np.hypot(4 - trajectory[:, 0], 4 - trajectory[:, 1])
    assert distances[-1] < 1.0 and np.all(distances[:-1] >= 1.0)
    assert ticks[-1] == (expected, 1, 1) and [t for t, _, _ in ticks] == list(range(1, expected + 1))
    assert results.final_distance_m[0] == pytest.approx(distances[-1])


def test_the_loop_stops_when_every_robot_is_done() -> None:
    worlds = WorldBatch.from_environments([empty_arena()])
    params = EpisodeParams(success_radius_m=2.0, time_limit_ticks=7)
    # Two robots start 1.41 m from the goal: inside the radius, they finish on tick 1.
    start = np.array([[3.0, 3.0, math.pi / 4], [3.0, 3.0, 0.0], [-2.5, -2.5, 0.0]])
    calls = []
    results = run_episodes(
        worlds,
        RANGE_ONLY,
        params,
        ConstantPolicy(0.0, 0.0),
        [0, 0, 0],
        start=start,
        progress=lambda t, d, n: calls.append(t),
    )
    assert results.success.tolist() == [True, True, False] and results.steps.tolist() == [1, 1, 7]
    assert calls == list(range(1, 8)) and results.trajectories is None


def test_random_walk_policy_is_deterministic_and_episodes_repeat(kim209_dir) -> None:
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in (4, 5)]
    worlds = WorldBatch.from_environments(envs)
    params = EpisodeParams(time_limit_ticks=300)
    index = np.array([0, 1, 0, 1], dtype=np.int32)
    runs = [run_episodes(worlds, EVOLVED_12, params, RandomWalkPolicy(seed=3), index) for _ in range(2)]
    other = run_episodes(worlds, EVOLVED_12, params, RandomWalkPolicy(seed=4), index)
    np.testing.assert_array_equal(runs[0].path_length_m, runs[1].path_length_m)
    np.testing.assert_array_equal(runs[0].collided, runs[1].collided)
    assert not np.array_equal(runs[0].path_length_m, other.path_length_m)
    assert np.all(runs[0].path_length_m > 1.0)
    assert runs[0].world_index.tolist() == index.tolist()


def test_policies_satisfy_the_protocol_and_bad_commands_are_rejected() -> None:
    assert isinstance(ConstantPolicy(1.0, 2.0), BatchedPolicy)
    assert isinstance(RandomWalkPolicy(seed=0), BatchedPolicy)
    worlds = WorldBatch.from_environments([empty_arena()])
    with pytest.raises(ValueError, match="wheel_cm_s"):
        run_episodes(worlds, RANGE_ONLY, EpisodeParams(time_limit_ticks=5), BadShapePolicy(), [0])


def test_traj_astar_ratio_and_summaries() -> None:
    ratio = traj_astar_ratio([12.7279, 0.0], [12.7279, 2.0])
    np.testing.assert_allclose(ratio, [(12.7279 + 1) / 12.7279, 0.5])
    with pytest.raises(ValueError, match="astar_original_m"):
        traj_astar_ratio([1.0], [0.0])
    with pytest.raises(ValueError, match="path_length_m"):
        traj_astar_ratio([-1.0], [1.0])
    assert mean([1.0, 2.0, 6.0]) == 3.0 and median([1.0, 2.0, 6.0]) == 2.0
    assert success_rate([True, False, True, True]) == 0.75
    summary = summarize_episodes([True, False], [9.0, 29.0], [10.0, 10.0])
    assert summary == {"n": 2, "success_rate": 0.5, "traj_astar_mean": 2.0, "traj_astar_median": 2.0}


class NaNEveryOtherTickPolicy:
    """Robot 0 sends NaN (then +inf) on odd ticks, full speed otherwise; robot 1 always full speed."""

    def reset(self, n: int) -> int:
        return 0

    def act(self, tick: int, obs: Observation) -> tuple[int, np.ndarray]:
        command = np.full((obs.x.shape[0], 2), MAX_WHEEL_CM_S)
        if tick % 2 == 1:
            command[0] = [np.nan, np.inf]
        return tick + 1, command


class ZeroEveryOtherTickPolicy(NaNEveryOtherTickPolicy):
    def act(self, tick: int, obs: Observation) -> tuple[int, np.ndarray]:
        tick, command = super().act(tick, obs)
        return tick, np.where(np.isfinite(command), command, 0.0)


def test_non_finite_commands_drive_as_zero_and_are_counted_in_the_results() -> None:
    worlds = WorldBatch.from_environments([empty_arena()])
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=40)
    start = np.array([[-2.5, -2.5, 0.0], [-2.5, -2.0, 0.0]])
    faulty = run_episodes(worlds, RANGE_ONLY, params, NaNEveryOtherTickPolicy(), [0, 0], start=start)
    zeros = run_episodes(worlds, RANGE_ONLY, params, ZeroEveryOtherTickPolicy(), [0, 0], start=start)
    # 39 commands are applied (ticks 2..40), the policy's odd calls 1, 3, ..., 37 are non-finite: 19.
    assert faulty.non_finite_commands.tolist() == [19, 0]
    assert zeros.non_finite_commands.tolist() == [0, 0]
    np.testing.assert_array_equal(faulty.path_length_m, zeros.path_length_m)
    np.testing.assert_array_equal(faulty.final_distance_m, zeros.final_distance_m)
