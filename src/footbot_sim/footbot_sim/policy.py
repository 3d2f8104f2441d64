"""Batched policies: the protocol every controller implements, and two scripted policies.

A policy maps the batched `Observation` of N robots to (left, right) wheel speeds in cm/s, float64 [N, 2].
Its per-robot memory lives in an opaque `pstate` that the episode runner threads through.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from footbot_sim.constants import MAX_WHEEL_CM_S
from footbot_sim.engine import EpisodeParams, Observation


@runtime_checkable
class BatchedPolicy(Protocol):
    """What every controller implements: per-robot memory from `reset(n)`, wheel speeds (cm/s) from `act`."""

    def reset(self, n: int) -> Any:
        """Policy state for n robots (a new episode)."""
        ...

    def act(self, pstate: Any, obs: Observation) -> tuple[Any, np.ndarray]:
        """(new policy state, wheel speeds float64 [N, 2] in cm/s)."""
        ...


def episode_params_for(policy: Any, params: EpisodeParams) -> EpisodeParams:
    """`params` with the episode settings that `policy` needs applied.

    A policy may carry an `episode_settings` mapping of `EpisodeParams` fields it depends on (I-Bug:
    `max_wheel_cm_s=None`, its wheels are never clamped); `run_episodes` and `run_experiment` apply it, so
    the caller does not have to know. A policy without the attribute leaves `params` as they are.
    """
    settings = getattr(policy, "episode_settings", None)
    if not settings:
        return params
    return dataclasses.replace(params, **dict(settings))


class FunctionPolicy:
    """A stateless numpy function as a policy: `fn(obs) -> float64 [N, 2]` (left, right) wheels in cm/s.

    `episode_settings` (optional) are `EpisodeParams` fields the function needs (see `episode_params_for`).
    """

    def __init__(
        self, fn: Callable[[Observation], np.ndarray], episode_settings: Mapping[str, Any] | None = None
    ) -> None:
        self.fn = fn
        if episode_settings:
            self.episode_settings = dict(episode_settings)

    def reset(self, n: int) -> None:
        """No memory."""
        return None

    def act(self, pstate: None, obs: Observation) -> tuple[None, np.ndarray]:
        """(None, fn(obs) as float64 [N, 2] cm/s)."""
        return None, np.asarray(self.fn(obs), dtype=np.float64)


class ConstantPolicy:
    """The same (left, right) command in cm/s for every robot, every tick."""

    def __init__(self, left_cm_s: float, right_cm_s: float) -> None:
        self.command = np.array([left_cm_s, right_cm_s], dtype=np.float64)

    def reset(self, n: int) -> int:
        """The robot count is all the state."""
        return n

    def act(self, pstate: int, obs: Observation) -> tuple[int, np.ndarray]:
        """The constant command for every robot, float64 [N, 2] cm/s."""
        return pstate, np.tile(self.command, (obs.x.shape[0], 1))


class RandomWalkPolicy:
    """Each robot holds a random (left, right) command for `hold_ticks` ticks, then draws a new one.

    Forward-biased so robots travel and meet walls (used by the speed benchmark and tests). Deterministic
    given `seed`: each `reset` restarts the same stream.
    """

    def __init__(self, seed: int, hold_ticks: int = 20, max_cm_s: float = MAX_WHEEL_CM_S) -> None:
        if hold_ticks < 1:
            raise ValueError(f"RandomWalkPolicy: hold_ticks must be >= 1, got {hold_ticks}")
        self.seed = int(seed)
        self.hold_ticks = int(hold_ticks)
        self.max_cm_s = float(max_cm_s)

    def reset(self, n: int) -> dict[str, Any]:
        """A fresh random stream (the same one at every reset) and zero commands for n robots."""
        return {"rng": np.random.default_rng(self.seed), "tick": 0, "command": np.zeros((n, 2))}

    def act(self, pstate: dict[str, Any], obs: Observation) -> tuple[dict[str, Any], np.ndarray]:
        """The held commands, float64 [N, 2] cm/s; new ones every `hold_ticks` ticks."""
        if pstate["tick"] % self.hold_ticks == 0:
            n = obs.x.shape[0]
            forward = pstate["rng"].uniform(0.3, 1.0, size=(n, 1))
            turn = pstate["rng"].uniform(-0.4, 0.4, size=(n, 1))
            pstate["command"] = self.max_cm_s * np.clip(np.hstack([forward - turn, forward + turn]), -1, 1)
        pstate["tick"] += 1
        return pstate, pstate["command"].copy()
