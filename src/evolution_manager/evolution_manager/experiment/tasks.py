"""An experiment's training set-up as a task: which trials a generation runs and how they are scored.

A task is plain data (its fields travel in work items; a worker rebuilds a generation's trials from the
seed): `trials(generation)` gives the `TrialSet` that every genome of that generation runs,
`simulate(genomes, trials)` runs one robot per (genome, trial) pair in one batch, and
`score(outcomes, trials)` turns the outcomes into per-trial fitness. What differs between experiments
(trials, fitness, I/O) is the experiment object's (`experiment.base.Experiment`, found by name in
`experiment.registry`), and how a genome drives a robot is the controller's (`experiment.controller`):
the task only names them. Simulator and network imports are lazy:
building a task costs nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from footbot_sim.constants import MAX_WHEEL_CM_S, TICKS_PER_S
from footbot_sim.metrics import traj_astar_ratio
from neatgru_controller.genome import Genome
from neatgru_controller.task_io import TaskIO

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.bearing import BEARING_TICKS, BEARING_TRIALS
from evolution_manager.experiment.controller import DEFAULT_CONTROLLER, Controller, get_controller
from evolution_manager.experiment.fitness import aggregate_trials, bearing_fitness
from evolution_manager.experiment.no_bearing import (
    NO_BEARING_ARENA_M,
    NO_BEARING_TICKS,
    NO_BEARING_YAWS,
    no_bearing_environments,
)
from evolution_manager.experiment.registry import get_experiment
from evolution_manager.experiment.trials import Outcomes, SimOptions, TrialSet, trial_seed

if TYPE_CHECKING:
    from footbot_sim.environment import Environment

TRAINING_RADIUS_M = 0.32  # facts §7
TEST_RADIUS_M = 1.0
TEST_TIME_LIMIT_TICKS = BEARING_TICKS  # the test protocol: 1 m and 300 s whatever the training set-up

__all__ = [  # the names of the former one-module tasks that callers import from here
    "BEARING_TICKS",
    "BEARING_TRIALS",
    "NO_BEARING_ARENA_M",
    "NO_BEARING_TICKS",
    "NO_BEARING_YAWS",
    "Outcomes",
    "SimOptions",
    "TEST_RADIUS_M",
    "TEST_TIME_LIMIT_TICKS",
    "TRAINING_RADIUS_M",
    "Task",
    "TrialSet",
    "default_test_envs_dir",
    "default_time_limit_ticks",
    "ibug_metrics",
    "load_test_set",
    "make_task",
    "no_bearing_environments",
    "shared_dir",
    "simulate_genomes",
]


@dataclass(frozen=True)
class Task:
    """One experiment's training set-up; see `make_task`."""

    experiment: str
    seed: int
    n_trials: int
    time_limit_ticks: int
    success_radius_m: float = TRAINING_RADIUS_M
    aggregation: str = "mean"
    max_wheel_cm_s: float | None = MAX_WHEEL_CM_S
    extra: dict[str, Any] = field(default_factory=dict)
    controller: str = DEFAULT_CONTROLLER  # how a genome drives a robot (experiment.controller)

    # Inline trials travel to workers as environment JSON (a toy task may keep plain dicts).
    raw_environments = False
    # trials(g) depends on the fields alone: a worker rebuilds a generation's trials from g.
    rebuilds_trials = True

    @property
    def spec(self) -> Experiment:
        """The experiment object this task names (experiment.registry)."""
        return get_experiment(self.experiment)

    @property
    def io(self) -> TaskIO:
        """The controller I/O of the experiment (sensors, inputs, outputs)."""
        return self.spec.io

    # ---- trials --------------------------------------------------------------------------------------
    def environment_seed(self, generation: int, trial: int) -> int:
        """Seed of trial `trial` of `generation`: derived from the run seed only (deterministic)."""
        return trial_seed(self.seed, generation, trial)

    def trials(self, generation: int, *, with_astar: bool = True) -> TrialSet:
        """The trials every genome of `generation` runs (deterministic given seed and generation).

        `with_astar=False` skips the A* lengths (NaN), which only scoring needs: what a worker rebuilds.
        """
        return self.spec.trials(self, generation, with_astar=with_astar)

    # ---- simulation and scoring ----------------------------------------------------------------------
    def simulate(
        self,
        genomes: Sequence[Genome],
        trials: TrialSet,
        *,
        success_radius_m: float | None = None,
        time_limit_ticks: int | None = None,
        record_trajectories: bool = False,
    ) -> Outcomes:
        """Overrides (radius, limit) serve test-set runs: 1 m and 300 s whatever the training set-up."""
        return self._simulate_batch(
            genomes,
            trials,
            self.success_radius_m if success_radius_m is None else success_radius_m,
            self.time_limit_ticks if time_limit_ticks is None else int(time_limit_ticks),
            record_trajectories,
        )

    def _simulate_batch(
        self, genomes: Sequence[Genome], trials: TrialSet, radius_m: float, limit_ticks: int, record: bool
    ) -> Outcomes:
        """`simulate` with the overrides resolved; the one hook a fake task replaces."""
        return simulate_genomes(
            genomes,
            trials,
            experiment=self.experiment,
            success_radius_m=radius_m,
            time_limit_ticks=limit_ticks,
            max_wheel_cm_s=self.max_wheel_cm_s,
            record_trajectories=record,
            controller=self.controller,
        )

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        """Per-trial fitness [n_genomes, n_trials]."""
        return self.spec.score(outcomes, trials)

    def aggregate(self, per_trial: np.ndarray) -> np.ndarray:
        """One fitness per genome from the per-trial fitness (the task's aggregation)."""
        return aggregate_trials(per_trial, self.aggregation)


