"""The Gymnasium environments: API checks, the batched vector env, autoreset, rewards and bad input."""

from __future__ import annotations

import math

import evolution_manager.gym  # noqa: F401  (registers the ids)
import gymnasium
import numpy as np
import pytest
from evolution_manager.experiment.fitness import no_bearing_fitness
from evolution_manager.gym.envs import FootbotArenaVectorEnv, FootbotMazeVectorEnv
from gymnasium.utils.env_checker import check_env

MAZE = "neatnav/FootbotMaze-v0"
ARENA = "neatnav/FootbotArena-v0"


@pytest.mark.parametrize("env_id", [MAZE, ARENA])
def test_check_env_passes(env_id: str) -> None:
    env = gymnasium.make(env_id, time_limit_s=2.0)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert obs.shape == ((16,) if env_id == MAZE else (2,))
    assert obs[0] == 1.0  # the bias input


def test_make_vec_is_the_batched_engine_not_copies() -> None:
    envs = gymnasium.make_vec(MAZE, num_envs=7, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, FootbotMazeVectorEnv)
    assert envs.unwrapped.core.n == 7  # one batch of 7 robots
    arena = gymnasium.make_vec(ARENA, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(arena.unwrapped, FootbotArenaVectorEnv)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (7, 16) and envs.observation_space.contains(obs)


def test_vector_env_equals_single_envs_step_for_step() -> None:
    n, steps = 4, 200
    rng = np.random.default_rng(5)
    turn = rng.uniform(-0.5, 0.5, size=(steps, n, 1))
    actions = np.concatenate([1.1 - turn, 1.1 + turn], axis=2)  # forward to the walls; > 1 is clipped
    vector = gymnasium.make_vec(
        MAZE, num_envs=n, vectorization_mode="vector_entry_point", generator_seed=11, n_mazes=1
    )
    singles = [gymnasium.make(MAZE, generator_seed=11, n_mazes=1) for _ in range(n)]
    obs, _ = vector.reset(seed=1)
    for i, env in enumerate(singles):
        single_obs, _ = env.reset(seed=1)
        np.testing.assert_array_equal(single_obs, obs[i])
    moved = False
    for t in range(steps):
        obs, reward, terminated, truncated, _ = vector.step(actions[t])
        for i, env in enumerate(singles):
            single = env.step(actions[t, i])
            np.testing.assert_array_equal(single[0], obs[i])
            assert (single[1], single[2], single[3]) == (reward[i], terminated[i], truncated[i])
        moved = moved or bool(np.any(obs[:, 4:] > 0))
    assert moved  # the robots met walls: the proximity inputs were exercised


def test_observations_are_the_engine_readings_through_the_controller_inputs() -> None:
    from footbot_sim.engine import reset, step
    from neatgru_controller.policy import network_inputs

    vector = gymnasium.make_vec(MAZE, num_envs=3, vectorization_mode="vector_entry_point", generator_seed=2)
    obs, _ = vector.reset(seed=0)
    core = vector.unwrapped.core
    state, _ = reset(core.worlds, core.settings.sensors, np.zeros(3, dtype=np.int32))
    state, _ = step(core.worlds, core.settings.sensors, core.params, state, np.zeros((3, 2)))
    rng = np.random.default_rng(0)
    for _ in range(40):
        action = rng.uniform(-1, 1, size=(3, 2))
        obs, *_ = vector.step(action)
        state, engine_obs = step(core.worlds, core.settings.sensors, core.params, state, action * 34.35)
        np.testing.assert_array_equal(obs, network_inputs(engine_obs, "bearing", 16))


def test_truncation_then_next_step_autoreset() -> None:
    # 0.5 s = 5 ticks: reset runs tick 1, so the 4th step hits the limit.
    envs = gymnasium.make_vec(ARENA, num_envs=2, vectorization_mode="vector_entry_point", time_limit_s=0.5)
    first, _ = envs.reset(seed=4)
    forward = np.ones((2, 2))
    for _ in range(3):
        _, reward, terminated, truncated, info = envs.step(forward)
        assert not truncated.any() and not terminated.any()
        assert not info["_fitness"].any()
    obs, reward, terminated, truncated, info = envs.step(forward)
    assert truncated.all() and not terminated.any()
    expected = no_bearing_fitness(info["distance_m"], info["collided"])
    np.testing.assert_allclose(reward, expected)
    np.testing.assert_allclose(info["fitness"], expected)
    # Next step: the action is ignored, the new episode's first observation, reward 0, not ended.
    obs, reward, terminated, truncated, _ = envs.step(-forward)
    assert not (terminated.any() or truncated.any()) and (reward == 0).all()
    assert obs[:, 1] == pytest.approx(first[:, 1])  # back at the start: same goal range


def test_goal_terminates_with_the_paper_fitness_and_progress_shaping() -> None:
    # Start (-2.5, -2.5), goal (4, 4): 9.19 m; a 9 m radius is reached after a few ticks straight ahead.
    env = gymnasium.make(ARENA, success_radius_m=9.0, progress_reward=2.0)
    env.reset(seed=0, options={"yaw": math.pi / 4})  # facing the goal
    total, previous = 0.0, None
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step([1.0, 1.0])
        total += reward
        if terminated or truncated:
            break
        previous = info["distance_m"]
    assert terminated and not truncated
    assert info["success"] and info["distance_m"] < 9.0 < previous + 1e-9
    fitness = (19.799 - info["distance_m"]) ** 3
    assert info["fitness"] == pytest.approx(fitness, rel=1e-4)
    start_distance = math.hypot(6.5, 6.5)
    assert total == pytest.approx(fitness + 2.0 * (start_distance - info["distance_m"]), rel=1e-3)


def test_bad_actions_and_options() -> None:
    env = gymnasium.make(MAZE).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step([math.nan, 0.0])
    with pytest.raises(ValueError, match="shape"):
        env.step([0.0, 0.0, 0.0])
    clipped = gymnasium.make(MAZE).unwrapped
    clipped.reset(seed=0)
    env.reset(seed=0)
    np.testing.assert_array_equal(env.step([5.0, -7.0])[0], clipped.step([1.0, -1.0])[0])
    with pytest.raises(ValueError, match="time_limit_s"):
        gymnasium.make(MAZE, time_limit_s=math.inf)
    with pytest.raises(ValueError, match="sensors"):
        gymnasium.make(MAZE, sensors="lidar")
    with pytest.raises(ValueError, match="maze_index"):
        env.reset(options={"maze_index": 3})
    with pytest.raises(FileNotFoundError):
        gymnasium.make(MAZE, maze="no_such_maze.png")


def test_maze_files_and_ibug_sensors(kim209_dir) -> None:
    env = gymnasium.make(
        MAZE, maze=[kim209_dir / "rand_env_1.png", kim209_dir / "rand_env_2.png"], sensors="ibug_24"
    )
    obs, info = env.reset(seed=0, options={"maze_index": 1})
    assert info["maze"] == "rand_env_2" and obs.shape == (4 + 24,)
    assert env.observation_space.contains(obs)
