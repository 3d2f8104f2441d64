"""`ParallelEvaluator`: a user's own `eval_genome(genome, config) -> fitness` over processes or Ray.

As neat-python's ParallelEvaluator: its `evaluate(genomes, config)` takes (genome_id, genome) pairs,
sets each `genome.fitness`, and is what `evolve` calls:

    from evolution_manager import ParallelEvaluator, evolve

    def eval_genome(genome, config):          # a module-level function: worker processes import it
        return 4.0 - error(Network(genome))

    with ParallelEvaluator(4, eval_genome) as parallel:
        result = evolve(parallel.evaluate, generations=50, seed=1, start=start_genome(2, 1))

The genomes travel to the workers as neatnav genome JSON (exact floats) in contiguous chunks, and the
fitnesses come back in order, so the results are identical to calling `eval_genome` on each genome in
turn (`backend="serial"`), whatever the number of workers. `backend`: "processes" (spawned worker
processes, the default: `eval_genome` must be importable, as for multiprocessing) or "ray" (a local Ray,
or the cluster at `address`; Ray ships a local or `__main__` function by value, so a notebook's works).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any

from evolution_manager.evaluation import ray_cluster
from evolution_manager.evaluation.lifeline import spawn_pool

BACKENDS = ("serial", "processes", "ray")
CHUNKS_PER_WORKER = 4  # chunks per worker and generation: a slow chunk holds up the others less


def evaluate_chunk(
    eval_function: Callable[[Any, Any], Any], config: Any, genomes: list[dict[str, Any]]
) -> list[float]:
    """In a worker: `eval_function(genome, config)` of each genome (neatnav genome JSON), as floats."""
    from neatgru_controller.formats import genome_from_dict

    return [_fitness(eval_function(genome_from_dict(g, "genome"), config), g) for g in genomes]


def _fitness(value: Any, genome: dict[str, Any]) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(
            f"ParallelEvaluator: eval_genome returned {value!r:.60} for genome {genome.get('id')}, "
            "expected a finite number"
        )
    return float(value)


def chunks(n_items: int, n_chunks: int) -> list[slice]:
    """`n_items` split into at most `n_chunks` contiguous slices of near-equal size, in order."""
    n_chunks = max(1, min(n_chunks, n_items))
    size, extra = divmod(n_items, n_chunks)
    bounds = [0]
    for k in range(n_chunks):
        bounds.append(bounds[-1] + size + (1 if k < extra else 0))
    return [slice(a, b) for a, b in zip(bounds, bounds[1:], strict=False) if b > a]


class ParallelEvaluator:
    """`eval_function(genome, config)` of every genome of a generation, over `num_workers` workers.

    num_workers: worker processes or Ray CPUs (None: all cores). timeout (processes): seconds to wait
    for a generation's chunk (None: no limit; TimeoutError after it). Close it (or use `with`) to stop
    the workers.
    """

    def __init__(
        self,
        num_workers: int | None,
        eval_function: Callable[[Any, Any], Any],
        timeout: float | None = None,
        *,
        backend: str = "processes",
        address: str | None = None,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(
                f"ParallelEvaluator: backend must be one of {', '.join(BACKENDS)}, got {backend!r}"
            )
        if num_workers is not None and (
            isinstance(num_workers, bool) or not isinstance(num_workers, int) or num_workers < 1
        ):
            raise ValueError(
                f"ParallelEvaluator: num_workers must be an integer >= 1 or None, got {num_workers!r}"
            )
        if not callable(eval_function):
            raise TypeError(
                f"ParallelEvaluator: eval_function must be callable, got {type(eval_function).__name__}"
            )
        self.eval_function = eval_function
        self.backend = backend
        self.timeout = timeout
        self.address = address
        self.num_workers = num_workers or os.cpu_count() or 1
        self._pool: ProcessPoolExecutor | None = None
        self._remote: Any = None
        self._owns_ray = False

    def __enter__(self) -> ParallelEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def fitnesses(self, genomes: Sequence[Any], config: Any) -> list[float]:
        """The fitness of each genome (Genome objects), in order."""
        from neatgru_controller.formats import genome_to_dict

        data = [genome_to_dict(g) for g in genomes]
        if not data:
            return []
        if self.backend == "serial":
            return evaluate_chunk(self.eval_function, config, data)
        parts = [data[s] for s in chunks(len(data), self.num_workers * CHUNKS_PER_WORKER)]
        results = (
            self._run_processes(parts, config)
            if self.backend == "processes"
            else self._run_ray(parts, config)
        )
        return [value for part in results for value in part]

    def evaluate(self, genomes: Sequence[tuple[int, Any]], config: Any) -> None:
        """neat-python's form: set `genome.fitness` for each (genome_id, genome) pair."""
        pairs = list(genomes)
        values = self.fitnesses([genome for _, genome in pairs], config)
        for (_, genome), value in zip(pairs, values, strict=True):
            genome.fitness = value

    def _run_processes(self, parts: list[list[dict[str, Any]]], config: Any) -> list[list[float]]:
        if self._pool is None:
            self._pool = spawn_pool(self.num_workers)
        futures = [self._pool.submit(evaluate_chunk, self.eval_function, config, part) for part in parts]
        try:
            return [future.result(timeout=self.timeout) for future in futures]
        except FutureTimeout:
            for future in futures:
                future.cancel()
            raise TimeoutError(f"ParallelEvaluator: a generation took longer than {self.timeout} s") from None

    def _run_ray(self, parts: list[list[dict[str, Any]]], config: Any) -> list[list[float]]:
        if self._remote is None:  # connect before importing ray: it reads its settings at import
            self._owns_ray = ray_cluster.connect(self.address, num_cpus=self.num_workers)
        ray = ray_cluster.ray_module()
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1, max_retries=0)(evaluate_chunk)  # retries: submit_tasks'
        function, shared = ray.put(self.eval_function), ray.put(config)
        wait = ray_cluster.submit_tasks(
            lambda i: self._remote.remote(function, shared, parts[i]),
            len(parts),
            what="ParallelEvaluator chunk",
        )
        return list(wait())

    def close(self) -> None:
        """Stop the worker processes (and a local Ray this evaluator started)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._owns_ray:
            ray_cluster.shutdown()
            self._owns_ray = False
        self._remote = None
