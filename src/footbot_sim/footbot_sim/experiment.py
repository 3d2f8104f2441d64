"""One policy on a list of environments, one robot per environment, as one batch (docs/interfaces.md).

Pure simulation: `run_experiment` takes the environments, the policy, the sensors and the episode
parameters and returns an `ExperimentRun` (one `EnvOutcome` per environment, the trajectories, the
applied parameters, the wall time); it writes nothing and prints nothing (pass a `progress` callback,
e.g. footbot_sim.progress.ProgressBar, to see the batch advance). The shared result files
(summary.json, per_env.csv, trajectories/, grid.png) are written from it by footbot_sim.experiment_io.

The ratio is the paper's: (path length + 1 m) / A*, A* in the original convention (`astar_original_m`)
unless the caller passes its own lengths (e.g. the original's per-environment file).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from footbot_sim.metrics import traj_astar_ratio

if TYPE_CHECKING:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.episode import ProgressCallback
    from footbot_sim.sensors import SensorConfig

ASTAR_ORIGINAL = "original (C++ A*, Manhattan heuristic)"
ASTAR_GIVEN = "given by the caller"


@dataclass(frozen=True)
class EnvOutcome:
    """One robot's episode in an experiment: the per_env.csv row without the environment's name."""

    success: bool
    steps: int
    path_m: float
    astar_m: float
    ratio: float  # (path_m + 1 m) / astar_m
    collided: bool

    def as_dict(self) -> dict[str, Any]:
        """The outcome as the mapping `experiment_io.write_experiment_files` takes."""
        return {
            "success": self.success,
            "steps": self.steps,
            "path_m": self.path_m,
            "astar_m": self.astar_m,
            "ratio": self.ratio,
            "collided": self.collided,
        }


@dataclass(frozen=True)
class ExperimentRun:
    """What `run_experiment` returns: the batch's results, in environment order."""

    label: str
    envs: list[Any]  # the environments as run
    outcomes: list[EnvOutcome]
    trajectories: list[np.ndarray] | None  # float64 [steps_i + 1, 2] per robot, when recorded
    final_distance_m: list[float]  # robot centre to goal at the end
    params: EpisodeParams  # the parameters the episodes really used (`episode_params_for`)
    wall_s: float  # the batch's wall time, world building included
    astar_convention: str  # ASTAR_ORIGINAL, or ASTAR_GIVEN when the caller passed the A* lengths


def summarize(
    success: np.ndarray, ratios: np.ndarray, collided: np.ndarray, steps: np.ndarray
) -> dict[str, Any]:
    """The figures the paper reports (over all environments) plus a few diagnostics."""
    success = np.asarray(success, dtype=bool)
    n = int(success.size)
    ok = ratios[success]
    quartiles = np.percentile(ratios, [25, 50, 75]).tolist() if n else [math.nan] * 3
    return {
        "n": n,
        "n_success": int(success.sum()),
        "success_rate": float(success.mean()) if n else math.nan,
        "traj_astar_mean": float(np.mean(ratios)) if n else math.nan,
        "traj_astar_median": float(np.median(ratios)) if n else math.nan,
        "traj_astar_quartiles": [float(q) for q in quartiles],
        "traj_astar_mean_success": float(np.mean(ok)) if ok.size else math.nan,
        "traj_astar_median_success": float(np.median(ok)) if ok.size else math.nan,
        "n_collided": int(np.asarray(collided, dtype=bool).sum()),
        "steps_median_success": float(np.median(steps[success])) if ok.size else math.nan,
    }


def _resolve_policy(make_policy: Any, n: int) -> Any:
    # A BatchedPolicy has act(); anything else is a factory called with the number of robots.
    return make_policy if hasattr(make_policy, "act") else make_policy(n)


def run_experiment(
    envs: Sequence[Any],
    make_policy: Callable[[int], Any] | Any,
    sensors: SensorConfig,
    params: EpisodeParams,
    *,
    label: str,
    progress: ProgressCallback | None = None,
    record_trajectories: bool = True,
    astar_lengths_m: Sequence[float] | None = None,
) -> ExperimentRun:
    """Run one robot per environment as one batch; the outcomes, in environment order.

    `make_policy` is a BatchedPolicy or a factory called with the number of robots; `progress` is a
    `run_episodes` progress callback (None: silent); `astar_lengths_m` replaces the original A*.
    """
    from footbot_sim.episode import run_episodes
    from footbot_sim.policy import episode_params_for
    from footbot_sim.world import WorldBatch

    envs = list(envs)
    if not envs:
        raise ValueError(f"{label}: no environments to run")
    n = len(envs)
    if astar_lengths_m is None:
        from footbot_sim.astar import astar_original_m

        astar = np.array([astar_original_m(env) for env in envs], dtype=np.float64)
    else:
        astar = np.asarray(astar_lengths_m, dtype=np.float64)
        if astar.shape != (n,):
            raise ValueError(f"{label}: {astar.size} A* lengths for {n} environments")
    started = time.perf_counter()
    worlds = WorldBatch.from_environments(envs)
    policy = _resolve_policy(make_policy, n)
    applied = episode_params_for(policy, params)  # summary.json records what the episodes really used
    results = run_episodes(
        worlds,
        sensors,
        applied,
        policy,
        np.arange(n, dtype=np.int32),
        record_trajectories=record_trajectories,
        progress=progress,
    )
    wall_s = time.perf_counter() - started

    path_m = np.asarray(results.path_length_m, dtype=np.float64)
    ratios = traj_astar_ratio(path_m, astar)
    outcomes = [
        EnvOutcome(
            success=bool(results.success[i]),
            steps=int(results.steps[i]),
            path_m=float(path_m[i]),
            astar_m=float(astar[i]),
            ratio=float(ratios[i]),
            collided=bool(results.collided[i]),
        )
        for i in range(n)
    ]
    return ExperimentRun(
        label=label,
        envs=envs,
        outcomes=outcomes,
        trajectories=results.trajectories,
        final_distance_m=[float(d) for d in results.final_distance_m],
        params=applied,
        wall_s=wall_s,
        astar_convention=ASTAR_ORIGINAL if astar_lengths_m is None else ASTAR_GIVEN,
    )


def maze_set(envs: Sequence[Any]) -> str:
    """What a list of environments is, for titles: "48 mazes of kim209/envs", "3 generated mazes"."""
    sources = {Path(str(env.meta["source"])).parent for env in envs if "source" in getattr(env, "meta", {})}
    noun = "maze" if len(envs) == 1 else "mazes"
    if len(sources) == 1:
        directory = sources.pop()
        return f"{len(envs)} {noun} of {directory.parent.name}/{directory.name}"
    if all("generator" in getattr(env, "meta", {}) for env in envs):
        return f"{len(envs)} generated {noun}"
    return f"{len(envs)} environments"