def default_time_limit_ticks(experiment: str | Experiment) -> int:
    """The experiment's episode limit: 3000 ticks (300 s) bearing, 800 (80 s) no-bearing."""
    return get_experiment(experiment).time_limit_ticks


def make_task(
    experiment: str | Experiment,
    seed: int,
    *,
    aggregation: str = "mean",
    n_trials: int | None = None,
    time_limit_s: float | None = None,
    controller: str | Controller | None = None,
) -> Task:
    """The training set-up of an experiment (defaults: its own, 10 trials x 300 s bearing, 5 x 80 s
    no-bearing); `experiment` is a registered name or an Experiment (registered by this call), and
    `controller` likewise a Controller or its name (None: `network`, the experiment's own)."""
    spec = get_experiment(experiment)
    controller_name = get_controller(controller).name
    default_trials, default_ticks = spec.trials_per_generation, spec.time_limit_ticks
    trials = default_trials if n_trials is None else int(n_trials)
    if trials < 1:
        raise ValueError(f"trials: must be >= 1, got {trials}")
    ticks = default_ticks if time_limit_s is None else int(round(float(time_limit_s) * TICKS_PER_S))
    if ticks < 1:
        raise ValueError(f"time_limit_s: must be > 0, got {time_limit_s}")
    aggregate_trials(np.zeros((1, 1)), aggregation)  # validates the name
    return Task(
        experiment=spec.name,
        seed=int(seed),
        n_trials=trials,
        time_limit_ticks=ticks,
        aggregation=aggregation,
        controller=controller_name,
    )


def simulate_genomes(
    genomes: Sequence[Genome],
    trials: TrialSet,
    *,
    experiment: str | Experiment,
    success_radius_m: float,
    time_limit_ticks: int,
    max_wheel_cm_s: float | None = MAX_WHEEL_CM_S,
    record_trajectories: bool = False,
    path: str | None = None,
    controller: str | Controller | None = None,
) -> Outcomes:
    """All (genome, trial) pairs as one batch: robot r = g * n_trials + t, driven by `controller`
    (`experiment.controller`; None: the experiment's own, `Experiment.make_policy`) through its sensors.

    `path` picks the episode driver (`neatgru_controller.episodes`: "episode", the whole-episode kernel,
    or "per-tick"; None = `default_episode_path()`): both give the same outcomes, bit for bit.
    """
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.world import WorldBatch
    from neatgru_controller.episodes import run_genome_episodes

    spec = get_experiment(experiment)

    n_genomes, n_trials = len(genomes), trials.n_trials
    if n_genomes == 0:
        empty = np.zeros((0, n_trials))
        return Outcomes(empty.astype(bool), empty.astype(bool), empty.astype(np.int32), empty, empty)
    worlds = WorldBatch.from_environments(list(trials.environments))
    params = EpisodeParams(
        success_radius_m=success_radius_m, time_limit_ticks=time_limit_ticks, max_wheel_cm_s=max_wheel_cm_s
    )
    net_index = np.repeat(np.arange(n_genomes, dtype=np.int32), n_trials)
    world_index = np.tile(trials.world_index.astype(np.int32), n_genomes)
    start = np.tile(trials.start, (n_genomes, 1))
    policy = get_controller(controller).make_policy(spec, list(genomes), net_index)
    results = run_genome_episodes(
        worlds,
        spec.io.sensor_config,
        params,
        policy,
        world_index,
        start=start,
        record_trajectories=record_trajectories,
        path=path,
    )
    shape = (n_genomes, n_trials)
    trajectories = None
    if record_trajectories and results.trajectories is not None:
        flat = list(results.trajectories)
        trajectories = [flat[g * n_trials : (g + 1) * n_trials] for g in range(n_genomes)]
    return Outcomes(
        success=np.asarray(results.success, dtype=bool).reshape(shape),
        collided=np.asarray(results.collided, dtype=bool).reshape(shape),
        steps=np.asarray(results.steps, dtype=np.int32).reshape(shape),
        path_length_m=np.asarray(results.path_length_m, dtype=np.float64).reshape(shape),
        final_distance_m=np.asarray(results.final_distance_m, dtype=np.float64).reshape(shape),
        trajectories=trajectories,
    )


