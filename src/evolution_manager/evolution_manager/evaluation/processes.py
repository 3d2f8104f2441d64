"""The `processes` backend: contiguous genome slices over spawned worker processes, one work item each."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from evolution_manager.evaluation.chunked import ChunkedEvaluator
from evolution_manager.evaluation.lifeline import spawn_pool
from evolution_manager.evaluation.work import run_work


class ProcessEvaluator(ChunkedEvaluator):
    """Contiguous genome slices over spawned worker processes, one work item each."""

    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        super().__init__(workers or os.cpu_count() or 2)
        self._pool: ProcessPoolExecutor | None = None

    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        if self._pool is None:
            self._pool = spawn_pool(self.workers)
        futures = [self._pool.submit(run_work, request) for request in requests]
        return lambda: [future.result() for future in futures]

    def close(self) -> None:
        """Shut the worker processes down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
