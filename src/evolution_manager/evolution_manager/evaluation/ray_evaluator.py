"""The `ray` evaluator backend: a generation's genomes as Ray tasks over a local Ray or a cluster.

Per `run` (one generation, or one test-set evaluation):
- the read-only part of the work item (task, trial source: the generation's maze recipe or an inline test
  set, simulation options) goes into Ray's object store once (`ray.put`); every batch task gets a reference
  to it, and each worker process decodes it (and rebuilds the mazes) once per generation, not per batch;
- the genomes are split into `batches_per_worker` x workers contiguous batches (more batches than
  workers: a worker that is slow, or on a slower node, takes fewer of them instead of holding up the
  generation);
- each batch is a task of 1 CPU (numba limited to 1 thread in it: Ray runs one task per CPU); a batch
  whose worker or node dies is resubmitted with a logged warning (`ray_cluster.gather`), so the outcomes,
  which depend only on (genome, trial), are unchanged.
Results are bit-identical to the in-process backend (work items carry floats exactly).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from evolution_manager.evaluation import ray_cluster
from evolution_manager.evaluation.evaluator import Evaluator, InProcessEvaluator, split_evenly
from evolution_manager.evaluation.genome_columns import genome_to_columns
from evolution_manager.evaluation.work import decode_outcomes, encode_trial_source, run_work, work_item
from evolution_manager.experiment.tasks import Outcomes, SimOptions, Task, TrialSet

BATCHES_PER_WORKER = 4

# In a worker process: the shared part of the current generation's work item, by object reference.
_shared: dict[str, dict[str, Any]] = {}


def run_batch(shared: list[Any], genomes: list[dict[str, Any]]) -> tuple[dict[str, Any], float]:
    """Ray task: one batch of genomes (column form) on the shared work item -> (reply, compute seconds).

    `shared` is a one-element list so that Ray hands over the reference, not the value: the value is
    fetched and decoded once per worker process and generation.
    """
    import numba

    ray = ray_cluster.ray_module()
    key = shared[0].hex()
    if key not in _shared:
        _shared.clear()
        _shared[key] = ray.get(shared[0])
    numba.set_num_threads(1)  # the task holds 1 CPU; Ray runs as many tasks as the node has CPUs
    started = time.perf_counter()
    reply = run_work({**_shared[key], "genomes": genomes})  # same trials object: decoded once (work._trials)
    return reply, time.perf_counter() - started


class RayEvaluator(Evaluator):
    """Evaluation over Ray; `workers` = parallel batches to plan for (default: the cluster's CPUs)."""

    name = "ray"

    def __init__(
        self,
        workers: int | None = None,
        *,
        address: str | None = None,
        batches_per_worker: int = BATCHES_PER_WORKER,
        retries: int = ray_cluster.TASK_RETRIES,
    ) -> None:
        super().__init__()
        # Joins the Ray this process is already connected to (the CLI connects first); else starts one.
        self._owns_ray = ray_cluster.connect(address, num_cpus=workers or None)
        self.workers = workers or None
        self.batches_per_worker = max(1, int(batches_per_worker))
        self.retries = retries
        self._remote: Any = None
        self.batch_seconds: list[float] = []  # compute time of each batch of the last run (in its worker)
        self.overhead_s = 0.0  # last run's wall time minus its batches' compute time per worker

    def _run(self, genomes: Sequence[Any], task: Task, trials: TrialSet, options: SimOptions) -> Outcomes:
        if not genomes:
            return InProcessEvaluator().run([], task, trials)
        ray = ray_cluster.ray_module()
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1, max_retries=0)(run_batch)  # retries: gather's, logged
        started = time.perf_counter()
        workers = self.workers or ray_cluster.cluster_cpus()  # a cluster may have grown since
        shared = [ray.put(work_item(task, encode_trial_source(trials), [], options))]
        batches = [
            [genome_to_columns(g) for g in genomes[a:b]]
            for a, b in split_evenly(len(genomes), workers * self.batches_per_worker)
        ]
        results = ray_cluster.gather(
            lambda i: self._remote.remote(shared, batches[i]),
            len(batches),
            what="evaluation batch",
            retries=self.retries,
        )
        self.batch_seconds = [seconds for _, seconds in results]
        self.overhead_s = time.perf_counter() - started - sum(self.batch_seconds) / workers
        return Outcomes.concatenate([decode_outcomes(reply) for reply, _ in results])

    def close(self) -> None:
        """Stop the Ray this evaluator started (a Ray the caller connected stays)."""
        if self._owns_ray:
            ray_cluster.shutdown()
            self._owns_ray = False
