"""A controller node: sensor topics in, `wheel_speeds` out, around any footbot_sim BatchedPolicy (n = 1).

Synchronisation. The simulator publishes a tick's topics with `status` last. The controller acts once per
(episode, tick): when the status has arrived and every other sensor topic has delivered a message since
the last action, whose stamp (where the type has one) is the status tick. In lockstep the simulator waits
for the answer, so exactly one tick is in flight and the assembled observation is exact. Tick 0 (a new
episode) resets the policy and is answered with zero speeds, which triggers tick 1 (ARGoS moves tick 1
with zero command). Finished episodes get no answer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, Float64MultiArray, String

from footbot_sim.engine import Observation
from footbot_sim.nodes import common
from footbot_sim.ros_msgs import (
    EpisodeStatus,
    MessageError,
    finite_float,
    observation_vector,
    quaternion_to_yaw,
    ranges_to_proximity,
    stamp_to_tick,
)

_STAMPED = (common.PROXIMITY, common.ODOM)
_TOPICS = (common.PROXIMITY, common.GOAL_RANGE, common.GOAL_BEARING, common.ODOM, common.COLLISION)


class ControllerNode(Node):
    """Subclasses set `self.policy` (a BatchedPolicy) and `self.expected_sensors` (preset name)."""

    def __init__(self, node_name: str, policy: Any, expected_sensors: str) -> None:
        super().__init__(node_name)
        robot = str(self.declare_parameter("robot_name", "bot0").value)
        self.policy = policy
        self.expected_sensors = expected_sensors
        self.pstate: Any = None
        self.latest: dict[str, Any] = {}
        self.fresh: set[str] = set()
        self.pending: EpisodeStatus | None = None
        self.last_acted: tuple[int, int] | None = None
        self.ticks_acted = 0
        self._warned_sensors = False
        qos = common.SENSOR_QOS
        types = {common.PROXIMITY: LaserScan, common.GOAL_RANGE: Float64, common.GOAL_BEARING: Float64,
                 common.ODOM: Odometry, common.COLLISION: Bool}
        for name in _TOPICS:
            self.create_subscription(types[name], common.topic(robot, name), self._keeper(name), qos)
        self.create_subscription(String, common.topic(robot, common.STATUS), self._on_status, qos)
        wheels_topic = common.topic(robot, common.WHEEL_SPEEDS)
        self.pub_wheels = self.create_publisher(Float64MultiArray, wheels_topic, qos)

    def _keeper(self, name: str) -> Any:
        def keep(msg: Any) -> None:
            self.latest[name] = msg
            self.fresh.add(name)
            self._try_act()
        return keep

    def _on_status(self, msg: String) -> None:
        try:
            status = EpisodeStatus.from_json(msg.data)
        except MessageError as exc:
            self.get_logger().warning(f"ignored status: {exc}")
            return
        if (status.episode, status.tick) == self.last_acted:
            self.fresh.clear()  # a resent frame we already answered
            return
        if status.sensors != self.expected_sensors and not self._warned_sensors:
            self._warned_sensors = True
            self.get_logger().warning(f"simulator sensors {status.sensors!r}, this controller expects "
                                      f"{self.expected_sensors!r}")
        self.pending = status
        self._try_act()

    def _ready(self, status: EpisodeStatus) -> bool:
        if status.tick == 0:
            return True
        if not self.fresh.issuperset(_TOPICS):
            return False
        return all(stamp_to_tick(self.latest[name].header) == status.tick for name in _STAMPED)

    def _try_act(self) -> None:
        status = self.pending
        if status is None or not self._ready(status):
            return
        self.pending = None
        self.fresh.clear()
        self.last_acted = (status.episode, status.tick)
        if status.done:
            return
        if status.tick == 0:
            self.pstate = self.policy.reset(1)
            self._publish(np.zeros(2))
            return
        try:
            obs = self.observation()
        except MessageError as exc:
            self.get_logger().warning(f"tick {status.tick}: malformed sensor message, no command: {exc}")
            return
        if self.pstate is None:   # joined mid-episode: start a fresh policy
            self.pstate = self.policy.reset(1)
        self.pstate, wheels = self.policy.act(self.pstate, obs)
        self.ticks_acted += 1
        self._publish(np.asarray(wheels, dtype=np.float64).reshape(-1))

    def observation(self) -> Observation:
        scan, odom = self.latest[common.PROXIMITY], self.latest[common.ODOM]
        pose = odom.pose.pose
        fields = observation_vector(
            proximity=ranges_to_proximity(scan.ranges),
            range_cm=finite_float(self.latest[common.GOAL_RANGE].data, common.GOAL_RANGE),
            bearing=finite_float(self.latest[common.GOAL_BEARING].data, common.GOAL_BEARING),
            x=finite_float(pose.position.x, common.ODOM), y=finite_float(pose.position.y, common.ODOM),
            yaw=quaternion_to_yaw(pose.orientation),
            collided=bool(self.latest[common.COLLISION].data), done=False,
        )
        return Observation(**fields)

    def _publish(self, wheels: np.ndarray) -> None:
        self.pub_wheels.publish(Float64MultiArray(data=[float(wheels[0]), float(wheels[1])]))
