"""What every neatnav node shares: topic and frame names, QoS, sensor presets by name, the main loop."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from footbot_sim.ros_msgs import ScanGroup, scan_groups
from footbot_sim.sensors import EVOLVED_12, IBUG_24, RANGE_ONLY, SensorConfig
from footbot_sim.simulator_config import MAP_FRAME as MAP_FRAME  # the frames' names, defined once
from footbot_sim.simulator_config import ODOM_FRAME as ODOM_FRAME

# Per-robot topics, relative to "<robot_name>/" (docs/interfaces.md, "ROS 2"). SI units (REP 103).
PROXIMITY = "proximity"  # sensor_msgs/LaserScan per beam group ("proximity/<group>" for several)
GOAL_RANGE = "goal_range"  # std_msgs/Float64, m, centre to centre (through walls)
GOAL_BEARING = "goal_bearing"  # std_msgs/Float64, rad, robot frame, CCW positive, [-pi, pi]
GOAL = "goal"  # geometry_msgs/PointStamped, the goal in the odom frame
ODOM = "odom"  # nav_msgs/Odometry, ground truth: odom -> <robot>/base_link
POSE = "pose"  # geometry_msgs/PoseStamped, ground truth in the map frame
COLLISION = "collision"  # std_msgs/Bool, sticky crash flag
STATUS = "status"  # neatnav_interfaces/msg/EpisodeStatus; last of a tick
WHEEL_SPEEDS = "wheel_speeds_cm_s"  # std_msgs/Float64MultiArray [left, right] cm/s (subscribed)
CMD_VEL = "cmd_vel"  # geometry_msgs/Twist, m/s and rad/s (subscribed)
RESET_SERVICE = "reset_episode"  # neatnav_interfaces/srv/ResetEpisode
LOAD_SERVICE = "load_environment"  # neatnav_interfaces/srv/LoadEnvironment
STATUS_SERVICE = "episode_status"  # neatnav_interfaces/srv/GetEpisodeStatus (for monitors)
RECORDED_TICK = "recorded_tick"  # std_msgs/UInt32MultiArray [episode, tick]: a lockstep recorder's ack
# Shared by every robot (absolute names).
CLOCK = "/clock"  # rosgraph_msgs/Clock, sim time
TF = "/tf"  # tf2_msgs/TFMessage: odom -> <robot>/base_link per tick
TF_STATIC = "/tf_static"  # tf2_msgs/TFMessage, latched: map -> odom, base_link -> proximity
MAP = "/map"  # nav_msgs/OccupancyGrid, latched, frame map
# Frames (REP 105). The simulator's odometry is ground truth, so map -> odom is the identity.

SENSOR_PRESETS: dict[str, SensorConfig] = {
    "evolved_12": EVOLVED_12,
    "ibug_24": IBUG_24,
    "range_only": RANGE_ONLY,
}
# Beam groups of presets with several (footbot_sim.ros_msgs.scan_groups): the I-Bug ring and front wedge.
SCAN_GROUP_NAMES: dict[str, tuple[str, ...]] = {"ibug_24": ("ring", "wedge")}

# Reliable and deep: a real-time recorder (neatnav launch --rate K --record) that the OS stalls for a moment
# catches up on up to 1000 ticks (100 s of sim time) without losing one; in lockstep the simulator waits for
# the recorder instead (simulator_node's wait_for_recorder), whatever the depth.
SENSOR_QOS = QoSProfile(
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    durability=DurabilityPolicy.VOLATILE,
)
# Latched (tf2's static QoS, map_server's map QoS): a late subscriber still gets the last message.
LATCHED_QOS = QoSProfile(
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def base_frame(robot: str) -> str:
    """The robot's body frame, `<robot>/base_link`."""
    return topic(robot, "base_link")


def scan_frame(robot: str) -> str:
    """The proximity sensor frame, `<robot>/proximity`."""
    return topic(robot, "proximity")


def scan_topics(robot: str, sensors_name: str) -> list[tuple[str, ScanGroup]]:
    """(topic, beam group) of each LaserScan of a preset, in beam order; none for a preset without rays."""
    preset = sensor_preset(sensors_name)
    groups = scan_groups(tuple(preset.ray_angles), SCAN_GROUP_NAMES.get(sensors_name, ()))
    return [(topic(robot, f"{PROXIMITY}/{g.name}" if g.name else PROXIMITY), g) for g in groups]


def quiet_pub() -> PublisherEventCallbacks:
    """No QoS-event handlers: each one is an entity the executor walks on every wake-up (~2x per tick)."""
    return PublisherEventCallbacks(use_default_callbacks=False)


