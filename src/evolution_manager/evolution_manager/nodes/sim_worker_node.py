"""sim_worker_node: runs evaluation batches (JSON work items) with the batched library, returns the outcomes.

Parameters: `worker_name` (default worker_<pid>), `heartbeat_s` (0.5), `threads` (numba threads, 1).
Topics: evolution_manager.ros.protocol.
A batch runs on a thread of its own so that heartbeats keep flowing while it simulates.
"""

from __future__ import annotations

import json
import os
import queue
import threading
from typing import Any

from footbot_sim.nodes import common
from rclpy.node import Node
from std_msgs.msg import String

from evolution_manager.ros.protocol import HEARTBEAT_TOPIC, RESULT_TOPIC, WORK_TOPIC, decode_message
from evolution_manager.ros.qos import WORK_QOS


class SimWorkerNode(Node):
    """Runs the work items addressed to it on a thread of its own; beats while it works."""

    def __init__(self) -> None:
        super().__init__(f"sim_worker_{os.getpid()}")
        self.worker = str(self.declare_parameter("worker_name", f"worker_{os.getpid()}").value)
        heartbeat_s = float(self.declare_parameter("heartbeat_s", 0.5).value)
        # One core per worker by default: scale out by adding workers (processes or hosts).
        self.threads = int(self.declare_parameter("threads", 1).value)
        self.busy = False
        self.batches_done = 0
        self.jobs: queue.Queue[tuple[int, str, dict[str, Any]] | None] = queue.Queue()
        self.pub_result = self.create_publisher(String, RESULT_TOPIC, WORK_QOS)
        self.pub_heartbeat = self.create_publisher(String, HEARTBEAT_TOPIC, WORK_QOS)
        self.create_subscription(String, WORK_TOPIC, self._on_work, WORK_QOS)
        self.create_timer(heartbeat_s, self._beat)
        self.thread = threading.Thread(target=self._work_loop, daemon=True)
        self.thread.start()
        self.get_logger().info(f"{self.worker} ready")

    def _beat(self) -> None:
        payload = {
            "worker": self.worker,
            "pid": os.getpid(),
            "busy": self.busy,
            "batches_done": self.batches_done,
        }
        self.pub_heartbeat.publish(String(data=json.dumps(payload)))

    def _on_work(self, msg: String) -> None:
        try:
            job = decode_message(msg.data, ("batch", "worker", "request"), WORK_TOPIC)
        except ValueError as exc:
            self.get_logger().warning(f"ignored work message: {exc}")
            return
        if job["worker"] != self.worker:
            return
        batch = job["batch"]
        if isinstance(batch, bool) or not isinstance(batch, int) or not 0 <= batch < 2**63:
            self.get_logger().warning(f"ignored work message: batch {batch!r:.40} is not an integer id")
            return
        if not isinstance(job["request"], dict):
            self.get_logger().warning(f"ignored work message: batch {batch}: request not an object")
            return
        self.jobs.put((batch, str(job.get("client", ""))[:200], job["request"]))

    def _work_loop(self) -> None:
        import numba

        from evolution_manager.evaluation.work import run_work

        # Per thread. numba.config sets its attributes at import time, which its annotations do not show.
        available = int(getattr(numba.config, "NUMBA_NUM_THREADS"))  # noqa: B009
        numba.set_num_threads(max(1, min(self.threads, available)))
        while (job := self.jobs.get()) is not None:
            batch, client, request = job
            self.busy = True
            result: dict[str, object] = {"batch": batch, "worker": self.worker, "client": client}
            try:
                result.update(ok=True, reply=run_work(request, trusted=False))  # any peer may send work
            except Exception as exc:  # whatever a work item does, the thread lives on and answers
                result.update(ok=False, error=f"{type(exc).__name__}: {exc!s:.300}")
            self.busy = False
            self.batches_done += 1
            self.pub_result.publish(String(data=json.dumps(result)))

    def close(self) -> None:
        """Stop the work thread after the batch it is running."""
        self.jobs.put(None)


def main(argv: list[str] | None = None) -> int:
    """The `sim_worker_node` console script."""
    return common.run_node(SimWorkerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
