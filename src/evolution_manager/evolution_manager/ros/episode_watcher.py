"""The in-process side of `neatnav launch`: start the episode, watch `status`, record every topic to MCAP.

Messages are recorded as the raw CDR bytes that arrived (like rosbag2), with sim time as log time (their
own stamp, else the latest /clock: `evolution_manager.ros.bag.SimTimeLog`) and each topic's offered QoS as
channel metadata. /tf_static and /map are latched: subscribed transient-local, they arrive on matching.

One simulator and one controller per episode: before the reset and every half second while it runs, the
watcher counts the publishers of the simulator's topics (/clock, /tf, /map, `<robot>/status`, ...), the
servers of its services and the publishers of the command topics, and ends the episode with a one-line
`DuplicateNodeError` naming the extra nodes when another simulator or controller shares the domain (its
ticks would interleave with ours, its time limit would end our episode). Each status (topic or service
answer) is also checked on its own before it counts: it must carry this episode's environment name and the
episode number the reset answered, so that a status of another simulator (another maze, or its own episode
count) is told apart even before discovery has shown its publisher.

In lockstep the recording is complete by construction (`acknowledge`): once every per-tick topic of a tick
and both latched topics are written, the watcher publishes [episode, tick] on `<robot>/recorded_tick`, and
the simulator (parameter wait_for_recorder) does not step before it has that acknowledgement.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import rclpy
from footbot_sim.nodes import common
from footbot_sim.ros_msgs import status_to_dict
from geometry_msgs.msg import PointStamped, PoseStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, Float64MultiArray, UInt32MultiArray
from tf2_msgs.msg import TFMessage

from evolution_manager.ros.bag import (
    EpisodeRecorder,
    SimTimeLog,
    cdr_stamp_ns,
    qos_profiles_yaml,
    stamp_layout,
)
from neatnav_interfaces.msg import EpisodeStatus
from neatnav_interfaces.srv import GetEpisodeStatus, ResetEpisode

# Commands come from the controller; every other topic of an episode from the simulator.
COMMAND_TOPICS = 2
TICK_NS = 100_000_000  # one control tick of sim time (10 Hz)
LATCHED_TOPICS = frozenset({common.TF_STATIC, common.MAP})  # published once, not per tick


def episode_topics(robot: str, sensors: str) -> list[tuple[str, Any, str, QoSProfile]]:
    """(absolute topic, message class, datatype, QoS) of everything one robot's episode publishes."""

    def own(name: str) -> str:
        return "/" + common.topic(robot, name)

    scans = [
        ("/" + topic, LaserScan, "sensor_msgs/msg/LaserScan")
        for topic, _ in common.scan_topics(robot, sensors)
    ]
    topics = [
        (common.CLOCK, Clock, "rosgraph_msgs/msg/Clock"),
        (common.TF, TFMessage, "tf2_msgs/msg/TFMessage"),
        *scans,
        (own(common.GOAL_RANGE), Float64, "std_msgs/msg/Float64"),
        (own(common.GOAL_BEARING), Float64, "std_msgs/msg/Float64"),
        (own(common.GOAL), PointStamped, "geometry_msgs/msg/PointStamped"),
        (own(common.ODOM), Odometry, "nav_msgs/msg/Odometry"),
        (own(common.POSE), PoseStamped, "geometry_msgs/msg/PoseStamped"),
        (own(common.COLLISION), Bool, "std_msgs/msg/Bool"),
        (own(common.STATUS), EpisodeStatus, "neatnav_interfaces/msg/EpisodeStatus"),
    ]
    latched = [
        (common.TF_STATIC, TFMessage, "tf2_msgs/msg/TFMessage"),
        (common.MAP, OccupancyGrid, "nav_msgs/msg/OccupancyGrid"),
    ]
    commands = [
        (own(common.WHEEL_SPEEDS), Float64MultiArray, "std_msgs/msg/Float64MultiArray"),
        (own(common.CMD_VEL), Twist, "geometry_msgs/msg/Twist"),
    ]
    assert len(commands) == COMMAND_TOPICS
    return (
        [(*t, common.SENSOR_QOS) for t in topics]
        + [(*t, common.LATCHED_QOS) for t in latched]
        + [(*t, common.SENSOR_QOS) for t in commands]
    )


