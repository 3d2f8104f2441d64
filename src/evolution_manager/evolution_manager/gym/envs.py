"""Gymnasium environments of neatnav: `FootbotMaze-v0` (bearing task) and `FootbotArena-v0` (no-bearing).

The single environments and the vector environment are thin shells over `evolution_manager.gym.core`
(observation, action, reward and episode semantics are documented there and in docs/guide.md). The
vector environment steps all of its robots in one call of footbot_sim's batched engine, with
gymnasium's next-step autoreset.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from footbot_sim.constants import TICKS_PER_S
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from evolution_manager.gym.core import FootbotBatch, check_actions, make_settings
from evolution_manager.gym.render import FrameRenderer


def _spaces(n_inputs: int) -> tuple[spaces.Box, spaces.Box]:
    observation = spaces.Box(0.0, 1.0, shape=(n_inputs,), dtype=np.float64)
    action = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
    return observation, action


class _FootbotEnv(gymnasium.Env):
    """One robot, one episode at a time (see evolution_manager.gym.core for the semantics)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": TICKS_PER_S}
    task = "maze"

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode: must be None or 'rgb_array' (gymnasium.make(..., render_mode='human') "
                f"shows the rgb_array frames in a window, with pygame), got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.settings = make_settings(self.task, **options)
        self.core = FootbotBatch(self.settings, 1, autoreset=False)
        self.observation_space, self.action_space = _spaces(self.settings.n_inputs)
        self._renderer = (
            FrameRenderer(self.settings.environments, self.settings.success_radius_m)
            if render_mode == "rgb_array"
            else None
        )

    def render(self) -> np.ndarray | None:
        """The current frame, uint8 [480, 480, 3] (render_mode "rgb_array"; None without a render mode)."""
        if self._renderer is None:
            return None
        if self.core.stepper is None:
            raise RuntimeError("call reset() before render()")
        state = self.core.stepper.state
        return self._renderer.frame(
            int(state.world[0]), float(state.x[0]), float(state.y[0]), float(state.yaw[0])
        )

    def _trace(self) -> None:
        if self._renderer is not None:
            state = self.core.stepper.state
            self._renderer.add(int(state.world[0]), float(state.x[0]), float(state.y[0]))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """New episode; `options={"maze_index": k}` picks maze k of the pool (else a random one)."""
        super().reset(seed=seed)
        obs = self.core.reset(self.np_random, options)
        if self._renderer is not None:
            self._renderer.reset()
        self._trace()
        return obs[0], {"maze": self.settings.environments[int(self.core.stepper.state.world[0])].name}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One 0.1 s tick with wheel speeds `action` = (left, right) in [−1, 1] (×34.35 cm/s)."""
        obs, reward, terminated, truncated, info = self.core.step(check_actions(action, 1, single=True))
        self._trace()
        single = {k: v[0].item() for k, v in info.items() if not k.startswith("_") and k != "fitness"}
        if info["_fitness"][0]:
            single["fitness"] = float(info["fitness"][0])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), single


class FootbotMazeEnv(_FootbotEnv):
    """`neatnav/FootbotMaze-v0`: reach the goal of a maze, seeing the goal bearing and proximity rays.

    Options: `maze` (file, directory, Environment or list; default: the generator), `generator_seed`,
    `n_mazes`, `sensors` ("evolved_12", "ibug_24" or a SensorConfig), `time_limit_s` (300),
    `success_radius_m` (1.0), `progress_reward` (0).
    """

    task = "maze"


class FootbotArenaEnv(_FootbotEnv):
    """`neatnav/FootbotArena-v0`: reach the goal of the empty 10 m arena seeing only its range.

    Options: `time_limit_s` (80), `success_radius_m` (0.32), `progress_reward` (0).
    """

    task = "arena"


class _FootbotVectorEnv(VectorEnv):
    """`num_envs` robots stepped together by the batched engine (next-step autoreset)."""

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}  # no render
    task = "maze"

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(
                "render_mode: the vector environments do not render (the single ones do), "
                f"got {render_mode!r}"
            )
        self.num_envs = num_envs
        self.render_mode = None
        self.settings = make_settings(self.task, **options)
        self.core = FootbotBatch(self.settings, num_envs, autoreset=True)
        self.single_observation_space, self.single_action_space = _spaces(self.settings.n_inputs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start all `num_envs` episodes; `options={"maze_index": k}` puts every robot in maze k."""
        super().reset(seed=seed)
        return self.core.reset(self.np_random, options), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One tick for every robot; `actions` float [num_envs, 2] in [−1, 1] (×34.35 cm/s)."""
        obs, reward, terminated, truncated, info = self.core.step(
            check_actions(actions, self.num_envs, single=False)
        )
        everywhere = np.ones(self.num_envs, dtype=bool)
        for key in ("success", "collided", "distance_m", "path_length_m"):
            info[f"_{key}"] = everywhere
        return obs, reward, terminated, truncated, info


class FootbotMazeVectorEnv(_FootbotVectorEnv):
    """The vector form of `FootbotMaze-v0` (`make_vec(..., vectorization_mode="vector_entry_point")`)."""

    task = "maze"


class FootbotArenaVectorEnv(_FootbotVectorEnv):
    """The vector form of `FootbotArena-v0`."""

    task = "arena"
