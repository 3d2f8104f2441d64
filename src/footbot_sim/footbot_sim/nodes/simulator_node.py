"""footbot_sim simulator node: one robot in one environment, the batched engine with n = 1.

Parameters (defaults in footbot_sim/config/simulator.yaml): `environment` (file: our JSON or an original
PNG; empty = generate from `seed`), `seed`, `sensors` (preset: evolved_12 | ibug_24 | range_only),
`lockstep` (step once per command received) or `real_time_factor` (1.0 = 10 Hz, k = k x 10 Hz),
`robot_name` (topic and frame prefix), `success_radius_m`, `time_limit_ticks`, `max_wheel_cm_s` (< 0 = no
clamp, the I-Bug bridge), `physics` (argos | kinematic: `engine.EpisodeParams.physics`), `autostart` +
`min_subscribers` (start the first episode once that many nodes listen to `status`), `auto_reset`,
`map_frame`, `odom_frame`, `wait_for_recorder` + `recorder_timeout_s` (below). `use_sim_time` is accepted
like on any node; the simulator is the clock's source and paces itself on the steady clock.

Each tick publishes /clock first, then /tf (odom -> <robot>/base_link), the proximity scan(s), goal_range
(m), goal_bearing, goal, odom, pose, collision and, last, status; /tf_static (map -> odom, base_link ->
proximity) and /map are latched. Stamps are the sim time of the tick; a reset restarts it at 0. Tick 1
moves with zero wheel speeds whatever was commanded (as in ARGoS); in lockstep a controller answers the
tick-0 frame with any command (zeros) to trigger it; a lockstep frame no command answers is resent
after 1, 3, 9, 27 s (a controller whose subscriptions matched after it went out gets the tick's messages;
one that answered ignores it). Bad messages are rejected with a warning.

Recording in lockstep (`wait_for_recorder`, set by `neatnav launch --record`): a recorder acknowledges each
tick on `<robot>/recorded_tick` (std_msgs/UInt32MultiArray [episode, tick]) once it has written all of the
tick's topics, and the simulator steps only when it has both the controller's command and that
acknowledgement, so the recording is complete however slow the recorder is. While a frame is owed, it is
resent after 1, 3, 9, 27 s (a publisher matched after the frame went out gets it; the controller ignores
a frame it has answered); a recorder that leaves, or stays silent for `recorder_timeout_s`, is no longer
waited for (a warning; its next acknowledgement turns waiting back on). Without a recorder (no publisher
on `recorded_tick`) nothing is waited for.
"""

from __future__ import annotations

import math
import os
import socket
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped, Twist
from nav_msgs.msg import OccupancyGrid, Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Bool, Float64, Float64MultiArray, UInt32MultiArray
from tf2_msgs.msg import TFMessage

from footbot_sim import engine, simulator_config
from footbot_sim.environment import Environment, generate_environment, load_environment
from footbot_sim.lockstep import LockstepGate
from footbot_sim.nodes import common
from footbot_sim.ros_msgs import (
    MessageError,
    fill_clock,
    fill_laser_scan,
    fill_occupancy_grid,
    fill_point,
    fill_pose,
    fill_status,
    fill_transform,
    occupancy_layout,
    proximity_to_ranges,
    set_stamp,
    twist_to_wheels,
    wheel_speeds_from_data,
)
from footbot_sim.simulator_config import SimulatorParams
from footbot_sim.world import WorldBatch
from neatnav_interfaces.msg import EpisodeStatus
from neatnav_interfaces.srv import GetEpisodeStatus, LoadEnvironment, ResetEpisode

# Parameters that may change while the node runs (the others shape the episode and are read once).
RUNTIME_PARAMETERS = ("environment", "use_sim_time")


def load_or_generate(path: str, seed: int) -> Environment:
    """The environment file at `path`, or the generated environment of `seed` when `path` is empty."""
    if path:
        if not Path(path).is_file():
            raise FileNotFoundError(f"parameter 'environment': {path}: no such file")
        return load_environment(path)
    return generate_environment(int(seed))