def episode_services(robot: str) -> list[str]:
    """The simulator's services (neatnav_interfaces/srv: ResetEpisode, LoadEnvironment, GetEpisodeStatus)."""
    return [
        "/" + common.topic(robot, name)
        for name in (common.RESET_SERVICE, common.LOAD_SERVICE, common.STATUS_SERVICE)
    ]


def offered_qos(profile: QoSProfile) -> dict[str, Any]:
    """An rclpy QoSProfile as `evolution_manager.ros.bag.qos_profiles_yaml` takes it."""
    return {
        "history": profile.history.name,
        "depth": profile.depth,
        "reliability": profile.reliability.name,
        "durability": profile.durability.name,
        "liveliness": profile.liveliness.name,
        "deadline_ns": profile.deadline.nanoseconds,
        "lifespan_ns": profile.lifespan.nanoseconds,
        "liveliness_lease_duration_ns": profile.liveliness_lease_duration.nanoseconds,
    }


CHECK_EVERY_S = 0.5  # how often a running episode looks for a second simulator or controller
SETTLE_S = 0.5  # before the reset, the graph must stay unchanged this long (a second node's endpoints)
MAX_SETTLE_S = 3.0  # ... but the reset waits no longer than this for it


class DuplicateNodeError(ValueError):
    """Another simulator or controller publishes or serves what this episode uses (one line)."""


@dataclass
class EpisodeOutcome:
    """How one launched episode ended."""

    status: dict[str, Any] | None  # the last status (footbot_sim.ros_msgs.status_to_dict; done at the end)
    wall_s: float  # from the reset call to the final status
    timed_out: bool
    recorded_messages: int
    # Recording only: per stamped per-tick topic, how many of the ticks 0..final tick are not in the bag.
    dropped_ticks: dict[str, int] = field(default_factory=dict)


