"""The in-process side of `neatnav launch`: start the episode, watch `status`, record every topic to MCAP.

Messages are recorded as the raw CDR bytes that arrived (like rosbag2), with their arrival time as log time.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import rclpy
from footbot_sim.nodes import common
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, Float64MultiArray, String
from std_srvs.srv import Trigger

from evolution_manager.ros.bag import EpisodeRecorder

# Every topic of one robot: (name, message class, datatype for the bag).
ROBOT_TOPICS: tuple[tuple[str, Any, str], ...] = (
    (common.PROXIMITY, LaserScan, "sensor_msgs/msg/LaserScan"),
    (common.GOAL_RANGE, Float64, "std_msgs/msg/Float64"),
    (common.GOAL_BEARING, Float64, "std_msgs/msg/Float64"),
    (common.ODOM, Odometry, "nav_msgs/msg/Odometry"),
    (common.POSE, PoseStamped, "geometry_msgs/msg/PoseStamped"),
    (common.COLLISION, Bool, "std_msgs/msg/Bool"),
    (common.STATUS, String, "std_msgs/msg/String"),
    (common.WHEEL_SPEEDS, Float64MultiArray, "std_msgs/msg/Float64MultiArray"),
    (common.CMD_VEL, Twist, "geometry_msgs/msg/Twist"),
)


@dataclass
class EpisodeOutcome:
    status: dict[str, Any] | None     # the last status (done = True when the episode ended)
    wall_s: float                      # from the reset call to the final status
    timed_out: bool
    recorded_messages: int


class EpisodeWatcher(Node):
    def __init__(self, robot: str, recorder: EpisodeRecorder | None) -> None:
        super().__init__("neatnav_launch")
        self.robot = robot
        self.recorder = recorder
        self.status: dict[str, Any] | None = None
        self.first_tick_at: float | None = None
        self.last_message_at = time.monotonic()
        self.subs = []
        # Without a recorder nothing is heard: the status is polled (every listener costs the simulator).
        for name, msg_type, datatype in ROBOT_TOPICS if recorder is not None else ():
            full = "/" + common.topic(robot, name)
            callback = self._recording(full, datatype, name == common.STATUS)
            self.subs.append(self.create_subscription(msg_type, full, callback, common.SENSOR_QOS, raw=True))
        self.reset_client = self.create_client(Trigger, common.topic(robot, common.RESET_SERVICE))
        self.status_client = self.create_client(Trigger, common.topic(robot, common.STATUS_SERVICE))

    def _recording(self, topic: str, datatype: str, is_status: bool) -> Any:
        def on_message(data: bytes) -> None:
            self.last_message_at = time.monotonic()
            if self.recorder is not None:
                self.recorder.write(topic, datatype, data)
            if is_status:
                self.status = json.loads(deserialize_message(data, String).data)
        return on_message

    def ready(self, recording: bool) -> bool:
        """The simulator serves resets, a controller publishes, and (if recording) every topic matched."""
        if not self.reset_client.service_is_ready():
            return False
        if self.count_publishers(common.topic(self.robot, common.WHEEL_SPEEDS)) < 1 and \
                self.count_publishers(common.topic(self.robot, common.CMD_VEL)) < 1:
            return False
        # Every simulator topic (the first 7: commands come from the controller) has its publisher matched.
        return all(sub.get_publisher_count() >= 1 for sub in self.subs[:7])

    def poll_status(self) -> None:
        """Ask the simulator for its latest status (the monitor path when nothing is recorded)."""
        future = self.status_client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(self, future, timeout_sec=2.0)
        if future.done() and future.result() is not None and future.result().success:
            self.status = json.loads(future.result().message)
            self.last_message_at = time.monotonic()


@contextlib.contextmanager
def ros_session() -> Iterator[None]:
    """rclpy initialised (default context, no arguments) for the block, shut down after it."""
    rclpy.init(args=[])
    try:
        yield
    finally:
        rclpy.try_shutdown()


def watch_episode(robot: str, recorder: EpisodeRecorder | None, timeout_s: float,
                  ready_timeout_s: float = 180.0, check: Callable[[], None] | None = None) -> EpisodeOutcome:
    """Wait for the nodes, reset the episode, spin until its final status; rclpy must be initialised.

    `check()` is called while waiting and may raise (the launcher uses it to report a node that died).
    The ready timeout is generous: a node's first start compiles its numba kernels into the disk cache.
    """
    node = EpisodeWatcher(robot, recorder)
    check = check or (lambda: None)
    try:
        deadline = time.monotonic() + ready_timeout_s
        while not node.ready(recorder is not None):
            check()
            if time.monotonic() > deadline:
                raise TimeoutError(f"nodes of robot {robot!r} did not come up within {ready_timeout_s:.0f} s")
            rclpy.spin_once(node, timeout_sec=0.05)
        future = node.reset_client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        started = time.monotonic()
        deadline = started + timeout_s
        timed_out = False
        node.status = None
        while node.status is None or not node.status.get("done"):
            check()
            if time.monotonic() > deadline:
                timed_out = True
                break
            if recorder is None:
                time.sleep(0.02)
                node.poll_status()
            else:
                rclpy.spin_once(node, timeout_sec=0.1)
        wall_s = time.monotonic() - started
        # Drain what is still queued (other topics of the last tick) before the nodes are stopped.
        while recorder is not None and time.monotonic() - node.last_message_at < 0.3:
            rclpy.spin_once(node, timeout_sec=0.05)
        count = recorder.message_count if recorder is not None else 0
        return EpisodeOutcome(node.status, wall_s, timed_out, count)
    finally:
        node.destroy_node()
