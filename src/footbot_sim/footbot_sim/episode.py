"""`run_episodes`: the one episode loop (engine ticks + a batched policy), in ARGoS order.

`reset`, then `cmd = 0`; repeat `step(cmd)` then `policy.act(obs)` until every robot is done. Tick 1
therefore moves with the zero command, as in ARGoS, and the policy first sees the observation taken after
tick 1. Trajectories hold the start plus one (x, y) per simulated tick, so a timed-out 3000-tick episode
has 3001 points and a finished one ends at its first point inside the success radius.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from footbot_sim.engine import EpisodeParams, EpisodeStepper, RobotState, check_wheels, new_state
from footbot_sim.policy import BatchedPolicy, episode_params_for
from footbot_sim.sensors import SensorConfig
from footbot_sim.world import WorldBatch

# progress(tick, n_done, n_total), called after every tick.
ProgressCallback = Callable[[int, int, int], Any]


@dataclass
class EpisodeResults:
    """Per-robot outcomes of `run_episodes` (lengths in metres, steps in 0.1 s ticks)."""

    success: np.ndarray  # bool [N]
    collided: np.ndarray  # bool [N]
    steps: np.ndarray  # int32 [N]
    path_length_m: np.ndarray  # float64 [N]
    final_distance_m: np.ndarray  # float64 [N], centre to goal at the end
    trajectories: list[np.ndarray] | None  # float64 [steps_i + 1, 2] per robot, or None
    world_index: np.ndarray | None = None  # int32 [N], the world each robot ran in
    # int32 [N]: ticks the robot drove with a non-finite (NaN/±inf) wheel command, read as 0 cm/s
    non_finite_commands: np.ndarray | None = None

    @property
    def n(self) -> int:
        """Number of robots."""
        return int(self.success.shape[0])

    @classmethod
    def of_finished(
        cls,
        worlds: WorldBatch,
        state: RobotState,
        non_finite_commands: np.ndarray,
        trajectories: list[np.ndarray] | None = None,
    ) -> EpisodeResults:
        """The outcomes held by a finished batch `state` (copies: the state may be reused)."""
        goal = worlds.goal[state.world]
        return cls(
            success=state.success.copy(),
            collided=state.collided.copy(),
            steps=state.steps.copy(),
            path_length_m=state.path_length.copy(),
            final_distance_m=np.hypot(goal[:, 0] - state.x, goal[:, 1] - state.y),
            trajectories=trajectories,
            world_index=state.world.copy(),
            non_finite_commands=non_finite_commands,
        )


def run_episodes(
    worlds: WorldBatch,
    sensors: SensorConfig,
    params: EpisodeParams,
    policy: BatchedPolicy,
    world_index: Any,
    *,
    start: Any = None,
    record_trajectories: bool = False,
    progress: ProgressCallback | None = None,
) -> EpisodeResults:
    """Run one episode per robot until every robot is done; robot i runs in world `world_index[i]`.

    `start` (float64 [N, 3]: x m, y m, yaw rad) replaces the worlds' start poses. `params` are combined
    with the settings the policy carries (`policy.episode_settings`, see `episode_params_for`).
    `progress(tick, n_done, n_total)` is called after every 0.1 s tick.
    """
    params = episode_params_for(policy, params)
    state = new_state(worlds, world_index, start)
    n = state.n
    # The loop of `reset` / `step`, with the state advanced in place (`EpisodeStepper`).
    stepper = EpisodeStepper(worlds, sensors, params, state)
    pstate = policy.reset(n)
    command = np.zeros((n, 2), dtype=np.float64)
    # Per tick we keep the whole batch's positions; robots are cut to their own length at the end.
    xs: list[np.ndarray] = [state.x.copy()] if record_trajectories else []
    ys: list[np.ndarray] = [state.y.copy()] if record_trajectories else []
    tick = 0
    n_done = 0
    non_finite = np.zeros(n, dtype=np.int32)
    while n_done < n:
        n_done = stepper.step(command)
        tick += 1
        if record_trajectories:
            xs.append(state.x.copy())
            ys.append(state.y.copy())
        if progress is not None:
            progress(tick, n_done, n)
        if n_done == n:
            break
        pstate, command = policy.act(pstate, stepper.observation())
        command = check_wheels(command, n)
        # A controller fault: the engine drives such a wheel at 0 cm/s; the results count it per robot.
        faulty = ~np.isfinite(command).all(axis=1)
        if faulty.any():
            non_finite += faulty & ~state.done
    trajectories = None
    if record_trajectories:
        x_all = np.stack(xs)
        y_all = np.stack(ys)
        trajectories = [
            np.column_stack([x_all[: state.steps[k] + 1, k], y_all[: state.steps[k] + 1, k]])
            for k in range(n)
        ]
    return EpisodeResults.of_finished(worlds, state, non_finite, trajectories)
