"""The protocol of the ROS-worker backend: topics, message codec and the batch scheduler (no rclpy).

`evolution_manager.evaluation.ros_backend.RosEvaluator` (backend "ros") implements the Evaluator interface by
sending the same JSON work items as the multi-process backend (evolution_manager.evaluation.work) to worker
nodes through `evolution_manager.ros.evaluation_client.RosEvaluationClient`. This module holds the part that
needs no ROS: the wire format and the scheduler that assigns batches to live workers, times them out and
re-dispatches them (to another worker when one is alive). Results are deterministic, so whichever copy of
a re-dispatched batch answers first is kept.

Wire format (std_msgs/String JSON on the `neatnav/` topics):
- `neatnav/worker_heartbeat`: {"worker", "pid", "busy", "batches_done"} every `heartbeat_s`;
- `neatnav/work`: {"batch", "worker", "client", "request"} (the request is a `work.work_item` object;
  `client` is the manager's token, echoed back so that managers sharing a domain keep their replies apart);
- `neatnav/work_results`: {"batch", "worker", "client", "ok", "reply" (a `work.run_work` object) | "error"}.
Each message is serialised once (one JSON document, no JSON text inside it).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

HEARTBEAT_TOPIC = "neatnav/worker_heartbeat"
WORK_TOPIC = "neatnav/work"
RESULT_TOPIC = "neatnav/work_results"
# QoS of the three topics (built as an rclpy profile in ros/qos.py): reliable, keep the last N messages.
WORK_QUEUE_DEPTH = 50

__all__ = [
    "BatchScheduler",
    "WorkerError",
    "decode_message",
    "HEARTBEAT_TOPIC",
    "WORK_TOPIC",
    "RESULT_TOPIC",
    "WORK_QUEUE_DEPTH",
]


class WorkerError(ValueError):
    """A worker could not run a batch (the message names the batch, the worker and its error)."""


def decode_message(text: str, required: tuple[str, ...], topic: str) -> dict[str, Any]:
    """A JSON object from a topic's message text, with the `required` fields (ValueError naming the topic)."""
    try:
        payload = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{topic}: not JSON ({exc.msg} at char {exc.pos})") from exc
    except (ValueError, RecursionError) as exc:  # an integer of 5000 digits, 100k nested '[': any peer
        raise ValueError(f"{topic}: not acceptable JSON ({type(exc).__name__})") from None
    if not isinstance(payload, dict):
        raise ValueError(f"{topic}: expected a JSON object")
    missing = [key for key in required if key not in payload]
    if missing:
        raise ValueError(f"{topic}: missing field(s) {', '.join(missing)}")
    return payload


@dataclass
class _Assignment:
    worker: str
    deadline: float


@dataclass
class BatchScheduler:
    """Which batch runs where. Times are plain floats (time.monotonic() in the client)."""

    n_batches: int
    batch_timeout_s: float
    heartbeat_timeout_s: float
    replies: dict[int, dict[str, Any]] = field(default_factory=dict)
    assigned: dict[int, _Assignment] = field(default_factory=dict)
    last_seen: dict[str, float] = field(default_factory=dict)
    excluded: set[str] = field(default_factory=set)  # timed out once: not trusted again in this run
    redispatched: int = 0

    def heartbeat(self, worker: str, now: float) -> None:
        """Worker `worker` was heard at time `now`."""
        self.last_seen[worker] = now

    def alive(self, now: float) -> list[str]:
        """Workers heard within the heartbeat timeout and not excluded, sorted."""
        return sorted(
            w
            for w, seen in self.last_seen.items()
            if now - seen <= self.heartbeat_timeout_s and w not in self.excluded
        )

    def result(self, batch: int, reply: dict[str, Any]) -> bool:
        """Record a reply; False for a batch already answered (a late copy)."""
        if batch in self.replies or not 0 <= batch < self.n_batches:
            return False
        self.replies[batch] = reply
        self.assigned.pop(batch, None)
        return True

    def expire(self, now: float) -> list[tuple[int, str, str]]:
        """Take back batches whose worker died or ran past the deadline: (batch, worker, reason)."""
        live = set(self.alive(now))
        taken: list[tuple[int, str, str]] = []
        for batch, job in list(self.assigned.items()):
            if job.worker not in live:
                taken.append((batch, job.worker, "worker stopped sending heartbeats"))
            elif now > job.deadline:
                self.excluded.add(job.worker)
                taken.append((batch, job.worker, f"no reply within {self.batch_timeout_s:g} s"))
            else:
                continue
            del self.assigned[batch]
            self.redispatched += 1
        return taken

    def assign(self, now: float) -> list[tuple[int, str]]:
        """Give each idle live worker one pending batch: (batch, worker) pairs to send."""
        busy = {job.worker for job in self.assigned.values()}
        idle = [w for w in self.alive(now) if w not in busy]
        pending = [b for b in range(self.n_batches) if b not in self.replies and b not in self.assigned]
        pairs = list(zip(pending, idle, strict=False))
        for batch, worker in pairs:
            self.assigned[batch] = _Assignment(worker, now + self.batch_timeout_s)
        return pairs

    @property
    def finished(self) -> bool:
        """Every batch has its reply."""
        return len(self.replies) == self.n_batches

    def ordered_replies(self) -> list[dict[str, Any]]:
        """The replies, in batch order."""
        return [self.replies[b] for b in range(self.n_batches)]
