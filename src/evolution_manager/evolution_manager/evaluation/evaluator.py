"""Evaluation behind one interface: `Evaluator.evaluate(genomes, task, generation) -> fitness`.

Backends (the config option `backend`):
- `inprocess`: every (genome, trial) robot in one batched call in this process;
- `processes`: the genomes split into contiguous slices over worker processes (spawn context); work
  and results travel as JSON text (evolution_manager.evaluation.work), never as pickled user files;
- `ros`: the same JSON work items sent to ROS 2 worker nodes through
  `evolution_manager.ros.evaluation_client.RosEvaluationClient` (owned by the ROS engineer), which
  must provide `RosEvaluationClient(workers: int)`, `.run(requests: list[str]) -> list[str]` (replies of
  `work.run_work_json`, in request order) and `.close()`.
Results never depend on the backend: each robot's episode depends only on its genome and trial.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from abc import ABC, abstractmethod
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from evolution_manager.evaluation.work import decode_outcomes, encode_work, run_work_json
from evolution_manager.experiment.tasks import Outcomes, SimOptions, TrialSet

BACKENDS = ("inprocess", "processes", "ros")


@dataclass
class EvaluationInfo:
    """What the last `evaluate` did (for logs and statistics)."""

    outcomes: Outcomes
    per_trial: np.ndarray  # [n_genomes, n_trials]
    seconds: float
    robot_steps: int

    @property
    def robot_steps_per_s(self) -> float:
        return self.robot_steps / self.seconds if self.seconds > 0 else 0.0


class Evaluator(ABC):
    name = "abstract"

    def __init__(self) -> None:
        self.last: EvaluationInfo | None = None

    def evaluate(self, genomes: list[Any], task: Any, generation: int) -> np.ndarray:
        """Aggregated fitness per genome on the generation's trials."""
        started = time.perf_counter()
        trials = task.trials(generation)
        outcomes = self.run(genomes, task, trials)
        per_trial = task.score(outcomes, trials)
        self.last = EvaluationInfo(outcomes, per_trial, time.perf_counter() - started, outcomes.robot_steps)
        return task.aggregate(per_trial)

    def run(
        self,
        genomes: list[Any],
        task: Any,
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
    def _run(self, genomes: list[Any], task: Any, trials: TrialSet, options: SimOptions) -> Outcomes:
        """What a backend implements: `run` with its keyword options gathered, to pass on unchanged."""

    def close(self) -> None:
        """Release workers (nothing to release for the in-process backend)."""
        return None

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InProcessEvaluator(Evaluator):
    name = "inprocess"

    def _run(self, genomes: list[Any], task: Any, trials: TrialSet, options: SimOptions) -> Outcomes:
        return task.simulate(list(genomes), trials, **options)


def split_evenly(n_items: int, n_parts: int) -> list[tuple[int, int]]:
    """Contiguous [start, stop) slices, sizes differing by at most one, no empty slice."""
    n_parts = max(1, min(n_parts, n_items))
    bounds = np.linspace(0, n_items, n_parts + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


class _ChunkedEvaluator(Evaluator):
    """Shared logic of the backends that ship JSON work items to workers."""

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.workers = max(1, int(workers))

    def _run(self, genomes: list[Any], task: Any, trials: TrialSet, options: SimOptions) -> Outcomes:
        slices = split_evenly(len(genomes), self.workers)
        if not slices:
            return InProcessEvaluator().run([], task, trials)
        requests = [encode_work(task, trials, genomes[a:b], **options) for a, b in slices]
        return Outcomes.concatenate([decode_outcomes(reply) for reply in self._dispatch(requests)])

    @abstractmethod
    def _dispatch(self, requests: list[str]) -> list[str]:
        """Replies in request order."""


class ProcessEvaluator(_ChunkedEvaluator):
    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        super().__init__(workers or os.cpu_count() or 2)
        self._pool: ProcessPoolExecutor | None = None

    def _dispatch(self, requests: list[str]) -> list[str]:
        if self._pool is None:
            # spawn: no forked copy of the parent's numba/threads state, same behaviour on every OS.
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn")
            )
        return list(self._pool.map(run_work_json, requests))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


class RosEvaluator(_ChunkedEvaluator):
    name = "ros"

    def __init__(self, workers: int | None = None, threads: int | None = None) -> None:
        super().__init__(workers or os.cpu_count() or 2)
        try:
            from evolution_manager.ros.evaluation_client import RosEvaluationClient
        except ImportError as exc:
            raise ValueError(f"backend 'ros': the ROS 2 evaluation client is not available ({exc})") from None
        # threads: numba threads per spawned worker (None: the cores shared out among the workers).
        extra = {} if threads is None else {"threads": threads}
        self._client = RosEvaluationClient(workers=self.workers, **extra)

    def _dispatch(self, requests: list[str]) -> list[str]:
        return list(self._client.run(requests))

    def close(self) -> None:
        self._client.close()


def make_evaluator(backend: str, workers: int | None = None) -> Evaluator:
    if backend == "inprocess":
        return InProcessEvaluator()
    if backend == "processes":
        return ProcessEvaluator(workers)
    if backend == "ros":
        return RosEvaluator(workers)
    raise ValueError(f"backend: unknown value {backend!r} (expected one of {', '.join(BACKENDS)})")