class SimulatorNode(Node):
    """One robot in one environment over ROS 2 (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("simulator")
        for name, default in simulator_config.defaults().items():  # one declaration per field
            self.declare_parameter(name, default)
        value = self._param
        config = self.config = SimulatorParams.from_values(value)
        self.robot = config.robot_name
        self.sensors_name = config.sensors
        self.sensors = common.sensor_preset(self.sensors_name)
        self.map_frame, self.odom_frame = config.map_frame, config.odom_frame
        self.base_frame, self.scan_frame = common.base_frame(self.robot), common.scan_frame(self.robot)
        clamp = config.max_wheel_cm_s
        self.params = engine.EpisodeParams(
            success_radius_m=config.success_radius_m,
            time_limit_ticks=config.time_limit_ticks,
            max_wheel_cm_s=None if clamp < 0 else clamp,
            physics=config.physics,
        )
        self.lockstep = config.lockstep
        # When to step, resend and give up on a recorder: the pure state machine (footbot_sim.lockstep).
        self.gate = LockstepGate(config.lockstep, config.wait_for_recorder, config.recorder_timeout_s)
        self.wait_for_recorder = self.gate.wait_for_recorder  # real time keeps its pace whatever listens
        self.env = load_or_generate(str(value("environment")), int(value("seed")))
        self.worlds = WorldBatch.from_environments([self.env])
        self.pending_env: Environment | None = None
        self.state: engine.RobotState | None = None
        self.obs: engine.Observation | None = None
        self.episode = -1
        # This simulator's instance in every status and reset answer: a client on a shared domain tells
        # its simulator's messages from another's even on the same maze and episode number.
        self.instance = f"{self.get_fully_qualified_name()}@{socket.gethostname()}:{os.getpid()}"
        self.command = np.zeros((1, 2), dtype=np.float64)
        self.rejected = 0
        self._frame: list[tuple[Any, Any]] = []
        self._built: dict[int, Any] = {}
        self._active: set[int] = set()  # publishers with listeners, refreshed by the 0.2 s timer
        self._listeners = 0
        self._create_interfaces()
        self.publish_static()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # Steady clock: with use_sim_time the node clock would wait for the /clock this node publishes.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.2, self._watch_listeners, clock=steady)
        if not self.lockstep:
            self.create_timer(engine.DT_S / config.check_rate(), self._on_timer, clock=steady)
        pace = "lockstep" if self.lockstep else f"real time x{value('real_time_factor')}"
        self.get_logger().info(f"environment {self.env.name!r}, sensors {self.sensors_name}, {pace}")

    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    # ------------------------------------------------------------------------------------------ set-up
    def _create_interfaces(self) -> None:
        name = lambda t: common.topic(self.robot, t)  # noqa: E731
        pub = common.publisher
        self.pub_clock = pub(self, ClockMsg, common.CLOCK)
        self.pub_tf = pub(self, TFMessage, common.TF)
        self.pub_tf_static = pub(self, TFMessage, common.TF_STATIC, common.LATCHED_QOS)
        self.pub_map = pub(self, OccupancyGrid, common.MAP, common.LATCHED_QOS)
        self.scans = [
            (pub(self, LaserScan, topic), group)
            for topic, group in common.scan_topics(self.robot, self.sensors_name)
        ]
        self.pub_range = pub(self, Float64, name(common.GOAL_RANGE))
        self.pub_bearing = pub(self, Float64, name(common.GOAL_BEARING))
        self.pub_goal = pub(self, PointStamped, name(common.GOAL))
        self.pub_odom = pub(self, Odometry, name(common.ODOM))
        self.pub_pose = pub(self, PoseStamped, name(common.POSE))
        self.pub_collision = pub(self, Bool, name(common.COLLISION))
        self.pub_status = pub(self, EpisodeStatus, name(common.STATUS))
        common.subscription(self, Float64MultiArray, name(common.WHEEL_SPEEDS), self._on_wheels)
        common.subscription(self, Twist, name(common.CMD_VEL), self._on_twist)
        self.sub_recorded = None
        if self.wait_for_recorder:
            self.sub_recorded = common.subscription(
                self, UInt32MultiArray, name(common.RECORDED_TICK), self._on_recorded
            )
        self.create_service(ResetEpisode, name(common.RESET_SERVICE), self._on_reset)
        self.create_service(LoadEnvironment, name(common.LOAD_SERVICE), self._on_load)
        self.create_service(GetEpisodeStatus, name(common.STATUS_SERVICE), self._on_status_query)

    def publish_static(self) -> None:
        """Latched: map -> odom (identity: odometry is ground truth), base_link -> proximity, the map."""
        frames = [
            fill_transform(TransformStamped(), self.map_frame, self.odom_frame, 0.0, 0.0, 0.0, 0),
            fill_transform(TransformStamped(), self.base_frame, self.scan_frame, 0.0, 0.0, 0.0, 0),
        ]
        self.pub_tf_static.publish(TFMessage(transforms=frames))
        rows, cols = (int(v) for v in self.worlds.shape[0])
        layout = occupancy_layout(
            self.worlds.solid[0, :rows, :cols], self.worlds.lower_left[0], self.worlds.cell_m
        )
        self.pub_map.publish(fill_occupancy_grid(OccupancyGrid(), layout, self.map_frame))

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        """Only `environment` (loaded and checked here, used by load_environment) and use_sim_time change."""
        for change in changes:
            if change.name not in RUNTIME_PARAMETERS:
                reason = f"{change.name} is read-only once started"
                return SetParametersResult(successful=False, reason=reason)
            if change.name != "environment":
                continue
            try:
                self.pending_env = load_or_generate(str(change.value), int(self._param("seed")))
            except (ValueError, FileNotFoundError, OSError) as exc:
                self.get_logger().warning(f"rejected environment {change.value!r}: {exc}")
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------------------------------ episodes
    def start_episode(self) -> None:
        """Reset the robot to the start and publish tick 0 (a new episode number)."""
        self.episode += 1
        self.state, self.obs = engine.reset(self.worlds, self.sensors, np.zeros(1, dtype=np.int32))
        self.command = np.zeros((1, 2), dtype=np.float64)
        self.gate.new_episode()  # what was owed for the old episode is moot
        self.publish_frame(refresh=True)  # listeners that joined since the last check hear tick 0

    def advance(self) -> None:
        """One engine tick with the current command, then its frame (nothing once the episode is done)."""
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

    def _on_reset(self, request: ResetEpisode.Request, response: ResetEpisode.Response) -> Any:
        self.start_episode()
        response.success, response.episode, response.simulator = True, self.episode, self.instance
        response.message = f"episode {self.episode} started in {self.env.name}"
        return response

    def _on_status_query(self, request: GetEpisodeStatus.Request, response: GetEpisodeStatus.Response) -> Any:
        """Polling alternative to the `status` topic: a monitor that is not a listener slows nothing."""
        if self.state is not None:
            response.available, response.status = True, self._status_message()
        return response

    def _on_load(self, request: LoadEnvironment.Request, response: LoadEnvironment.Response) -> Any:
        """Load request.path (else the `environment` parameter's file) and start an episode in it."""
        candidate = self.pending_env
        if request.path or candidate is None:
            path = request.path or str(self._param("environment"))
            try:
                candidate = load_or_generate(path, int(self._param("seed")))
            except (ValueError, FileNotFoundError, OSError) as exc:
                self.get_logger().warning(f"load_environment refused: {exc}")
                response.success, response.message = False, str(exc)
                return response
        self.env, self.pending_env = candidate, None
        self.worlds = WorldBatch.from_environments([self.env])
        self.publish_static()
        self.start_episode()
        response.success, response.env_name, response.episode = True, self.env.name, self.episode
        response.message = f"loaded {self.env.name}; episode {self.episode} started"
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
        why = self.gate.recorder_check(self._recorder_present())
        if why is not None:
            self._stop_waiting(why)
        # Lockstep, the frame still awaited: send it again (1, 3, 9, 27 s after it first went out). A
        # controller whose scan subscription matched after the frame went out never got the tick's scans
        # and waits for them, and a recorder matched late gets the frame; a controller that already
        # answered ignores it. Few duplicates in a stalled recording.
        if self.gate.resend_due(self.state is None or bool(self.state.done[0])):
            self._republish(refresh=True)

    # ------------------------------------------------------------------------------------------ recorder
    def _recorder_present(self) -> bool:
        return self.sub_recorded is not None and self.sub_recorded.get_publisher_count() > 0

    def _stop_waiting(self, why: str) -> None:
        assert self.gate.ack_due is not None
        episode, tick = self.gate.ack_due
        self.get_logger().warning(
            f"recorder: no acknowledgement of tick {tick} (episode {episode}): {why}; stepping on without "
            "it, so the recording may miss ticks (waiting resumes at its next acknowledgement)"
        )
        if self.gate.give_up():
            self.advance()

    def _on_recorded(self, msg: UInt32MultiArray) -> None:
        if len(msg.data) != 2:
            self._reject(MessageError(f"recorded_tick: expected [episode, tick], got {len(msg.data)} values"))
            return
        step, resumed = self.gate.acknowledged(int(msg.data[0]), int(msg.data[1]))
        if resumed:
            self.get_logger().info(f"recorder: acknowledged tick {int(msg.data[1])}; waiting for it again")
        if step:
            self.advance()

    # ------------------------------------------------------------------------------------------ commands
    def _apply_command(self, wheels: np.ndarray) -> None:
        self.command = wheels.reshape(1, 2)
        if self.lockstep and self.gate.command():  # held while the recorder still writes the tick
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
            wheels = twist_to_wheels(float(msg.linear.x), float(msg.angular.z), self.params.max_wheel_cm_s)
        except MessageError as exc:
            self._reject(exc)
            return
        self._apply_command(wheels)

    def _reject(self, exc: Exception) -> None:
        self.rejected += 1
        self.get_logger().warning(f"rejected message ({self.rejected} so far): {exc}")

    # ------------------------------------------------------------------------------------------ output
    def _status_message(self) -> EpisodeStatus:
        assert self.state is not None and self.obs is not None
        state, obs = self.state, self.obs
        x, y = float(state.x[0]), float(state.y[0])
        goal = self.worlds.goal[0]
        return fill_status(
            EpisodeStatus(),
            self.map_frame,
            robot=self.robot,
            episode=self.episode,
            tick=int(state.steps[0]),
            done=bool(state.done[0]),
            success=bool(state.success[0]),
            collided=bool(state.collided[0]),
            path_length_m=float(state.path_length[0]),
            distance_m=float(math.hypot(goal[0] - x, goal[1] - y)),
            env=self.env.name,
            sensors=self.sensors_name,
            simulator=self.instance,
            range_cm=float(obs.range_cm[0]),
            bearing=float(obs.bearing[0]),
            x=x,
            y=y,
            yaw=float(state.yaw[0]),
            proximity=obs.proximity[0],
        )

    def _body_velocity(self) -> tuple[float, float, float]:
        """(forward m/s, leftward m/s, yaw rate rad/s) of the body: the engine's drive state, in base_link."""
        assert self.state is not None
        state = self.state
        vx, vy, yaw = float(state.vx[0]), float(state.vy[0]), float(state.yaw[0])
        cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
        return cos_yaw * vx + sin_yaw * vy, -sin_yaw * vx + cos_yaw * vy, float(state.omega[0])

    def publish_frame(self, refresh: bool = False) -> None:
        """Publish the tick's topics, /clock first and status last; only topics someone hears are built."""
        assert self.state is not None and self.obs is not None
        state, obs = self.state, self.obs
        tick = int(state.steps[0])
        x, y, yaw = float(state.x[0]), float(state.y[0]), float(state.yaw[0])
        sensors = self.sensors
        ranges = proximity_to_ranges(obs.proximity[0], sensors.ray_origin_radius_m).tolist()

        def scan(group: Any) -> Any:
            return lambda: fill_laser_scan(
                LaserScan(),
                ranges[group.start : group.stop],
                group,
                sensors.ray_origin_radius_m,
                sensors.ray_length_m,
                tick,
                self.scan_frame,
            )

        def tf() -> TFMessage:
            frame = fill_transform(TransformStamped(), self.odom_frame, self.base_frame, x, y, yaw, tick)
            return TFMessage(transforms=[frame])

        def odom() -> Odometry:
            msg = Odometry()
            set_stamp(msg.header, tick)
            msg.header.frame_id, msg.child_frame_id = self.odom_frame, self.base_frame
            fill_pose(msg.pose.pose, x, y, yaw)
            twist = msg.twist.twist
            twist.linear.x, twist.linear.y, twist.angular.z = self._body_velocity()
            return msg

        def pose() -> PoseStamped:
            msg = PoseStamped()
            set_stamp(msg.header, tick)
            msg.header.frame_id = self.map_frame
            fill_pose(msg.pose, x, y, yaw)
            return msg

        goal = self.worlds.goal[0]
        self._frame = [
            (self.pub_clock, lambda: fill_clock(ClockMsg(), tick)),
            (self.pub_tf, tf),
            *[(publisher, scan(group)) for publisher, group in self.scans],
            (self.pub_range, lambda: Float64(data=float(obs.range_cm[0]) / 100.0)),
            (self.pub_bearing, lambda: Float64(data=float(obs.bearing[0]))),
            (self.pub_goal, lambda: fill_point(PointStamped(), goal[0], goal[1], tick, self.odom_frame)),
            (self.pub_odom, odom),
            (self.pub_pose, pose),
            (self.pub_collision, lambda: Bool(data=bool(state.collided[0]))),
            (self.pub_status, self._status_message),
        ]
        self._built = {}
        self._republish(refresh)
        self.gate.frame_sent(self.episode, tick, bool(state.done[0]), self._recorder_present())

    def _republish(self, refresh: bool = False) -> None:
        if refresh or not self._active:
            self._active = {id(p) for p, _ in self._frame if p.get_subscription_count() > 0}
        for index, (publisher, build) in enumerate(self._frame):
            if id(publisher) in self._active:  # unheard topics cost nothing
                message = self._built.get(index)
                if message is None:
                    message = self._built[index] = build()
                publisher.publish(message)


def main(argv: list[str] | None = None) -> int:
    """`ros2 run footbot_sim simulator_node` / `python -m footbot_sim.nodes.simulator_node`."""
    return common.run_node(SimulatorNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