class EpisodeWatcher(Node):
    """The launcher's node: resets the episode, polls or records its topics (acknowledging each tick)."""

    def __init__(
        self,
        robot: str,
        recorder: EpisodeRecorder | None,
        sensors: str = "evolved_12",
        acknowledge: bool = False,
        env_name: str | None = None,
    ) -> None:
        super().__init__("neatnav_launch")
        self.robot = robot
        self.sensors = sensors
        # What every status of our simulator carries: the environment's name and (once reset) the episode.
        self.env_name = env_name
        self.episode: int | None = None
        self.simulator: str | None = None  # our simulator's instance, from its reset answer
        self.foreign: str | None = None  # the first status seen of another simulator
        self.recorder = recorder
        self.status: dict[str, Any] | None = None
        self.last_message_at = time.monotonic()
        self.sim_time = SimTimeLog()
        self.subs = []
        self._qos: dict[str, str] = {}
        self.ticks: dict[str, set[int]] = {}  # stamped topics: the ticks recorded (completeness check)
        # Acknowledging (recording only): what of the latest status's tick is written so far.
        self.ack_pub = None
        if acknowledge and recorder is not None:
            ack_topic = common.topic(robot, common.RECORDED_TICK)
            self.ack_pub = common.publisher(self, UInt32MultiArray, ack_topic)
        per_tick = episode_topics(robot, sensors)[: -len(LATCHED_TOPICS) - COMMAND_TOPICS]
        self._stamped = {topic for topic, _, datatype, _ in per_tick if stamp_layout(datatype) is not None}
        self._unstamped = {topic for topic, *_ in per_tick} - self._stamped
        self._latest: dict[str, int] = {}  # stamped topic -> tick of its latest message
        self._fresh: set[str] = set()  # unstamped topics heard since the last acknowledgement
        self._latched: set[str] = set()
        self._frame: tuple[int, int] | None = None  # (episode, tick) of the latest status, not yet acked
        # Without a recorder nothing is heard: the status is polled (every listener costs the simulator).
        for topic, msg_type, datatype, qos in episode_topics(robot, sensors) if recorder is not None else ():
            callback = self._recording(topic, datatype, msg_type is EpisodeStatus)
            self.subs.append(self.create_subscription(msg_type, topic, callback, qos, raw=True))
        self.reset_client = self.create_client(ResetEpisode, common.topic(robot, common.RESET_SERVICE))
        self.status_client = self.create_client(GetEpisodeStatus, common.topic(robot, common.STATUS_SERVICE))

    def _recording(self, topic: str, datatype: str, is_status: bool) -> Any:
        def on_message(data: bytes) -> None:
            self.last_message_at = time.monotonic()
            if self.recorder is not None:
                qos = self._qos.get(topic)
                if qos is None:  # rosbag2 stores what the publishers offer, once per topic
                    infos = self.get_publishers_info_by_topic(topic)
                    qos = self._qos[topic] = qos_profiles_yaml([offered_qos(i.qos_profile) for i in infos])
                self.recorder.write(topic, datatype, data, self.sim_time.log_time(datatype, data), qos)
                stamp = cdr_stamp_ns(datatype, data)
                if topic in LATCHED_TOPICS:
                    self._latched.add(topic)
                elif stamp is not None:
                    tick = round(stamp / TICK_NS)
                    self.ticks.setdefault(topic, set()).add(tick)
                    self._latest[topic] = tick
                elif topic in self._unstamped:
                    self._fresh.add(topic)
            if is_status and self.take_status(status_to_dict(deserialize_message(data, EpisodeStatus))):
                assert self.status is not None
                self._frame = (int(self.status["episode"]), int(self.status["tick"]))
            if self.ack_pub is not None:
                self._acknowledge()

        return on_message

    def _acknowledge(self) -> None:
        """Tell the simulator the latest status's tick is written, once every per-tick topic has it.

        Stamped topics must carry that tick; unstamped ones (Float64, Bool) must have been heard since the
        previous acknowledgement: the simulator publishes no further tick before it, so that message is
        this tick's. A resent frame is acknowledged again (the simulator may have missed the first).
        """
        if self._frame is None or self.ack_pub is None:
            return
        episode, tick = self._frame
        if len(self._latched) < len(LATCHED_TOPICS) or self._fresh != self._unstamped:
            return
        if any(self._latest.get(topic) != tick for topic in self._stamped):
            return
        self.ack_pub.publish(UInt32MultiArray(data=[episode, tick]))
        self._fresh.clear()
        self._frame = None

    def graph(self) -> tuple[Any, ...]:
        """What discovery has shown of the episode's nodes: their names, and the publishers and servers of
        the episode's topics and services (unchanged for a while: discovery has settled)."""
        topics = [topic for topic, *_ in episode_topics(self.robot, self.sensors)]
        return (
            tuple(sorted(self.get_node_names_and_namespaces())),
            tuple(self.count_publishers(topic) for topic in topics),
            tuple(self.count_services(service) for service in episode_services(self.robot)),
        )

    def _publisher_nodes(self, topic: str) -> list[str]:
        """Full names of the nodes publishing `topic` (one entry per publisher; "a node not yet named" for
        one whose endpoints were discovered before its node's name)."""
        infos = self.get_publishers_info_by_topic(topic)
        return sorted(
            f"{i.node_namespace.rstrip('/')}/{i.node_name}"
            if "_UNKNOWN_" not in i.node_name
            else "a node not yet named"
            for i in infos
        )

    def _server_nodes(self, service: str) -> list[str]:
        """Full names of the nodes that serve `service` (resolved: absolute); "a node not yet named" for a
        server whose node's name discovery has not shown yet."""
        names = []
        for name, namespace in self.get_node_names_and_namespaces():
            with contextlib.suppress(Exception):  # a node that left meanwhile
                served = self.get_service_names_and_types_by_node(name, namespace)
                if any(served_name == service for served_name, _ in served):
                    names.append(f"{namespace.rstrip('/')}/{name}")
        unnamed = max(0, self.count_services(service) - len(names))
        return sorted(names) + ["a node not yet named"] * unnamed

    def check_alone(self) -> None:
        """DuplicateNodeError when a second publisher of a simulator topic or a command topic, or a second
        server of a simulator service, is on the domain (one line naming the topic and the nodes)."""
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        advice = f"on ROS_DOMAIN_ID={domain}: give this episode a domain of its own (--domain-id)"
        if self.foreign is not None:
            status = "/" + common.topic(self.robot, common.STATUS)
            raise DuplicateNodeError(f"another simulator answers for {status} ({self.foreign}) {advice}")
        own = [topic for topic, *_ in episode_topics(self.robot, self.sensors)]
        for topic in own[:-COMMAND_TOPICS]:  # what the simulator alone publishes
            if self.count_publishers(topic) > 1:
                nodes = ", ".join(self._publisher_nodes(topic))
                raise DuplicateNodeError(f"another simulator publishes {topic} ({nodes}) {advice}")
        for service in episode_services(self.robot):
            if self.count_services(service) > 1:
                nodes = ", ".join(self._server_nodes(service))
                raise DuplicateNodeError(f"another simulator serves {service} ({nodes}) {advice}")
        commands = own[-COMMAND_TOPICS:]
        publishers = [node for topic in commands for node in self._publisher_nodes(topic)]
        if sum(self.count_publishers(topic) for topic in commands) > 1:
            topics = " and ".join(commands)
            raise DuplicateNodeError(
                f"another controller publishes {topics} ({', '.join(publishers)}) {advice}"
            )

    def dropped_ticks(self, final_tick: int) -> dict[str, int]:
        """Per stamped topic, the ticks of 0..final_tick that never reached the recorder (none: {})."""
        expected = set(range(final_tick + 1))
        missing = {topic: len(expected - ticks) for topic, ticks in self.ticks.items()}
        return {topic: n for topic, n in sorted(missing.items()) if n}

    def ready(self, recording: bool) -> bool:
        """The simulator serves resets, a controller publishes, and (if recording) every topic matched."""
        if not self.reset_client.service_is_ready():
            return False
        if (
            self.count_publishers(common.topic(self.robot, common.WHEEL_SPEEDS)) < 1
            and self.count_publishers(common.topic(self.robot, common.CMD_VEL)) < 1
        ):
            return False
        # The simulator listens for acknowledgements (else tick 0 would go out unwaited for).
        if self.ack_pub is not None and self.ack_pub.get_subscription_count() < 1:
            return False
        # Every simulator topic has its publisher matched (commands come from the controller).
        return all(sub.get_publisher_count() >= 1 for sub in self.subs[: len(self.subs) - COMMAND_TOPICS])

    def poll_status(self) -> None:
        """Ask the simulator for its latest status (the monitor path when nothing is recorded)."""
        future = self.status_client.call_async(GetEpisodeStatus.Request())
        rclpy.spin_until_future_complete(self, future, timeout_sec=2.0)
        answer = future.result() if future.done() else None
        if answer is not None and answer.available and self.take_status(status_to_dict(answer.status)):
            self.last_message_at = time.monotonic()

    def take_status(self, status: dict[str, Any]) -> bool:
        """Make `status` the latest if it is our simulator's; else drop it. Another environment or robot
        name, or an episode after the one our reset started, is another simulator's: noted in `foreign`
        (check_alone then raises). An earlier episode is a stale one of ours, still in flight."""
        theirs = [
            f"{key} {status[key]!r}"
            for key, ours in (("simulator", self.simulator), ("env", self.env_name), ("robot", self.robot))
            if ours is not None and status[key] != ours
        ]
        if self.episode is not None and int(status["episode"]) > self.episode:
            theirs.append(f"episode {status['episode']} after ours ({self.episode})")
        if theirs:
            self.foreign = self.foreign or ", ".join(theirs)
            return False
        if self.episode is not None and int(status["episode"]) != self.episode:
            return False
        self.status = status
        return True


