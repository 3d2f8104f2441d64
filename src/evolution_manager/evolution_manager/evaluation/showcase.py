"""One genome (or I-Bug) on a list of test environments: footbot_sim.experiment.run_experiment, then the
shared experiment files (footbot_sim.experiment_io.write_experiment_run).

Both write the same files (summary.json, per_env.csv, trajectories/, grid.png), so a genome and I-Bug
compare line by line; the demo and the report's trajectory renders use these.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.controller import Controller, get_controller
from evolution_manager.experiment.registry import get_experiment
from evolution_manager.experiment.tasks import TEST_RADIUS_M, TEST_TIME_LIMIT_TICKS, TrialSet

if TYPE_CHECKING:
    from footbot_sim.environment import Environment
    from footbot_sim.policy import BatchedPolicy


def run_genome(
    genome: Genome,
    experiment: str | Experiment,
    trials: TrialSet,
    out_dir: Path,
    *,
    label: str,
    success_radius_m: float = TEST_RADIUS_M,
    time_limit_ticks: int = TEST_TIME_LIMIT_TICKS,
    render: bool = True,
    write_trajectories: bool = True,
    grid_title: str | None = None,
    controller: str | Controller | None = None,
) -> dict[str, Any]:
    """`genome` on one environment per trial, driven by `controller` (None: the experiment's own);
    `render`/`write_trajectories` off = summary and per_env only."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment
    from footbot_sim.experiment_io import write_experiment_run

    envs = _per_trial_environments(trials)
    spec, drive = get_experiment(experiment), get_controller(controller)
    io = spec.io
    params = EpisodeParams(
        success_radius_m=success_radius_m, time_limit_ticks=time_limit_ticks, max_wheel_cm_s=io.max_wheel_cm_s
    )

    def make_policy(n: int) -> BatchedPolicy:
        return drive.make_policy(spec, [genome], np.zeros(n, dtype=np.int32))

    run = run_experiment(
        envs,
        make_policy,
        io.sensor_config,
        params,
        label=label,
        record_trajectories=render or write_trajectories,
        astar_lengths_m=_reference_lengths(trials, envs),
    )
    return write_experiment_run(
        out_dir, run, render=render, write_trajectories=write_trajectories, grid_title=grid_title
    )


def run_ibug(
    trials: TrialSet, out_dir: Path, *, render: bool = True, write_trajectories: bool = True
) -> dict[str, Any]:
    """I-Bug 2 on the trial environments (1 m, 300 s), the same files as `run_genome`."""
    from ibug_controller.runner import run_ibug as run_ibug_envs

    return run_ibug_envs(
        _per_trial_environments(trials),
        out_dir,
        success_radius_m=TEST_RADIUS_M,
        time_limit_ticks=TEST_TIME_LIMIT_TICKS,
        astar_lengths_m=list(trials.astar_m),
        render=render,
        write_trajectories=write_trajectories,
        label="I-Bug 2",
    )


def _reference_lengths(trials: TrialSet, envs: list[Environment]) -> list[float]:
    """A* where known; the no-bearing arena has none, so its ratio uses the straight start-goal line."""
    lengths = []
    for astar, env in zip(trials.astar_m, envs, strict=True):
        straight = float(np.hypot(env.goal[0] - env.start[0], env.goal[1] - env.start[1]))
        lengths.append(float(astar) if np.isfinite(astar) else straight)
    return lengths


def _per_trial_environments(trials: TrialSet) -> list[Environment]:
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


def run_genomes(
    genomes: Sequence[Genome],
    names: list[str],
    sources: list[str],
    experiment: str | Experiment,
    envs: list[Environment],
    out_dir: Path,
    *,
    success_radius_m: float,
    time_limit_ticks: int,
    astar_lengths_m: list[float],
    write_trajectories: bool = True,
    render: bool = True,
    progress: bool = False,
    controller: str | Controller | None = None,
) -> list[tuple[str, dict[str, Any]]]:
    """Every genome on every environment as one batch (robot r = g * n_envs + e), each driven by
    `controller` (None: the experiment's own): `neatnav evaluate`.

    Each genome writes its experiment files into `out_dir/<name>/`, however many there are (with several,
    the batch's wall time in s is `batch_wall_s`), plus what the experiment adds
    (`Experiment.evaluation_summary`: the no-bearing fitness per trial). Returns (name, summary) per
    genome, in order.
    """
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment
    from footbot_sim.experiment_io import write_experiment_files
    from footbot_sim.progress import ProgressBar

    spec = get_experiment(experiment)
    io = spec.io
    params = EpisodeParams(
        success_radius_m=success_radius_m, time_limit_ticks=time_limit_ticks, max_wheel_cm_s=io.max_wheel_cm_s
    )
    n_envs = len(envs)
    net_index = np.repeat(np.arange(len(genomes), dtype=np.int32), n_envs)
    policy = get_controller(controller).make_policy(spec, genomes, net_index)
    single = len(genomes) == 1
    extra = {"experiment": spec.name, "sensors": io.sensors.upper()}
    label = names[0] if single else f"{len(genomes)} genomes"
    bar = ProgressBar(n_envs * len(genomes), label) if progress else None
    batch = run_experiment(
        envs * len(genomes),
        policy,
        io.sensor_config,
        params,
        label=label,
        progress=bar,
        record_trajectories=write_trajectories or render,
        astar_lengths_m=list(astar_lengths_m) * len(genomes),
    )
    if bar is not None:
        bar.close()
    summaries = []
    for g, name in enumerate(names):
        robots = slice(g * n_envs, (g + 1) * n_envs)
        outcomes, final = batch.outcomes[robots], batch.final_distance_m[robots]
        info: dict[str, Any] = {"genome": sources[g], "final_distance_m": final}
        collided = np.array([outcome.collided for outcome in outcomes])
        info.update(spec.evaluation_summary(np.asarray(final, dtype=np.float64), collided))
        if not single:
            info["batch_wall_s"] = batch.wall_s  # the whole batch's time, all genomes together
        trajectories = batch.trajectories
        written = write_experiment_files(
            out_dir / name,  # the same layout whatever the genome count: OUT/<name>/ + OUT/genomes.csv
            envs,
            [outcome.as_dict() for outcome in outcomes],
            trajectories[robots] if trajectories is not None else None,
            label=name,
            params=params,
            wall_s=batch.wall_s if single else None,
            astar_convention=batch.astar_convention,
            extra_summary={**extra, **info},
            write_trajectories=write_trajectories,
            render=render,
        )
        summaries.append((name, {k: v for k, v in written.items() if k not in ("per_env", "trajectories")}))
    return summaries
