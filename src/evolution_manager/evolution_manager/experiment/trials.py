"""The data every experiment shares: the trials a generation runs and the outcomes of its episodes.

`TrialSet` is what each genome runs (environments, start poses, A* lengths), `Outcomes` the episode
results shaped [n_genomes, n_trials], `SimOptions` the keyword options of a simulation and `trial_seed`
the seed of one trial of one generation (derived from the run seed only, so a worker rebuilds it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, TypedDict

import numpy as np


class TrialRecipe(Protocol):
    """What an experiment builds a generation's trials from (a `tasks.Task` is one)."""

    @property
    def seed(self) -> int:
        """The run seed."""
        ...

    @property
    def n_trials(self) -> int:
        """Trials per generation."""
        ...

    @property
    def extra(self) -> dict[str, Any]:
        """Experiment-specific options (plain data)."""
        ...


def trial_seed(seed: int, generation: int, trial: int) -> int:
    """Seed of trial `trial` of `generation` of a run seeded `seed` (deterministic, uint32)."""
    sequence = np.random.SeedSequence([int(seed), int(generation), int(trial), 0x6E6176])
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


class SimOptions(TypedDict):
    """The keyword options of `Task.simulate` (None = the task's own radius / time limit)."""

    success_radius_m: float | None
    time_limit_ticks: int | None
    record_trajectories: bool


@dataclass(frozen=True, eq=False)
class TrialSet:
    """What each genome runs: trial t uses world `world_index[t]` from `start[t]`."""

    environments: list[Any]  # footbot_sim.environment.Environment, one per distinct world
    world_index: np.ndarray  # int32 [n_trials]
    start: np.ndarray  # float64 [n_trials, 3]
    astar_m: np.ndarray  # float64 [n_trials], original A* convention (NaN where unused)

    @property
    def n_trials(self) -> int:
        """Number of trials."""
        return int(self.world_index.shape[0])

    @property
    def names(self) -> list[str]:
        """Environment name of each trial."""
        return [self.environments[int(w)].name for w in self.world_index]


@dataclass
class Outcomes:
    """Episode results shaped [n_genomes, n_trials]."""

    success: np.ndarray
    collided: np.ndarray
    steps: np.ndarray
    path_length_m: np.ndarray
    final_distance_m: np.ndarray
    trajectories: list[list[np.ndarray]] | None = None  # [genome][trial] -> float64 [T+1, 2]

    @property
    def robot_steps(self) -> int:
        """Robot-steps (ticks) simulated over all episodes."""
        return int(np.asarray(self.steps, dtype=np.int64).sum())

    @staticmethod
    def concatenate(parts: list[Outcomes]) -> Outcomes:
        """Join outcomes of consecutive genome slices (the multi-process backend)."""
        keys = ("success", "collided", "steps", "path_length_m", "final_distance_m")
        joined = {k: np.concatenate([getattr(p, k) for p in parts], axis=0) for k in keys}
        trajectories = None
        if all(p.trajectories is not None for p in parts):
            trajectories = [row for p in parts for row in p.trajectories]  # type: ignore[union-attr]
        return Outcomes(**joined, trajectories=trajectories)