@contextlib.contextmanager
def ros_session() -> Iterator[None]:
    """rclpy initialised (default context, no arguments) for the block, shut down after it.

    SIGINT and SIGTERM end the block as a KeyboardInterrupt (the caller's clean stop: nodes stopped, bag
    closed, `neatnav: interrupted`), never through rclpy's own handlers, whose shutdown of the context
    under a spinning node surfaced as an ExternalShutdownException traceback.
    """
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    previous = signal.getsignal(signal.SIGTERM)
    in_main = threading.current_thread() is threading.main_thread()
    if in_main:
        signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
        rclpy.try_shutdown()


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def watch_episode(
    robot: str,
    recorder: EpisodeRecorder | None,
    timeout_s: float,
    ready_timeout_s: float = 180.0,
    check: Callable[[], None] | None = None,
    sensors: str = "evolved_12",
    progress: Callable[[dict[str, Any]], None] | None = None,
    acknowledge: bool = False,
    env_name: str | None = None,
) -> EpisodeOutcome:
    """Wait for the nodes, reset the episode, spin until its final status; rclpy must be initialised.

    `check()` is called while waiting and may raise (the launcher uses it to report a node that died).
    The ready timeout is generous: a node's first start compiles its numba kernels into the disk cache.
    `sensors` (the simulator's preset) names the scan topics to record; `progress(status)` is called with
    each new status seen. `acknowledge` (recording a lockstep episode whose simulator has
    wait_for_recorder): publish each tick's acknowledgement on `<robot>/recorded_tick`. `env_name`: the
    environment's name, which every status of our simulator carries (None: not checked).
    """
    node = EpisodeWatcher(robot, recorder, sensors, acknowledge, env_name)
    check = check or (lambda: None)
    try:
        deadline = time.monotonic() + ready_timeout_s
        while not node.ready(recorder is not None):
            check()
            node.check_alone()
            if time.monotonic() > deadline:
                raise TimeoutError(f"nodes of robot {robot!r} did not come up within {ready_timeout_s:.0f} s")
            rclpy.spin_once(node, timeout_sec=0.05)
        # Before the reset (a second simulator would reset and run too), once discovery has settled: the
        # endpoints of a node that ran before ours may be announced after our own simulator's.
        graph, still_since, give_up = node.graph(), time.monotonic(), time.monotonic() + MAX_SETTLE_S
        while time.monotonic() - still_since < SETTLE_S and time.monotonic() < give_up:
            node.check_alone()
            rclpy.spin_once(node, timeout_sec=0.05)
            if (now := node.graph()) != graph:
                graph, still_since = now, time.monotonic()
        node.check_alone()
        future = node.reset_client.call_async(ResetEpisode.Request())
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        answer = future.result() if future.done() else None
        if answer is not None and answer.success:
            node.episode = int(answer.episode)  # every later status of ours carries it
            node.simulator = str(answer.simulator) or None  # and our simulator's instance
        started = time.monotonic()
        deadline = started + timeout_s
        timed_out = False
        node.status = None
        seen: dict[str, Any] | None = None
        checked = time.monotonic()
        while node.status is None or not node.status.get("done"):
            check()
            if time.monotonic() - checked > CHECK_EVERY_S:
                node.check_alone()
                checked = time.monotonic()
            if progress is not None and node.status is not None and node.status is not seen:
                seen = node.status
                progress(seen)
            if time.monotonic() > deadline:
                timed_out = True
                break
            if recorder is None:
                time.sleep(0.02)
                node.poll_status()
            else:
                rclpy.spin_once(node, timeout_sec=0.1)
        wall_s = time.monotonic() - started
        if progress is not None and node.status is not None and node.status is not seen:
            progress(node.status)
        # Drain what is still queued (other topics of the last tick) before the nodes are stopped.
        while recorder is not None and time.monotonic() - node.last_message_at < 0.3:
            rclpy.spin_once(node, timeout_sec=0.05)
        count = recorder.message_count if recorder is not None else 0
        dropped: dict[str, int] = (
            node.dropped_ticks(int(node.status["tick"])) if recorder and node.status else {}
        )
        return EpisodeOutcome(node.status, wall_s, timed_out, count, dropped)
    finally:
        node.destroy_node()
