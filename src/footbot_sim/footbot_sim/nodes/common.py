"""What every neatnav node shares: topic names, QoS, sensor presets by name, and the process main loop."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from footbot_sim.sensors import EVOLVED_12, IBUG_24, RANGE_ONLY, SensorConfig

# Per-robot topics, relative to "<robot_name>/" (docs/interfaces.md, "ROS 2 topics").
PROXIMITY = "proximity"          # sensor_msgs/LaserScan
GOAL_RANGE = "goal_range"        # std_msgs/Float64, cm, centre to centre
GOAL_BEARING = "goal_bearing"    # std_msgs/Float64, rad, robot frame, CCW positive, [-pi, pi]
ODOM = "odom"                    # nav_msgs/Odometry, ground truth in the world frame
POSE = "pose"                    # geometry_msgs/PoseStamped, ground truth
COLLISION = "collision"          # std_msgs/Bool, sticky crash flag
STATUS = "status"                # std_msgs/String, JSON footbot_sim.ros_msgs.EpisodeStatus; last of a tick
WHEEL_SPEEDS = "wheel_speeds"    # std_msgs/Float64MultiArray [left, right] cm/s (subscribed)
CMD_VEL = "cmd_vel"              # geometry_msgs/Twist, I-Bug bridge units (subscribed)
RESET_SERVICE = "reset_episode"  # std_srvs/Trigger
LOAD_SERVICE = "load_environment"  # std_srvs/Trigger: loads the file named by parameter `environment`
STATUS_SERVICE = "episode_status"  # std_srvs/Trigger: message = the latest status JSON (for monitors)

SENSOR_PRESETS: dict[str, SensorConfig] = {
    "evolved_12": EVOLVED_12,
    "ibug_24": IBUG_24,
    "range_only": RANGE_ONLY,
}

# Reliable and deep enough that a recorder or a slow controller loses nothing at 100x real time.
SENSOR_QOS = QoSProfile(
    depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
    durability=DurabilityPolicy.VOLATILE,
)


def quiet_pub() -> PublisherEventCallbacks:
    """No QoS-event handlers: each one is an entity the executor walks on every wake-up (~2x per tick)."""
    return PublisherEventCallbacks(use_default_callbacks=False)


def quiet_sub() -> SubscriptionEventCallbacks:
    return SubscriptionEventCallbacks(use_default_callbacks=False)


def publisher(node: Node, msg_type: Any, name: str) -> Any:
    return node.create_publisher(msg_type, name, SENSOR_QOS, event_callbacks=quiet_pub())


def subscription(node: Node, msg_type: Any, name: str, callback: Callable[[Any], None]) -> Any:
    return node.create_subscription(msg_type, name, callback, SENSOR_QOS, event_callbacks=quiet_sub())


def sensor_preset(name: str) -> SensorConfig:
    try:
        return SENSOR_PRESETS[name]
    except KeyError:
        raise ValueError(f"parameter 'sensors': unknown preset {name!r} "
                         f"(expected one of {', '.join(SENSOR_PRESETS)})") from None


def topic(robot: str, name: str) -> str:
    return f"{robot.strip('/')}/{name}" if robot.strip("/") else name


def ensure_local_discovery() -> None:
    """Nodes stay on loopback unless the caller decided otherwise; publish synchronously."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    # Fast DDS hands asynchronous writes to a sender thread: ~2x the lockstep round trip (bench ros).
    os.environ.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")


def run_node(make_node: Callable[[], Node], argv: Sequence[str] | None = None) -> int:
    """init, build, spin until SIGINT/shutdown, clean up; configuration errors exit 2 with one line."""
    ensure_local_discovery()
    rclpy.init(args=list(sys.argv if argv is None else argv))
    node: Node | None = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
