"""One genome (or I-Bug) on a list of test environments, through footbot_sim.experiment.run_experiment.

Both write the same files (summary.json, per_env.csv, trajectories/, grid.png), so a genome and I-Bug
compare line by line; the demo and the report's trajectory renders use these.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.experiment.tasks import BEARING_TICKS, TEST_RADIUS_M, TrialSet, sensor_config


def run_genome(
    genome: Any,
    task_io: str,
    trials: TrialSet,
    out_dir: Path,
    *,
    label: str,
    success_radius_m: float = TEST_RADIUS_M,
    time_limit_ticks: int = BEARING_TICKS,
) -> dict[str, Any]:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment
    from neatgru_controller.policy import GenomePolicy

    envs = _per_trial_environments(trials)
    preset = "EVOLVED_12" if task_io == "bearing" else "RANGE_ONLY"
    params = EpisodeParams(success_radius_m=success_radius_m, time_limit_ticks=time_limit_ticks)

    def make_policy(n: int) -> Any:
        return GenomePolicy.from_genomes([genome], np.zeros(n, dtype=np.int32), task_io)

    return run_experiment(
        envs,
        make_policy,
        sensor_config(preset),
        params,
        out_dir,
        label=label,
        progress=False,
        astar_lengths_m=_reference_lengths(trials, envs),
    )


def run_ibug(trials: TrialSet, out_dir: Path) -> dict[str, Any]:
    from ibug_controller.runner import run_ibug as run_ibug_envs

    return run_ibug_envs(
        _per_trial_environments(trials),
        out_dir,
        success_radius_m=TEST_RADIUS_M,
        time_limit_ticks=BEARING_TICKS,
        astar_lengths_m=list(trials.astar_m),
    )


def _reference_lengths(trials: TrialSet, envs: list[Any]) -> list[float]:
    """A* where known; the no-bearing arena has none, so its ratio uses the straight start-goal line."""
    lengths = []
    for astar, env in zip(trials.astar_m, envs, strict=True):
        straight = float(np.hypot(env.goal[0] - env.start[0], env.goal[1] - env.start[1]))
        lengths.append(float(astar) if np.isfinite(astar) else straight)
    return lengths


def _per_trial_environments(trials: TrialSet) -> list[Any]:
    """One environment per trial, its start pose set (the no-bearing trials share one arena)."""
    import dataclasses

    envs = []
    for t in range(trials.n_trials):
        env = trials.environments[int(trials.world_index[t])]
        start = tuple(float(v) for v in trials.start[t])
        if start != tuple(float(v) for v in env.start):
            env = dataclasses.replace(env, start=start, name=f"{env.name}_yaw{start[2]:.2f}")
        envs.append(env)
    return envs
