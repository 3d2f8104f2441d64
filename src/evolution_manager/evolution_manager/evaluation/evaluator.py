"""Evaluation behind one interface: `Evaluator.evaluate(genomes, task, generation) -> Evaluation`.

`evaluate` returns one `Evaluation`: the aggregated fitness per genome and the statistics behind it (the
outcomes, per-trial fitness, seconds, robot-steps). Objectives other than the task's fitness (novelty, a
size penalty) are computed from an Evaluation after it returns (`evaluation.objective`), never inside a
backend. Backends (the config option `backend`; `BACKENDS` maps each name to "module:Class", imported
when it is made, as the CLI's subcommand table):
- `inprocess`: every (genome, trial) robot in one batched call in this process (this module);
- `processes`: the genomes split into contiguous slices over worker processes (spawn context), one
  work item each (evaluation.processes; evolution_manager.evaluation.work: plain JSON-able dicts,
  rebuilt trials);
- `ros`: the same work items sent to ROS 2 worker nodes through
  `evolution_manager.ros.evaluation_client.RosEvaluationClient` (evaluation.ros_backend);
- `ray`: batches of genomes as Ray tasks on a local Ray or a cluster (evaluation.ray_evaluator).
The three that ship work items build on `evaluation.chunked.ChunkedEvaluator`. Results never depend on
the backend: each robot's episode depends only on its genome and trial.
"""

from __future__ import annotations

import importlib
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.experiment.tasks import Outcomes, SimOptions, Task, TrialSet

# backend name -> "module:Class" (the class takes `workers`, None = the cores)
BACKENDS: dict[str, str] = {
    "inprocess": "evolution_manager.evaluation.evaluator:InProcessEvaluator",
    "processes": "evolution_manager.evaluation.processes:ProcessEvaluator",
    "ros": "evolution_manager.evaluation.ros_backend:RosEvaluator",
    "ray": "evolution_manager.evaluation.ray_evaluator:RayEvaluator",
}
# `Task.simulate`'s defaults: the task's own radius and time limit, no trajectories (training).
TASK_OPTIONS: SimOptions = {"success_radius_m": None, "time_limit_ticks": None, "record_trajectories": False}


@dataclass(frozen=True, eq=False)
class Evaluation:
    """One generation's evaluation: the fitness per genome and what it was computed from.

    It reads as its fitness array where one is expected (`np.asarray(evaluation)`, iteration, `len`), so
    callers written for the former `evaluate() -> fitness` keep working.
    """

    fitness: np.ndarray  # float64 [n_genomes], the task's aggregate of `per_trial`
    outcomes: Outcomes  # [n_genomes, n_trials]
    per_trial: np.ndarray  # float64 [n_genomes, n_trials]
    seconds: float  # wall time of the evaluation
    robot_steps: int  # ticks simulated over all episodes

    @property
    def robot_steps_per_s(self) -> float:
        """Robot-steps simulated per second of the evaluation (0 when it took no time)."""
        return self.robot_steps / self.seconds if self.seconds > 0 else 0.0

    @property
    def successes(self) -> np.ndarray:
        """Trials reached per genome (int [n_genomes])."""
        return np.asarray(self.outcomes.success, dtype=bool).sum(axis=1)

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        return np.array(self.fitness, dtype=dtype, copy=True if copy else None)

    def __len__(self) -> int:
        return int(self.fitness.shape[0])

    def __iter__(self) -> Iterator[float]:
        return iter(self.fitness.tolist())


class Evaluator(ABC):
    """One evaluation backend; `evaluate` scores a generation, `run` returns raw outcomes."""

    name = "abstract"

    def evaluate(self, genomes: Sequence[Genome], task: Task, generation: int) -> Evaluation:
        """The generation's trials run and scored: aggregated fitness per genome, with its statistics."""
        started = time.perf_counter()
        outcomes_of, trials = self._start_generation(genomes, task, generation)
        outcomes = outcomes_of()
        per_trial = task.score(outcomes, trials)
        fitness = np.asarray(task.aggregate(per_trial), dtype=np.float64)
        seconds = time.perf_counter() - started
        return Evaluation(fitness, outcomes, per_trial, seconds, outcomes.robot_steps)

    def run(
        self,
        genomes: Sequence[Genome],
        task: Task,
        trials: TrialSet,
        *,
        success_radius_m: float | None = None,
        time_limit_ticks: int | None = None,
        record_trajectories: bool = False,
    ) -> Outcomes:
        """Raw outcomes of every (genome, trial) pair."""
        options: SimOptions = {
            "success_radius_m": success_radius_m,
            "time_limit_ticks": time_limit_ticks,
            "record_trajectories": record_trajectories,
        }
        return self._run(genomes, task, trials, options)

    @abstractmethod
    def _run(self, genomes: Sequence[Genome], task: Task, trials: TrialSet, options: SimOptions) -> Outcomes:
        """What a backend implements: `run` with its keyword options gathered, to pass on unchanged."""

    def _start_generation(
        self, genomes: Sequence[Genome], task: Task, generation: int
    ) -> tuple[Callable[[], Outcomes], TrialSet]:
        """Start simulating a generation: (a call that waits for the outcomes, the trials to score with)."""
        trials = task.trials(generation)
        return (lambda: self._run(genomes, task, trials, TASK_OPTIONS)), trials

    def close(self) -> None:
        """Release workers (nothing to release for the in-process backend)."""
        return None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InProcessEvaluator(Evaluator):
    """Every (genome, trial) robot in one batched call in this process."""

    name = "inprocess"

    def _run(self, genomes: Sequence[Genome], task: Task, trials: TrialSet, options: SimOptions) -> Outcomes:
        return task.simulate(list(genomes), trials, **options)


def backend_class(backend: str) -> type[Evaluator]:
    """The Evaluator class of a backend name (BACKENDS), imported now (Ray, ROS load only when used)."""
    try:
        module_name, _, class_name = BACKENDS[backend].partition(":")
    except KeyError:
        expected = ", ".join(BACKENDS)
        raise ValueError(f"backend: unknown value {backend!r} (expected one of {expected})") from None
    cls: type[Evaluator] = getattr(importlib.import_module(module_name), class_name)
    return cls


def make_evaluator(backend: str, workers: int | None = None) -> Evaluator:
    """The backend `backend` (one of BACKENDS) with `workers` processes / nodes (None: the cores)."""
    cls = backend_class(backend)
    return cls() if cls is InProcessEvaluator else cls(workers)  # type: ignore[call-arg]
