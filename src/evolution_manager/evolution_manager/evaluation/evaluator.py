"""Evaluation behind one interface: `Evaluator.evaluate(genomes, task, generation) -> fitness`.

Backends (the config option `backend`):
- `inprocess`: every (genome, trial) robot in one batched call in this process;
- `processes`: the genomes split into contiguous slices over worker processes (spawn context), one
  work item each (evolution_manager.evaluation.work: plain JSON-able dicts, rebuilt trials);
- `ros`: the same work items sent to ROS 2 worker nodes through
  `evolution_manager.ros.evaluation_client.RosEvaluationClient` (owned by the ROS engineer), which
  provides `RosEvaluationClient(workers: int)`, `.run(requests: list[dict]) -> list[dict]` (replies of
  `work.run_work`, in request order) and `.close()`;
- `ray`: batches of genomes as Ray tasks on a local Ray or a cluster (evaluation/ray_evaluator.py).
Results never depend on the backend: each robot's episode depends only on its genome and trial.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.evaluation.lifeline import die_with_parent
from evolution_manager.evaluation.work import decode_outcomes, encode_trial_source, run_work, work_item
from evolution_manager.experiment.tasks import Outcomes, SimOptions, Task, TrialSet

BACKENDS = ("inprocess", "processes", "ros", "ray")
# `Task.simulate`'s defaults: the task's own radius and time limit, no trajectories (training).
TASK_OPTIONS: SimOptions = {"success_radius_m": None, "time_limit_ticks": None, "record_trajectories": False}


@dataclass
class EvaluationInfo:
    """What the last `evaluate` did (for logs and statistics)."""

    outcomes: Outcomes
    per_trial: np.ndarray  # [n_genomes, n_trials]
    seconds: float
    robot_steps: int

    @property
    def robot_steps_per_s(self) -> float:
        """Robot-steps simulated per second of the evaluation (0 when it took no time)."""
        return self.robot_steps / self.seconds if self.seconds > 0 else 0.0


class Evaluator(ABC):
    """One evaluation backend; `evaluate` scores a generation, `run` returns raw outcomes."""

    name = "abstract"

    def __init__(self) -> None:
        self.last: EvaluationInfo | None = None

    def evaluate(self, genomes: Sequence[Genome], task: Task, generation: int) -> np.ndarray:
        """Aggregated fitness per genome on the generation's trials."""
        started = time.perf_counter()
        outcomes_of, trials = self._start_generation(genomes, task, generation)
        outcomes = outcomes_of()
        per_trial = task.score(outcomes, trials)
        self.last = EvaluationInfo(outcomes, per_trial, time.perf_counter() - started, outcomes.robot_steps)
        return task.aggregate(per_trial)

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


def split_evenly(n_items: int, n_parts: int) -> list[tuple[int, int]]:
    """Contiguous [start, stop) slices, sizes differing by at most one, no empty slice."""
    n_parts = max(1, min(n_parts, n_items))
    bounds = np.linspace(0, n_items, n_parts + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


class _ChunkedEvaluator(Evaluator):
    """Shared logic of the backends that ship work items (evaluation.work) to workers."""

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.workers = max(1, int(workers))

    def _start_generation(
        self, genomes: Sequence[Genome], task: Task, generation: int
    ) -> tuple[Callable[[], Outcomes], TrialSet]:
        if not task.rebuilds_trials or not genomes:
            return super()._start_generation(genomes, task, generation)
        # The workers rebuild the generation's mazes from its number; this process builds its own copy
        # (with the A* lengths that scoring needs) while they simulate.
        outcomes_of = self._start(genomes, task, encode_trial_source(generation), TASK_OPTIONS)
        return outcomes_of, task.trials(generation)

    def _run(self, genomes: Sequence[Genome], task: Task, trials: TrialSet, options: SimOptions) -> Outcomes:
        if not genomes:
            return InProcessEvaluator().run([], task, trials)
        return self._start(genomes, task, encode_trial_source(trials), options)()

    def _start(
        self, genomes: Sequence[Genome], task: Task, source: dict[str, Any], options: SimOptions
    ) -> Callable[[], Outcomes]:
        # The trial source is encoded once: every worker runs the same trials.
        slices = split_evenly(len(genomes), self.workers)
        requests = [work_item(task, source, genomes[a:b], options) for a, b in slices]
        replies_of = self._submit(requests)
        return lambda: Outcomes.concatenate([decode_outcomes(reply) for reply in replies_of()])

    @abstractmethod
    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        """Send the work items; a call that returns their replies in request order (waiting for them)."""


class ProcessEvaluator(_ChunkedEvaluator):
    """Contiguous genome slices over spawned worker processes, one work item each."""

    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        super().__init__(workers or os.cpu_count() or 2)
        self._pool: ProcessPoolExecutor | None = None

    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        if self._pool is None:
            # spawn: no forked copy of the parent's numba/threads state, same behaviour on every OS.
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=die_with_parent,  # no orphans when this process is killed
                initargs=(os.getpid(),),
            )
        futures = [self._pool.submit(run_work, request) for request in requests]
        return lambda: [future.result() for future in futures]

    def close(self) -> None:
        """Shut the worker processes down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class RosEvaluator(_ChunkedEvaluator):
    """Work items sent to ROS 2 `sim_worker_node`s through the evaluation client."""

    name = "ros"

    def __init__(self, workers: int | None = None, threads: int | None = None) -> None:
        super().__init__(workers or os.cpu_count() or 2)
        try:
            from evolution_manager.ros.evaluation_client import RosEvaluationClient
        except ImportError as exc:
            raise ValueError(f"backend 'ros': the ROS 2 evaluation client is not available ({exc})") from None
        # threads: numba threads per spawned worker (None: the cores shared out among the workers). The
        # client contract is RosEvaluationClient(workers); `threads` is passed only when asked for.
        if threads is None:
            self._client = RosEvaluationClient(workers=self.workers)
        else:
            self._client = RosEvaluationClient(workers=self.workers, threads=threads)

    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        replies = list(self._client.run(requests))  # the client spins until every batch is answered
        return lambda: replies

    def close(self) -> None:
        """Stop the client (and the workers it spawned)."""
        self._client.close()


def make_evaluator(backend: str, workers: int | None = None) -> Evaluator:
    """The backend `backend` (one of BACKENDS) with `workers` processes / nodes (None: the cores)."""
    if backend == "inprocess":
        return InProcessEvaluator()
    if backend == "processes":
        return ProcessEvaluator(workers)
    if backend == "ros":
        return RosEvaluator(workers)
    if backend == "ray":
        # Imported by name: ray_evaluator builds on this module, and Ray is loaded only when it is used.
        ray_evaluator = importlib.import_module("evolution_manager.evaluation.ray_evaluator")
        return ray_evaluator.RayEvaluator(workers)
    raise ValueError(f"backend: unknown value {backend!r} (expected one of {', '.join(BACKENDS)})")