# ---- the test set ---------------------------------------------------------------------------------------
def shared_dir() -> Path:
    """$NEATNAV_SHARED, else ../shared next to the repository (the CI layout): datasets and genomes."""
    import os

    shared = os.environ.get("NEATNAV_SHARED")
    # parents: experiment/, evolution_manager/, src/evolution_manager/, src/, the repository
    return Path(shared) if shared else Path(__file__).resolve().parents[5] / "shared"


def default_test_envs_dir() -> Path:
    """<shared>/datasets/kim209/envs (see shared_dir)."""
    return shared_dir() / "datasets" / "kim209" / "envs"


def _env_number(path: Path) -> int | None:
    digits = "".join(ch for ch in path.stem.rsplit("_", 1)[-1] if ch.isdigit())
    return int(digits) if digits and path.stem.rsplit("_", 1)[-1].isdigit() else None


def load_test_set(directory: Path, limit: int | None = None) -> TrialSet:
    """Test environments (PNG or JSON) in natural order; A* from `../astar_lengths.txt` when present."""
    from footbot_sim.environment import load_environment
    from footbot_sim.envset import environment_files

    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"test environments: directory {directory} does not exist")
    # The same listing and natural order as `neatnav ibug` / `neatnav evaluate` (rand_env_2 before _10).
    paths = environment_files([directory])
    if limit is not None:
        paths = paths[: int(limit)]
    envs = [load_environment(p) for p in paths]
    astar = _astar_for(directory, paths, envs)
    return TrialSet(
        environments=envs,
        world_index=np.arange(len(envs), dtype=np.int32),
        start=np.array([e.start for e in envs], dtype=np.float64),
        astar_m=astar,
    )


def _astar_for(directory: Path, paths: list[Path], envs: list[Environment]) -> np.ndarray:
    table_path = directory.parent / "astar_lengths.txt"
    table: list[float] = []
    if table_path.exists():
        for line_no, line in enumerate(table_path.read_text().splitlines(), start=1):
            try:
                table.append(float(line.split()[0]))
            except (IndexError, ValueError):
                raise ValueError(
                    f"{table_path}: line {line_no}: expected an A* length, got {line!r}"
                ) from None
    values = []
    for path, env in zip(paths, envs, strict=True):
        number = _env_number(path)
        if table and number is not None and 1 <= number <= len(table):
            values.append(table[number - 1])  # the file's line = environment number (facts §6)
        else:
            from footbot_sim.astar import astar_original_m

            values.append(float(astar_original_m(env)))
    return np.array(values, dtype=np.float64)


def ibug_metrics(outcomes: Outcomes, trials: TrialSet) -> dict[str, np.ndarray]:
    """The I-Bug metrics per genome, over all environments (failures included, as facts §7 / I-Bug do)."""
    astar = trials.astar_m[None, :]
    ratio = traj_astar_ratio(outcomes.path_length_m, astar)
    fitness = bearing_fitness(outcomes.success, outcomes.collided, outcomes.path_length_m, astar)
    return {
        "finishes": outcomes.success.sum(axis=1),
        "success_rate": outcomes.success.mean(axis=1),
        "traj_astar_mean": ratio.mean(axis=1),
        "traj_astar_median": np.median(ratio, axis=1),
        "mean_fitness": fitness.mean(axis=1),
        "crashes": outcomes.collided.sum(axis=1),
    }
