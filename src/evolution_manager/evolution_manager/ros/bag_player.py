"""Play an episode bag back over ROS: the recorded CDR bytes, on the recorded topics, at the recorded pace.

Log times are sim time, so the pace is the episode's own (10 ticks per second at rate 1); topics recorded
as transient-local (/tf_static, /map) are republished latched.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import signal
import time
from collections.abc import Callable
from typing import Any

import rclpy
from footbot_sim.nodes import common
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from evolution_manager.ros.bag import EpisodeBag


def message_class(datatype: str) -> Any:
    """'sensor_msgs/msg/LaserScan' -> the rclpy message class (ValueError for any other form)."""
    parts = datatype.split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(p.isidentifier() for p in parts):
        raise ValueError(f"bag: message type {datatype!r:.80} is not PACKAGE/msg/NAME")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f"bag: message type {datatype!r} is not installed") from None


def check_topic(topic: str) -> str:
    """A bag topic that is a valid absolute ROS name (ValueError naming it otherwise)."""
    from rclpy.validate_full_topic_name import validate_full_topic_name

    try:
        validate_full_topic_name(topic)
    except Exception:  # rclpy's InvalidTopicNameException, or a TypeError for odd bytes
        raise ValueError(f"bag: topic {topic!r:.80} is not a valid ROS topic name") from None
    return topic


# After the first subscriber matched, a moment more: its side may match our publisher a little later.
MATCH_SETTLE_S = 0.3
# The longest wall-clock pause between two messages: a longer gap in the bag (a clock jump, a damaged
# log time) is cut to this and counted in `gaps_cut` rather than slept through.
MAX_PAUSE_S = 2.0
SLEEP_SLICE_S = 0.05  # pauses are slept in slices, so a SIGTERM ends the replay at once


class _Stop:
    """SIGTERM (and SIGINT) while playing: stop after the current message (no traceback)."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> _Stop:
        for sig in (signal.SIGTERM, signal.SIGINT):
            with contextlib.suppress(ValueError):  # not the main thread: leave the handlers alone
                self._previous[sig] = signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, *_: Any) -> None:
        self.requested = True

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

    def sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not self.requested and (left := end - time.monotonic()) > 0:
            time.sleep(min(left, SLEEP_SLICE_S))


def play_bag(
    bag: EpisodeBag,
    rate: float = 1.0,
    wait_for_listeners_s: float = 10.0,
    progress: Callable[[int, int, float], None] | None = None,
) -> int:
    """Publish every message of the bag, `rate` times the recorded pace; returns how many were sent.

    Publishing starts once a subscriber listens to one of the bag's topics, or after
    `wait_for_listeners_s` seconds with nobody listening (then nothing is heard, as with `ros2 bag play`).
    `progress(sent, total, sim_s)` is called when publishing starts and after each message (the caller
    decides how often to show it), `sim_s` being the bag time reached since its first message.
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"--rate: must be a finite number > 0, got {rate!r}")
    classes: dict[str, Any] = {}
    for item in bag.messages:  # every name and type checked before anything starts
        if item.topic not in classes:
            classes[item.topic] = message_class(item.datatype)
            check_topic(item.topic)
    rclpy.init(args=[])
    node = Node("neatnav_replay")
    try:
        publishers: dict[str, Any] = {}
        for item in bag.messages:
            if item.topic not in publishers:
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
        sent, cut_s, total = 0, 0.0, len(bag.messages)
        with _Stop() as stop:
            first = previous = bag.messages[0].log_time_ns
            started = time.monotonic()
            if progress is not None:
                progress(0, total, 0.0)
            for item in bag.messages:
                gap_s = (item.log_time_ns - previous) / 1e9 / rate
                cut_s += max(0.0, gap_s - MAX_PAUSE_S)  # a long gap is cut, never slept through
                previous = item.log_time_ns
                due = started + (item.log_time_ns - first) / 1e9 / rate - cut_s
                stop.sleep(min(due - time.monotonic(), MAX_PAUSE_S))
                if stop.requested:
                    break
                # Round trip through the class keeps the bytes exact and validates them.
                message = deserialize_message(_cdr(item), classes[item.topic])
                publishers[item.topic].publish(message)
                sent += 1
                if progress is not None:
                    progress(sent, total, (item.log_time_ns - first) / 1e9)
        return sent
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _cdr(item: Any) -> bytes:
    if not item.cdr:
        raise ValueError(f"bag message on {item.topic} has no CDR bytes")
    return item.cdr
