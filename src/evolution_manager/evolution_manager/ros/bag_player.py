"""Play an episode bag back over ROS: the recorded CDR bytes, on the recorded topics, at the recorded pace.

Log times are sim time, so the pace is the episode's own (10 ticks per second at rate 1); topics recorded
as transient-local (/tf_static, /map) are republished latched.
"""

from __future__ import annotations

import importlib
import time
from typing import Any

import rclpy
from footbot_sim.nodes import common
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from evolution_manager.ros.bag import EpisodeBag


def message_class(datatype: str) -> Any:
    """'sensor_msgs/msg/LaserScan' -> the rclpy message class."""
    package, _, name = datatype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


# After the first subscriber matched, a moment more: its side may match our publisher a little later.
MATCH_SETTLE_S = 0.3


def play_bag(bag: EpisodeBag, rate: float = 1.0, wait_for_listeners_s: float = 10.0) -> int:
    """Publish every message of the bag, `rate` times the recorded pace; returns how many were sent.

    Publishing starts once a subscriber listens to one of the bag's topics, or after
    `wait_for_listeners_s` seconds with nobody listening (then nothing is heard, as with `ros2 bag play`).
    """
    rclpy.init(args=[])
    node = Node("neatnav_replay")
    try:
        publishers: dict[str, Any] = {}
        classes: dict[str, Any] = {}
        for item in bag.messages:
            if item.topic not in publishers:
                classes[item.topic] = message_class(item.datatype)
                qos = common.LATCHED_QOS if bag.latched(item.topic) else common.SENSOR_QOS
                publishers[item.topic] = node.create_publisher(classes[item.topic], item.topic, qos)
        deadline = time.monotonic() + wait_for_listeners_s
        listened = lambda: any(p.get_subscription_count() for p in publishers.values())  # noqa: E731
        while time.monotonic() < deadline and not listened():
            rclpy.spin_once(node, timeout_sec=0.05)
        if listened():
            settle = time.monotonic() + MATCH_SETTLE_S
            while time.monotonic() < settle:
                rclpy.spin_once(node, timeout_sec=0.05)
        if not bag.messages:
            return 0
        first = bag.messages[0].log_time_ns
        started = time.monotonic()
        for item in bag.messages:
            due = started + (item.log_time_ns - first) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            # Round trip through the class keeps the bytes exact and validates them.
            message = deserialize_message(_cdr(item), classes[item.topic])
            publishers[item.topic].publish(message)
        return len(bag.messages)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _cdr(item: Any) -> bytes:
    if not item.cdr:
        raise ValueError(f"bag message on {item.topic} has no CDR bytes")
    return item.cdr
