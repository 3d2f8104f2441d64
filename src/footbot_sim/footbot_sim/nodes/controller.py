"""A controller node: sensor topics in, `wheel_speeds_cm_s` out, around any footbot_sim BatchedPolicy (n = 1).

Inputs per tick (parameter `sensor_source`):
- "scan" (default): the proximity LaserScan(s) of the preset (float32 ranges from the robot centre; one
  per group of evenly spaced beams) and `status` (neatnav_interfaces/msg/EpisodeStatus, the last message
  of the simulator's tick; it carries the tick's exact range_cm, bearing and ground-truth pose, the
  values behind goal_range, goal_bearing and odom). Few subscriptions keep the lockstep round trip short.
- "status": `status` alone, whose `proximity` field holds the raw float64 readings: one message per tick
  (the fastest lockstep loop) and bit-identical to the in-process run.

Synchronisation. The controller acts once per (episode, tick), when that tick's status and scans stamped
with that tick have all arrived. In lockstep the simulator waits for the answer, so exactly one tick is in
flight and the observation is exact. Tick 0 (a new episode) resets the policy and is answered with zero
speeds, which triggers tick 1 (ARGoS moves tick 1 with zero command). Finished episodes get no answer.
A command is held until the simulator's subscription is matched (a command sent before would be lost
and a lockstep simulator would wait for it for good); a resent frame already answered is ignored.
Output: `wheel_speeds_cm_s` (std_msgs/Float64MultiArray [left, right] cm/s), the original controllers'
interface, so the loop is exact; `cmd_vel` (SI) is for teleop and other ROS drivers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64MultiArray

from footbot_sim.engine import Observation
from footbot_sim.nodes import common
from footbot_sim.ros_msgs import (
    MessageError,
    finite_float,
    observation_vector,
    ranges_to_proximity,
    stamp_to_tick,
)
from neatnav_interfaces.msg import EpisodeStatus

# make_policy(node) -> (BatchedPolicy, sensor preset name it expects); may read the node's parameters.
PolicyFactory = Callable[[Node], tuple[Any, str]]


class ControllerNode(Node):
    """Runs the policy that `make_policy` builds once the node (and so its parameters) exists."""

    def __init__(self, node_name: str, make_policy: PolicyFactory) -> None:
        # No parameter services: fewer entities per executor wake-up (parameters come from --ros-args).
        super().__init__(node_name, start_parameter_services=False)
        robot = str(self.declare_parameter("robot_name", "bot0").value)
        self.sensor_source = str(self.declare_parameter("sensor_source", "scan").value)
        if self.sensor_source not in ("scan", "status"):
            raise ValueError(f"parameter 'sensor_source': expected scan | status, not {self.sensor_source!r}")
        self.policy, self.expected_sensors = make_policy(self)
        self.origin_radius_m = common.sensor_preset(self.expected_sensors).ray_origin_radius_m
        # One robot: numba's parallel kernels would only add thread wake-ups (and steal the simulator's core).
        import numba

        numba.set_num_threads(1)
        self.pstate: Any = None
        self.pending: EpisodeStatus | None = None
        self.last_acted: tuple[int, int] | None = None
        self.ticks_acted = 0
        self._warned_sensors = False
        groups = common.scan_topics(robot, self.expected_sensors) if self.sensor_source == "scan" else []
        self.scans: list[LaserScan | None] = [None] * len(groups)
        self.scan_sizes = [group.size for _, group in groups]
        for index, (topic, _) in enumerate(groups):
            common.subscription(self, LaserScan, topic, self._scan_callback(index))
        common.subscription(self, EpisodeStatus, common.topic(robot, common.STATUS), self._on_status)
        self.pub_wheels = common.publisher(self, Float64MultiArray, common.topic(robot, common.WHEEL_SPEEDS))
        self._held: Float64MultiArray | None = None  # the newest command, until a simulator listens
        self._hold_timer: Any = None

    def _scan_callback(self, index: int) -> Callable[[LaserScan], None]:
        def on_scan(msg: LaserScan) -> None:
            self.scans[index] = msg
            self._try_act()

        return on_scan

    def _on_status(self, status: EpisodeStatus) -> None:
        if (status.episode, status.tick) == self.last_acted:
            return  # a resent frame we already answered
        if status.sensors != self.expected_sensors and not self._warned_sensors:
            self._warned_sensors = True
            self.get_logger().warning(
                f"simulator sensors {status.sensors!r}, this controller expects {self.expected_sensors!r}"
            )
        self.pending = status
        self._try_act()

    def _ready(self, status: EpisodeStatus) -> bool:
        if status.tick == 0 or self.sensor_source == "status":
            return True
        return all(scan is not None and stamp_to_tick(scan.header) == status.tick for scan in self.scans)

    def _try_act(self) -> None:
        status = self.pending
        if status is None or not self._ready(status):
            return
        self.pending = None
        self.last_acted = (status.episode, status.tick)
        if status.done:
            return
        if status.tick == 0:
            self.pstate = self.policy.reset(1)
            self._publish(np.zeros(2))
            return
        try:
            obs = self.observation(status)
        except MessageError as exc:
            self.get_logger().warning(f"tick {status.tick}: malformed sensor message, no command: {exc}")
            return
        if self.pstate is None:  # joined mid-episode: start a fresh policy
            self.pstate = self.policy.reset(1)
        self.pstate, wheels = self.policy.act(self.pstate, obs)
        self.ticks_acted += 1
        self._publish(np.asarray(wheels, dtype=np.float64).reshape(-1))

    def _proximity(self, status: EpisodeStatus) -> np.ndarray:
        if self.sensor_source == "status":
            values = np.array(status.proximity, dtype=np.float64)
            if not np.isfinite(values).all() or (values < 0).any():
                raise MessageError("status.proximity: readings must be finite and >= 0")
            return values
        parts = [
            ranges_to_proximity(scan.ranges, self.origin_radius_m, expected=size)  # type: ignore[union-attr]
            for scan, size in zip(self.scans, self.scan_sizes, strict=True)
        ]
        return np.concatenate(parts) if parts else np.zeros(0)

    def observation(self, status: EpisodeStatus) -> Observation:
        """The n = 1 Observation of a tick: proximity from the scans (or `status`), the rest from `status`.

        Raises MessageError on a non-finite or negative reading.
        """
        fields = observation_vector(
            proximity=self._proximity(status),
            range_cm=finite_float(status.range_cm, "status.range_cm"),
            bearing=finite_float(status.bearing, "status.bearing"),
            x=finite_float(status.x, "status.x"),
            y=finite_float(status.y, "status.y"),
            yaw=finite_float(status.yaw, "status.yaw"),
            collided=bool(status.collided),
            done=False,
        )
        return Observation(**fields)

    def _publish(self, wheels: np.ndarray) -> None:
        message = Float64MultiArray(data=[float(wheels[0]), float(wheels[1])])
        if self.pub_wheels.get_subscription_count() == 0:
            # The simulator's subscription is not matched yet (discovery is still going on): the command
            # would be lost (volatile QoS), and a lockstep simulator would wait for it forever. Hold it.
            self._held = message
            if self._hold_timer is None:
                self._hold_timer = self.create_timer(0.02, self._send_held)
            return
        self.pub_wheels.publish(message)

    def _send_held(self) -> None:
        if self._held is None or self.pub_wheels.get_subscription_count() == 0:
            return
        self.pub_wheels.publish(self._held)
        self._held = None
        self._hold_timer.cancel()
        self.destroy_timer(self._hold_timer)
        self._hold_timer = None
