"""The `ros` backend: work items sent to ROS 2 `sim_worker_node`s through the evaluation client.

`evolution_manager.ros.evaluation_client.RosEvaluationClient(workers)` provides `.run(requests) ->
replies` (the output of `work.run_work` computed by a worker node, in request order) and `.close()`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from evolution_manager.evaluation.chunked import ChunkedEvaluator


class RosEvaluator(ChunkedEvaluator):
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
