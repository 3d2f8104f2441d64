"""EpisodeStepper (run_episodes' in-place engine) against the public `step`, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from footbot_sim.engine import (
    PARALLEL_MIN_ROBOTS,
    STATE_ARRAYS,
    EpisodeParams,
    EpisodeStepper,
    Observation,
    new_state,
    step,
)
from footbot_sim.environment import load_environment
from footbot_sim.episode import run_episodes
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from footbot_sim.world import WorldBatch


def _worlds(kim209_dir) -> WorldBatch:
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in (1, 2, 3)]
    return WorldBatch.from_environments(envs)


def _near_goal_starts(worlds: WorldBatch, world_index: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Facing the goal from 1.05..2.5 m: with a 1 m radius, robots driving ahead finish on many ticks."""
    n = world_index.size
    angle = rng.uniform(-np.pi, np.pi, n)
    distance = rng.uniform(1.05, 2.5, n)
    goal = worlds.goal[world_index]
    x = goal[:, 0] + distance * np.cos(angle)
    y = goal[:, 1] + distance * np.sin(angle)
    return np.column_stack([x, y, angle + np.pi])


def _commands(rng: np.random.Generator, n: int) -> np.ndarray:
    # Mostly ahead at full speed, some wiggle (and a few contacts with walls near the goal).
    return np.ascontiguousarray(34.35 - rng.uniform(0.0, 8.0, (n, 2)))


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("n", [7, PARALLEL_MIN_ROBOTS + 5])  # the serial and the threaded kernel
@pytest.mark.parametrize("sensors", [EVOLVED_12, IBUG_24])
def test_stepper_matches_step_while_robots_finish(kim209_dir, n: int, sensors) -> None:
    worlds = _worlds(kim209_dir)
    world_index = np.arange(n) % worlds.n
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=60)
    rng = np.random.default_rng(1)
    start = _near_goal_starts(worlds, world_index, rng)
    state = new_state(worlds, world_index, start)
    stepper = EpisodeStepper(worlds, sensors, params, new_state(worlds, world_index, start))
    kept: list[tuple[Observation, Observation]] = []
    finished_on = set()
    for _ in range(params.time_limit_ticks):
        wheels = _commands(rng, n)
        state, obs = step(worlds, sensors, params, state, wheels)
        n_done = stepper.step(wheels)
        mine = stepper.observation()
        assert n_done == int(state.done.sum())
        for name in STATE_ARRAYS:  # the drive's velocity state included
            assert _same(getattr(stepper.state, name), getattr(state, name)), name
        for a, b in zip(mine, obs, strict=True):
            assert _same(a, b)
        kept.append((mine, obs))
        finished_on.add(n_done)
    assert len(finished_on) > 2 and state.done.all()  # robots did finish at different ticks
    # Observations handed out are the policy's to keep: later ticks did not overwrite them.
    for mine, obs in kept:
        for a, b in zip(mine, obs, strict=True):
            assert _same(a, b)


def test_stepper_refuses_a_state_with_finished_robots(kim209_dir) -> None:
    worlds = _worlds(kim209_dir)
    state = new_state(worlds, [0, 1])
    state.done[1] = True
    with pytest.raises(ValueError, match="no robot done"):
        EpisodeStepper(worlds, EVOLVED_12, EpisodeParams(), state)


class _HistoryPolicy:
    """Steers at the goal; backs off when it did not move since the observation it kept from last tick
    (so an observation overwritten in place by the next tick would change what it does)."""

    def reset(self, n: int) -> list[Observation]:
        return []

    def act(self, pstate: list[Observation], obs: Observation) -> tuple[list[Observation], np.ndarray]:
        stuck = np.zeros(obs.x.shape[0], dtype=bool)
        if pstate:
            stuck = (pstate[-1].x == obs.x) & (pstate[-1].y == obs.y)
        pstate.append(obs)
        left = 25.0 - 10.0 * obs.bearing
        right = 25.0 + 10.0 * obs.bearing
        return pstate, np.column_stack([np.where(stuck, -20.0, left), np.where(stuck, -10.0, right)])


def test_run_episodes_equals_the_public_step_loop(kim209_dir) -> None:
    worlds = _worlds(kim209_dir)
    world_index = np.arange(12) % worlds.n
    params = EpisodeParams(success_radius_m=1.0, time_limit_ticks=150)
    start = _near_goal_starts(worlds, world_index, np.random.default_rng(2))
    results = run_episodes(
        worlds, EVOLVED_12, params, _HistoryPolicy(), world_index, start=start, record_trajectories=True
    )
    policy = _HistoryPolicy()
    state = new_state(worlds, world_index, start)
    pstate, command, xs = policy.reset(12), np.zeros((12, 2)), [state.x]
    while not state.done.all():
        state, obs = step(worlds, EVOLVED_12, params, state, command)
        xs.append(state.x)
        if not state.done.all():
            pstate, command = policy.act(pstate, obs)
    for name, mine in (
        ("steps", results.steps),
        ("path_length", results.path_length_m),
        ("collided", results.collided),
        ("success", results.success),
    ):
        assert _same(mine, getattr(state, name)), name
    assert 0 < results.success.sum() < 12
    x_all = np.stack(xs)
    for k, trajectory in enumerate(results.trajectories):
        assert _same(trajectory[:, 0].copy(), x_all[: state.steps[k] + 1, k].copy())


def test_stepper_checks_the_wheel_commands(kim209_dir) -> None:
    worlds = _worlds(kim209_dir)
    stepper = EpisodeStepper(worlds, EVOLVED_12, EpisodeParams(), new_state(worlds, [0, 1]))
    with pytest.raises(ValueError, match=r"expected shape \(2, 2\)"):
        stepper.step(np.zeros((1, 2)))
    assert stepper.step([[10, 10], [0, 0]]) == 0 and stepper.state.steps.tolist() == [1, 1]