def quiet_sub() -> SubscriptionEventCallbacks:
    """Subscription event callbacks without rclpy's default QoS-incompatibility log lines."""
    return SubscriptionEventCallbacks(use_default_callbacks=False)


def publisher(node: Node, msg_type: Any, name: str, qos: QoSProfile = SENSOR_QOS) -> Any:
    """A publisher with our QoS (default SENSOR_QOS) and quiet event callbacks."""
    return node.create_publisher(msg_type, name, qos, event_callbacks=quiet_pub())


def subscription(node: Node, msg_type: Any, name: str, callback: Callable[[Any], None]) -> Any:
    """A SENSOR_QOS subscription with quiet event callbacks."""
    return node.create_subscription(msg_type, name, callback, SENSOR_QOS, event_callbacks=quiet_sub())


def sensor_preset(name: str) -> SensorConfig:
    """The sensor preset of a `sensors` parameter (ValueError listing the presets for an unknown name)."""
    try:
        return SENSOR_PRESETS[name]
    except KeyError:
        raise ValueError(
            f"parameter 'sensors': unknown preset {name!r} (expected one of {', '.join(SENSOR_PRESETS)})"
        ) from None


def topic(robot: str, name: str) -> str:
    """`<robot>/<name>` (relative, so a node namespace applies); `name` alone for an empty robot."""
    return f"{robot.strip('/')}/{name}" if robot.strip("/") else name


def ensure_local_discovery() -> None:
    """Nodes stay on loopback unless the caller decided otherwise (LOCALHOST discovery, and neatnav's
    Fast DDS profile binding every socket to 127.0.0.1: ros_config.apply_loopback_profile); publish
    synchronously."""
    from footbot_sim.ros_config import apply_loopback_profile

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    apply_loopback_profile(os.environ)
    # Fast DDS hands asynchronous writes to a sender thread: ~2x the lockstep round trip (bench ros).
    os.environ.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "SYNCHRONOUS")


def run_node(make_node: Callable[[], Node], argv: Sequence[str] | None = None) -> int:
    """init, build, spin until SIGINT/SIGTERM/shutdown, clean up; configuration errors exit 2 with one line.

    A node stops cleanly (no traceback, exit status 0) on one SIGINT, on two in a row (a terminal's Ctrl-C
    plus the one `ros2 launch` sends to its processes) and on SIGTERM: the first stop signal ends the spin,
    and from then on SIGINT and SIGTERM are ignored while the node cleans up and the interpreter exits (the
    clean-up is bounded by CLEANUP_LIMIT_S, see `_exit_if_cleanup_hangs`)."""
    ensure_local_discovery()
    rclpy.init(args=list(sys.argv if argv is None else argv))
    node: Node | None = None
    code = 0
    try:
        try:
            node = make_node()
            rclpy.spin(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except (ValueError, FileNotFoundError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = 2
        finally:
            ignore_stop_signals()
            _clean_up(node)
    except KeyboardInterrupt:  # a second SIGINT in the instant before the signals were ignored
        ignore_stop_signals()
        _clean_up(node)
    return code


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def ignore_stop_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on (main thread). Left to Python's handlers, a second SIGINT would
    raise KeyboardInterrupt inside the clean-up, and either signal would kill the process during the
    interpreter's exit, which resets the handlers it had set to the default action: status -2 or -15."""
    for signum in STOP_SIGNALS:
        with contextlib.suppress(ValueError):  # not the main thread: its signals are not ours to set
            signal.signal(signum, signal.SIG_IGN)


def _clean_up(node: Node | None) -> None:
    """Close the node's own work, destroy it and shut rclpy down (the ROS part bounded by the watchdog)."""
    if node is not None:
        close = getattr(node, "close", None)
        if callable(close):
            close()  # the node's own work (a manager's run, a worker's batch) is not hurried
    _exit_if_cleanup_hangs(CLEANUP_LIMIT_S)
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()
    ignore_stop_signals()  # in case rclpy's shutdown gave the signals back to the handlers it found


# Seen once in the tests: a node stopped by SIGINT spun for good inside destroy_node (in the DDS
# participant's teardown), at one core's full load. Only the ROS teardown is left by then: exit anyway.
CLEANUP_LIMIT_S = 10.0


def _exit_if_cleanup_hangs(limit_s: float) -> None:
    def watchdog() -> None:
        time.sleep(limit_s)
        print(
            f"warning: node clean-up took over {limit_s:g} s (DDS teardown); exiting without it",
            file=sys.stderr,
        )
        sys.stderr.flush()
        os._exit(0)

    threading.Thread(target=watchdog, name="cleanup-watchdog", daemon=True).start()
