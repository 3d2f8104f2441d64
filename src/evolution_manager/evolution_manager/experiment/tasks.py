"""The two experiments of the paper as tasks: which trials a generation runs and how they are scored.

A task is plain data (its fields travel in work items; a worker rebuilds a generation's trials from the
seed): `trials(generation)` gives the `TrialSet` that every genome of that generation runs,
`simulate(genomes, trials)` runs one robot per (genome, trial) pair in one batch, and
`score(outcomes, trials)` turns the outcomes into per-trial fitness. Simulator and network imports are
lazy: building a task costs nothing.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
from footbot_sim.constants import MAX_WHEEL_CM_S, TICKS_PER_S
from footbot_sim.metrics import traj_astar_ratio
from neatgru_controller.genome import Genome
from neatgru_controller.task_io import TaskIO, task_io

from evolution_manager.experiment.fitness import aggregate_trials, bearing_fitness, no_bearing_fitness

TRAINING_RADIUS_M = 0.32  # facts §7
TEST_RADIUS_M = 1.0
BEARING_TRIALS = 10
BEARING_TICKS = 3000  # 300 s at 10 Hz
NO_BEARING_TICKS = 800  # 80 s
NO_BEARING_YAWS = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2, 5 * math.pi / 4)  # facts §4, runs use 5
NO_BEARING_ARENA_M = 10.0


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

    # Inline trials travel to workers as environment JSON (a toy task may keep plain dicts).
    raw_environments = False
    # trials(g) depends on the fields alone: a worker rebuilds a generation's trials from g.
    rebuilds_trials = True

    @property
    def io(self) -> TaskIO:
        """The controller I/O of the experiment (sensors, inputs, outputs)."""
        return task_io(self.experiment)

    # ---- trials --------------------------------------------------------------------------------------
    def environment_seed(self, generation: int, trial: int) -> int:
        """Seed of trial `trial` of `generation`: derived from the run seed only (deterministic)."""
        sequence = np.random.SeedSequence([int(self.seed), int(generation), int(trial), 0x6E6176])
        return int(sequence.generate_state(1, dtype=np.uint32)[0])

    def trials(self, generation: int, *, with_astar: bool = True) -> TrialSet:
        """The trials every genome of `generation` runs (deterministic given seed and generation).

        `with_astar=False` skips the A* lengths (NaN), which only scoring needs: what a worker rebuilds.
        """
        if self.experiment == "bearing":
            return self._bearing_trials(generation, with_astar)
        return self._no_bearing_trials

    def _bearing_trials(self, generation: int, with_astar: bool) -> TrialSet:
        from footbot_sim.astar import astar_original_m
        from footbot_sim.environment import generate_environment

        envs = [generate_environment(self.environment_seed(generation, t)) for t in range(self.n_trials)]
        # Only the original convention is needed (the fitness and the test metrics use it).
        if with_astar:
            astar = np.array([astar_original_m(env) for env in envs], dtype=np.float64)
        else:
            astar = np.full(self.n_trials, np.nan)
        return TrialSet(
            environments=envs,
            world_index=np.arange(self.n_trials, dtype=np.int32),
            start=np.array([env.start for env in envs], dtype=np.float64),
            astar_m=astar,
        )

    @cached_property
    def _no_bearing_trials(self) -> TrialSet:
        from footbot_sim.environment import empty_arena

        arena = empty_arena(NO_BEARING_ARENA_M)
        x, y, _ = arena.start
        yaws = [NO_BEARING_YAWS[t % len(NO_BEARING_YAWS)] for t in range(self.n_trials)]
        return TrialSet(
            environments=[arena],
            world_index=np.zeros(self.n_trials, dtype=np.int32),
            start=np.array([(x, y, yaw) for yaw in yaws], dtype=np.float64),
            astar_m=np.full(self.n_trials, np.nan),
        )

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
        )

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        """Per-trial fitness [n_genomes, n_trials]."""
        if self.experiment == "bearing":
            return bearing_fitness(
                outcomes.success, outcomes.collided, outcomes.path_length_m, trials.astar_m[None, :]
            )
        return no_bearing_fitness(outcomes.final_distance_m, outcomes.collided)

    def aggregate(self, per_trial: np.ndarray) -> np.ndarray:
        """One fitness per genome from the per-trial fitness (the task's aggregation)."""
        return aggregate_trials(per_trial, self.aggregation)


def no_bearing_environments() -> list[Any]:
    """The no-bearing trials as environments: the 10 m arena, one per start yaw (named yaw_<degrees>)."""
    from footbot_sim.environment import empty_arena

    arena = empty_arena(NO_BEARING_ARENA_M)
    x, y, _ = arena.start
    return [
        dataclasses.replace(arena, start=(x, y, yaw), name=f"yaw_{round(math.degrees(yaw))}")
        for yaw in NO_BEARING_YAWS
    ]


def default_time_limit_ticks(experiment: str) -> int:
    """The experiment's episode limit: 3000 ticks (300 s) bearing, 800 (80 s) no-bearing."""
    task_io(experiment)  # validates the name
    return BEARING_TICKS if experiment == "bearing" else NO_BEARING_TICKS


def make_task(
    experiment: str,
    seed: int,
    *,
    aggregation: str = "mean",
    n_trials: int | None = None,
    time_limit_s: float | None = None,
) -> Task:
    """The training set-up of an experiment (defaults: 10 trials x 300 s bearing, 5 x 80 s no-bearing)."""
    task_io(experiment)  # validates the name
    default_trials, default_ticks = (
        (BEARING_TRIALS, BEARING_TICKS)
        if experiment == "bearing"
        else (len(NO_BEARING_YAWS), NO_BEARING_TICKS)
    )
    trials = default_trials if n_trials is None else int(n_trials)
    if trials < 1:
        raise ValueError(f"trials: must be >= 1, got {trials}")
    ticks = default_ticks if time_limit_s is None else int(round(float(time_limit_s) * TICKS_PER_S))
    if ticks < 1:
        raise ValueError(f"time_limit_s: must be > 0, got {time_limit_s}")
    aggregate_trials(np.zeros((1, 1)), aggregation)  # validates the name
    return Task(
        experiment=experiment,
        seed=int(seed),
        n_trials=trials,
        time_limit_ticks=ticks,
        aggregation=aggregation,
    )


def simulate_genomes(
    genomes: Sequence[Genome],
    trials: TrialSet,
    *,
    experiment: str,
    success_radius_m: float,
    time_limit_ticks: int,
    max_wheel_cm_s: float | None = MAX_WHEEL_CM_S,
    record_trajectories: bool = False,
) -> Outcomes:
    """All (genome, trial) pairs as one batch: robot r = g * n_trials + t."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.episode import run_episodes
    from footbot_sim.world import WorldBatch
    from neatgru_controller.batched import compile_networks
    from neatgru_controller.policy import GenomePolicy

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
    policy = GenomePolicy(compile_networks(list(genomes)), net_index, experiment)
    results = run_episodes(
        worlds,
        task_io(experiment).sensor_config,
        params,
        policy,
        world_index,
        start=start,
        record_trajectories=record_trajectories,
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


def _astar_for(directory: Path, paths: list[Path], envs: list[Any]) -> np.ndarray:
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
