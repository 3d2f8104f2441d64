"""RosEvaluationClient: the manager side of the ROS backend (used by evaluation.ros_backend.RosEvaluator).

`run(requests)` sends each work item (a dict, evaluation.work) to a live `sim_worker_node`, re-dispatches
batches whose worker stopped sending heartbeats or ran past `batch_timeout_s`, and returns the replies in
request order.
With `spawn=True` (the default unless NEATNAV_ROS_SPAWN_WORKERS=0) it starts `workers` local worker
processes itself; otherwise it uses whatever workers are on the domain (other processes or hosts).
"""

from __future__ import annotations

import json
import os
import subprocess
import time
from typing import Any

import rclpy
from footbot_sim.ros_config import apply_loopback_profile
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import String

from evolution_manager.ros.processes import default_domain_id, start_node, stop_node
from evolution_manager.ros.protocol import (
    HEARTBEAT_TOPIC,
    RESULT_TOPIC,
    WORK_TOPIC,
    BatchScheduler,
    WorkerError,
    decode_message,
)
from evolution_manager.ros.qos import WORK_QOS


class RosEvaluationClient:
    """The manager side of the ROS backend: sends work items, collects replies."""

    def __init__(
        self,
        workers: int = 2,
        *,
        spawn: bool | None = None,
        batch_timeout_s: float = 300.0,
        heartbeat_timeout_s: float = 3.0,
        discovery_timeout_s: float = 60.0,
        threads: int | None = None,
    ) -> None:
        self.workers = max(1, int(workers))
        # numba threads per spawned worker: by default the cores shared out, so workers never oversubscribe.
        self.threads = max(1, int(threads)) if threads else max(1, (os.cpu_count() or 1) // self.workers)
        self.batch_timeout_s = batch_timeout_s
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.discovery_timeout_s = discovery_timeout_s
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        apply_loopback_profile(os.environ)  # every socket on 127.0.0.1 (footbot_sim.ros_config)
        if not os.environ.get("ROS_DOMAIN_ID"):
            os.environ["ROS_DOMAIN_ID"] = str(default_domain_id())  # a domain of our own
        # Results carry this token back, so two managers on one domain never take each other's replies.
        self.token = f"{os.uname().nodename}:{os.getpid()}:{id(self)}"
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node("evaluation_client", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.pub_work = self.node.create_publisher(String, WORK_TOPIC, WORK_QOS)
        self.node.create_subscription(String, HEARTBEAT_TOPIC, self._on_heartbeat, WORK_QOS)
        self.node.create_subscription(String, RESULT_TOPIC, self._on_result, WORK_QOS)
        self.scheduler: BatchScheduler | None = None
        self.seen: dict[str, float] = {}
        self.log: list[str] = []  # what happened to batches (re-dispatches), for callers and tests
        self.processes: list[subprocess.Popen[bytes]] = []
        if spawn if spawn is not None else os.environ.get("NEATNAV_ROS_SPAWN_WORKERS", "1") != "0":
            self._spawn_workers()

    def _spawn_workers(self) -> None:
        domain = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
        for k in range(self.workers):
            name = f"worker_{os.getpid()}_{k}"
            self.processes.append(
                start_node(
                    "evolution_manager.nodes.sim_worker_node",
                    {"worker_name": name, "threads": self.threads},
                    domain,
                )
            )

    def _on_heartbeat(self, msg: String) -> None:
        try:
            beat = decode_message(msg.data, ("worker",), HEARTBEAT_TOPIC)
        except ValueError as exc:
            self.node.get_logger().warning(str(exc))
            return
        self.seen[str(beat["worker"])] = time.monotonic()
        if self.scheduler is not None:
            self.scheduler.heartbeat(str(beat["worker"]), time.monotonic())

    def _on_result(self, msg: String) -> None:
        try:
            result = decode_message(msg.data, ("batch", "worker", "ok"), RESULT_TOPIC)
        except ValueError as exc:
            self.node.get_logger().warning(str(exc))
            return
        if self.scheduler is None or result.get("client", self.token) != self.token:
            return
        if not result["ok"]:
            raise WorkerError(f"batch {result['batch']} on {result['worker']}: {result.get('error')}")
        reply = result.get("reply")
        if not isinstance(reply, dict):
            self.node.get_logger().warning(f"{RESULT_TOPIC}: batch {result['batch']}: reply not an object")
            return
        self.scheduler.result(int(result["batch"]), reply)

    def wait_for_workers(self, count: int, timeout_s: float) -> list[str]:
        """Spin until `count` workers beat (or `timeout_s` s passed); the live worker names."""
        deadline = time.monotonic() + timeout_s
        while True:
            now = time.monotonic()
            live = [w for w, t in self.seen.items() if now - t <= self.heartbeat_timeout_s]
            if len(live) >= count or now > deadline:
                return sorted(live)
            self.executor.spin_once(timeout_sec=0.05)

    def run(self, requests: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """Run every work item on the live workers; the replies in request order."""
        live = self.wait_for_workers(self.workers, self.discovery_timeout_s)
        if not live:
            raise WorkerError(
                f"no sim_worker_node answered on {HEARTBEAT_TOPIC} within {self.discovery_timeout_s:g} s"
            )
        scheduler = BatchScheduler(len(requests), self.batch_timeout_s, self.heartbeat_timeout_s)
        now = time.monotonic()
        for worker, seen in self.seen.items():
            scheduler.heartbeat(worker, seen)
        self.scheduler = scheduler
        try:
            while not scheduler.finished:
                now = time.monotonic()
                for batch, worker, reason in scheduler.expire(now):
                    self.log.append(f"batch {batch} taken back from {worker}: {reason}")
                    self.node.get_logger().warning(self.log[-1])
                for batch, worker in scheduler.assign(now):
                    payload = {
                        "batch": batch,
                        "worker": worker,
                        "client": self.token,
                        "request": requests[batch],
                    }
                    self.pub_work.publish(String(data=json.dumps(payload)))
                if (
                    not scheduler.alive(now)
                    and not scheduler.assigned
                    and now - max(self.seen.values(), default=0.0) > self.discovery_timeout_s
                ):
                    raise WorkerError(
                        "every sim_worker_node is gone; batches left: "
                        f"{len(requests) - len(scheduler.replies)}"
                    )
                self.executor.spin_once(timeout_sec=0.02)
            return scheduler.ordered_replies()
        finally:
            self.scheduler = None

    def close(self) -> None:
        """Stop the spawned workers and shut this client's rclpy context down."""
        for process in self.processes:
            stop_node(process)
        self.processes.clear()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> RosEvaluationClient:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
