"""footbot_sim simulator node: one robot in one environment, the batched engine with n = 1.

Parameters: `environment` (file: our JSON or an original PNG; empty = generate from `seed`), `seed`,
`sensors` (preset: evolved_12 | ibug_24 | range_only), `lockstep` (step once per command received) or
`real_time_factor` (1.0 = 10 Hz, k = k x 10 Hz), `robot_name` (topic prefix), `success_radius_m`,
`time_limit_ticks`, `max_wheel_cm_s` (< 0 = no clamp, the I-Bug bridge), `autostart` + `min_subscribers`
(start the first episode once that many nodes listen to `status`), `auto_reset`.

Each tick publishes proximity, goal_range, goal_bearing, odom, pose, collision and, last, status. Tick 1
moves with zero wheel speeds whatever was commanded (as in ARGoS); in lockstep a controller answers the
tick-0 frame with any command (zeros) to trigger it. Bad messages are rejected with a warning.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, Float64MultiArray, String
from std_srvs.srv import Trigger

from footbot_sim import engine
from footbot_sim.environment import Environment, generate_environment, load_environment
from footbot_sim.nodes import common
from footbot_sim.ros_msgs import (
    EpisodeStatus,
    MessageError,
    fill_laser_scan,
    fill_pose,
    set_stamp,
    twist_to_wheels,
    wheel_speeds_from_data,
    wheels_to_body_velocity,
)
from footbot_sim.world import WorldBatch

WORLD_FRAME = "world"


def load_or_generate(path: str, seed: int) -> Environment:
    if path:
        if not Path(path).is_file():
            raise FileNotFoundError(f"parameter 'environment': {path}: no such file")
        return load_environment(path)
    return generate_environment(int(seed))


class SimulatorNode(Node):
    def __init__(self) -> None:
        super().__init__("simulator")
        declare = self.declare_parameter
        declare("environment", "")
        declare("seed", 0)
        declare("sensors", "evolved_12")
        declare("lockstep", True)
        declare("real_time_factor", 1.0)
        declare("robot_name", "bot0")
        declare("success_radius_m", 1.0)
        declare("time_limit_ticks", 3000)
        declare("max_wheel_cm_s", 34.35)
        declare("autostart", True)
        declare("min_subscribers", 1)
        declare("auto_reset", False)
        value = self._param
        self.robot = str(value("robot_name"))
        self.sensors_name = str(value("sensors"))
        self.sensors = common.sensor_preset(self.sensors_name)
        clamp = float(value("max_wheel_cm_s"))
        self.params = engine.EpisodeParams(
            success_radius_m=float(value("success_radius_m")),
            time_limit_ticks=int(value("time_limit_ticks")),
            max_wheel_cm_s=None if clamp < 0 else clamp,
        )
        self.lockstep = bool(value("lockstep"))
        self.env = load_or_generate(str(value("environment")), int(value("seed")))
        self.worlds = WorldBatch.from_environments([self.env])
        self.pending_env: Environment | None = None
        self.state: engine.RobotState | None = None
        self.obs: engine.Observation | None = None
        self.episode = -1
        self.command = np.zeros((1, 2), dtype=np.float64)
        self.rejected = 0
        self._frame: list[tuple[Any, Any]] = []
        self._built: dict[int, Any] = {}
        self._active: set[int] = set()   # publishers with listeners, refreshed by the 0.2 s timer
        self._listeners = 0
        self._create_interfaces()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_timer(0.2, self._watch_listeners)
        if not self.lockstep:
            rate = float(value("real_time_factor"))
            if not (math.isfinite(rate) and rate > 0):
                raise ValueError(f"parameter 'real_time_factor': must be > 0, got {rate}")
            self.create_timer(engine.DT_S / rate, self._on_timer)
        pace = "lockstep" if self.lockstep else f"real time x{value('real_time_factor')}"
        self.get_logger().info(f"environment {self.env.name!r}, sensors {self.sensors_name}, {pace}")

    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    # ------------------------------------------------------------------------------------------ set-up
    def _create_interfaces(self) -> None:
        name = lambda t: common.topic(self.robot, t)  # noqa: E731
        self.pub_scan = common.publisher(self, LaserScan, name(common.PROXIMITY))
        self.pub_range = common.publisher(self, Float64, name(common.GOAL_RANGE))
        self.pub_bearing = common.publisher(self, Float64, name(common.GOAL_BEARING))
        self.pub_odom = common.publisher(self, Odometry, name(common.ODOM))
        self.pub_pose = common.publisher(self, PoseStamped, name(common.POSE))
        self.pub_collision = common.publisher(self, Bool, name(common.COLLISION))
        self.pub_status = common.publisher(self, String, name(common.STATUS))
        common.subscription(self, Float64MultiArray, name(common.WHEEL_SPEEDS), self._on_wheels)
        common.subscription(self, Twist, name(common.CMD_VEL), self._on_twist)
        self.create_service(Trigger, name(common.RESET_SERVICE), self._on_reset)
        self.create_service(Trigger, name(common.LOAD_SERVICE), self._on_load)
        self.create_service(Trigger, name(common.STATUS_SERVICE), self._on_status_query)

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        """Only `environment` may change at run time; it is loaded (and checked) here, used on the service."""
        for change in changes:
            if change.name != "environment":
                reason = f"{change.name} is read-only once started"
                return SetParametersResult(successful=False, reason=reason)
            try:
                self.pending_env = load_or_generate(str(change.value), int(self._param("seed")))
            except (ValueError, FileNotFoundError, OSError) as exc:
                self.get_logger().warning(f"rejected environment {change.value!r}: {exc}")
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------------------------------ episodes
    def start_episode(self) -> None:
        self.episode += 1
        self.state, self.obs = engine.reset(self.worlds, self.sensors, np.zeros(1, dtype=np.int32))
        self.command = np.zeros((1, 2), dtype=np.float64)
        self.publish_frame(refresh=True)  # listeners that joined since the last check hear tick 0

    def advance(self) -> None:
        if self.state is None or bool(self.state.done[0]):
            return
        # ARGoS applies the previous step's speeds, 0 on tick 1.
        command = np.zeros((1, 2)) if int(self.state.steps[0]) == 0 else self.command
        self.state, self.obs = engine.step(self.worlds, self.sensors, self.params, self.state, command)
        self.publish_frame()
        if bool(self.state.done[0]) and bool(self._param("auto_reset")):
            self.start_episode()

    def _on_timer(self) -> None:
        self.advance()

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.start_episode()
        response.success, response.message = True, f"episode {self.episode} started in {self.env.name}"
        return response

    def _on_status_query(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Polling alternative to the `status` topic: a monitor that is not a listener slows nothing."""
        response.success = bool(self._frame)
        response.message = self._frame[-1][1]().data if self._frame else "no episode yet"
        return response

    def _on_load(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.pending_env is None:
            try:
                self.pending_env = load_or_generate(str(self._param("environment")), int(self._param("seed")))
            except (ValueError, FileNotFoundError, OSError) as exc:
                self.get_logger().warning(f"load_environment failed: {exc}")
                response.success, response.message = False, str(exc)
                return response
        self.env, self.pending_env = self.pending_env, None
        self.worlds = WorldBatch.from_environments([self.env])
        self.start_episode()
        response.success, response.message = True, f"loaded {self.env.name}; episode {self.episode} started"
        return response

    def _watch_listeners(self) -> None:
        """Start once enough listeners are up; resend the frame to a listener that joined while we wait."""
        listeners = self.pub_status.get_subscription_count()
        self._active = {id(p) for p, _ in self._frame if p.get_subscription_count() > 0}
        joined = listeners > self._listeners
        self._listeners = listeners
        if self.state is None:
            if bool(self._param("autostart")) and listeners >= int(self._param("min_subscribers")):
                self.start_episode()
        elif joined and self.lockstep and not bool(self.state.done[0]):
            self._republish(refresh=True)

    # ------------------------------------------------------------------------------------------ commands
    def _apply_command(self, wheels: np.ndarray) -> None:
        self.command = wheels.reshape(1, 2)
        if self.lockstep:
            self.advance()

    def _on_wheels(self, msg: Float64MultiArray) -> None:
        try:
            wheels = wheel_speeds_from_data(msg.data)
        except MessageError as exc:
            self._reject(exc)
            return
        self._apply_command(wheels)

    def _on_twist(self, msg: Twist) -> None:
        try:
            wheels = twist_to_wheels(float(msg.linear.x), float(msg.angular.z))
        except MessageError as exc:
            self._reject(exc)
            return
        self._apply_command(wheels)

    def _reject(self, exc: Exception) -> None:
        self.rejected += 1
        self.get_logger().warning(f"rejected message ({self.rejected} so far): {exc}")

    # ------------------------------------------------------------------------------------------ output
    def publish_frame(self, refresh: bool = False) -> None:
        """Publish the tick's topics, status last; only topics someone listens to are built."""
        assert self.state is not None and self.obs is not None
        state, obs = self.state, self.obs
        tick = int(state.steps[0])
        x, y, yaw = float(state.x[0]), float(state.y[0]), float(state.yaw[0])
        base_frame = common.topic(self.robot, "base_link")

        def scan() -> LaserScan:
            return fill_laser_scan(LaserScan(), obs.proximity[0], self.sensors.ray_angles,
                                   self.sensors.ray_length_m, tick, base_frame)

        def odom() -> Odometry:
            msg = Odometry()
            set_stamp(msg.header, tick)
            msg.header.frame_id, msg.child_frame_id = WORLD_FRAME, base_frame
            fill_pose(msg.pose.pose, x, y, yaw)
            moving = tick > 0 and not bool(state.done[0])
            forward, turn = wheels_to_body_velocity(self.command[0]) if moving else (0.0, 0.0)
            msg.twist.twist.linear.x, msg.twist.twist.angular.z = forward, turn
            return msg

        def pose() -> PoseStamped:
            msg = PoseStamped()
            set_stamp(msg.header, tick)
            msg.header.frame_id = WORLD_FRAME
            fill_pose(msg.pose, x, y, yaw)
            return msg

        def status() -> String:
            goal = self.worlds.goal[0]
            payload = EpisodeStatus(
                robot=self.robot, episode=self.episode, tick=tick, done=bool(state.done[0]),
                success=bool(state.success[0]), collided=bool(state.collided[0]),
                path_length_m=float(state.path_length[0]),
                distance_m=float(math.hypot(goal[0] - x, goal[1] - y)), env=self.env.name,
                sensors=self.sensors_name, range_cm=float(obs.range_cm[0]), bearing=float(obs.bearing[0]),
                x=x, y=y, yaw=yaw, proximity=obs.proximity[0].tolist(),
            )
            return String(data=payload.to_json())

        self._frame = [
            (self.pub_scan, scan),
            (self.pub_range, lambda: Float64(data=float(obs.range_cm[0]))),
            (self.pub_bearing, lambda: Float64(data=float(obs.bearing[0]))),
            (self.pub_odom, odom),
            (self.pub_pose, pose),
            (self.pub_collision, lambda: Bool(data=bool(state.collided[0]))),
            (self.pub_status, status),
        ]
        self._built = {}
        self._republish(refresh)

    def _republish(self, refresh: bool = False) -> None:
        if refresh or not self._active:
            self._active = {id(p) for p, _ in self._frame if p.get_subscription_count() > 0}
        for index, (publisher, build) in enumerate(self._frame):
            if id(publisher) in self._active:   # unheard topics cost nothing
                message = self._built.get(index)
                if message is None:
                    message = self._built[index] = build()
                publisher.publish(message)


def main(argv: list[str] | None = None) -> int:
    return common.run_node(SimulatorNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
