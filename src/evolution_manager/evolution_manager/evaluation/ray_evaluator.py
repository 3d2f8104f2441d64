"""The `ray` evaluator backend: a generation's genomes as Ray tasks over a local Ray or a cluster.

Per `run` (one generation, or one test-set evaluation):
- the read-only part of the work item (task, trial source: the generation's maze recipe or an inline test
  set, simulation options) goes into Ray's object store once (`ray.put`); every batch task gets a reference
  to it, and each worker process decodes it (and rebuilds the mazes) once per generation, not per batch;
- the genomes are split into `batches_per_worker` x workers contiguous batches of equal size (more
  batches than workers: a worker that is slow, or on a slower node, takes fewer of them instead of holding
  up the generation; see BATCHES_PER_WORKER for why 2);
- each batch is a task of 1 CPU whose numba threads are those of a process-pool worker (the node's cores;
  `threads_per_batch` pins them): numba's threaded kernels, used from 128 robots with more than one
  thread, need about a third less CPU time than the 1-thread ones here (measured), and they wait
  passively, so the oversubscription costs little; a batch whose worker or node dies is resubmitted
  with a logged warning (`ray_cluster.submit_tasks`), so the outcomes, which depend only on (genome,
  trial), are unchanged.
The work items are those of the other chunked backends (`chunked.ChunkedEvaluator`: this process builds
its own copy of a generation's mazes, with the A* lengths scoring needs, while the batches run). Results are
bit-identical to the in-process backend (work items carry floats exactly).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from evolution_manager.evaluation import ray_cluster
from evolution_manager.evaluation.chunked import ChunkedEvaluator
from evolution_manager.evaluation.work import run_work

# Batches per worker (CPU) of a generation. Not more: every batch costs a fixed ~0.15 CPU-s whatever its
# size (the episode loop's Python overhead for its 3000 ticks, ~50 us a tick; the slowest robot sets the
# ticks), so each batch beyond one per worker adds about that fixed cost / W to the generation. Measured
# on 2 cores, 150 x 10 x 300 s, one process: 8 batches 11.9 CPU-s, 2 batches 10.6 (1 thread). `neatnav
# bench ray` on 2 CPUs, quiet generations: 4 batches 1.06x the 2-slice process pool, 8 batches 1.26x.
BATCHES_PER_WORKER = 2

# In a worker process: the shared part of the current generation's work item, by object reference.
_shared: dict[str, dict[str, Any]] = {}


def run_batch(
    shared: list[Any], genomes: list[dict[str, Any]], threads: int = 0
) -> tuple[dict[str, Any], float, float]:
    """Ray task: one batch of genomes (column form) on the shared work item -> (reply, wall s, CPU s).

    `shared` is a one-element list so that Ray hands over the reference, not the value: the value is
    fetched and decoded once per worker process and generation. `threads`: numba threads (0: numba's
    default, the node's cores, as in a process-pool worker).
    """
    import numba

    ray = ray_cluster.ray_module()
    key = shared[0].hex()
    if key not in _shared:
        _shared.clear()
        _shared[key] = ray.get(shared[0])
    most = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009 (numba.config is untyped)
    numba.set_num_threads(min(threads, most) if threads else most)  # explicit: a reused worker may differ
    started, cpu = time.perf_counter(), time.process_time()
    reply = run_work({**_shared[key], "genomes": genomes})  # same trials object: decoded once (work._trials)
    return reply, time.perf_counter() - started, time.process_time() - cpu


class RayEvaluator(ChunkedEvaluator):
    """Evaluation over Ray: `workers` CPUs to plan for (default: the cluster's), `batches_per_worker` each."""

    name = "ray"

    def __init__(
        self,
        workers: int | None = None,
        *,
        address: str | None = None,
        batches_per_worker: int = BATCHES_PER_WORKER,
        retries: int = ray_cluster.TASK_RETRIES,
        threads_per_batch: int = 0,
    ) -> None:
        # Joins the Ray this process is already connected to (the CLI connects first); else starts one.
        self._owns_ray = ray_cluster.connect(address, num_cpus=workers or None)
        self.cpus = workers or ray_cluster.cluster_cpus()
        # The chunking splits a run into this many work items: more batches than workers.
        super().__init__(self.cpus * max(1, int(batches_per_worker)))
        self.retries = retries
        self.threads_per_batch = threads_per_batch
        self._remote: Any = None
        # Last run: each batch's compute time in its worker (wall, and CPU: what a busy machine inflates
        # less), and the wall time of the batches minus their compute time per CPU (scheduling overhead).
        self.batch_seconds: list[float] = []
        self.batch_cpu_seconds: list[float] = []
        self.overhead_s = 0.0

    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        ray = ray_cluster.ray_module()
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1, max_retries=0)(run_batch)  # retries: submit_tasks', logged
        first = requests[0]
        if any(r["trials"] is not first["trials"] or r["task"] != first["task"] for r in requests):
            raise ValueError("ray backend: the work items of one run must share their task and trials")
        # What every batch shares (task, trial source, options) goes into the object store once.
        shared = [ray.put({key: value for key, value in first.items() if key != "genomes"})]
        started = time.perf_counter()
        wait = ray_cluster.submit_tasks(
            lambda i: self._remote.remote(shared, requests[i]["genomes"], self.threads_per_batch),
            len(requests),
            what="evaluation batch",
            retries=self.retries,
        )

        def replies() -> list[dict[str, Any]]:
            results = wait()
            self.batch_seconds = [wall for _, wall, _ in results]
            self.batch_cpu_seconds = [cpu for _, _, cpu in results]
            self.overhead_s = time.perf_counter() - started - sum(self.batch_seconds) / self.cpus
            return [reply for reply, _, _ in results]

        return replies

    def close(self) -> None:
        """Stop the Ray this evaluator started (a Ray the caller connected stays)."""
        if self._owns_ray:
            ray_cluster.shutdown()
            self._owns_ray = False
