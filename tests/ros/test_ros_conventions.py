"""REP 103/105 conventions of the simulator node, checked from a second process over DDS (lockstep)."""

from __future__ import annotations

import dataclasses
import math
import socket
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosutil import call, domain_id, node_process, spin_until, stop_nodes

pytestmark = pytest.mark.ros
SIMULATOR = "footbot_sim.nodes.simulator_node"


class LockstepProbe:
    """A probe node next to a lockstep simulator: listens to its topics, sends commands, counts ticks."""

    def __init__(self, log: Path) -> None:
        import rclpy
        from footbot_sim.nodes import common
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from std_msgs.msg import Float64MultiArray

        from neatnav_interfaces.msg import EpisodeStatus

        self.log = log
        self.node = rclpy.create_node("conventions_probe")
        self.heard: dict[str, list[Any]] = {}
        self.subs: list[Any] = []
        self.listen("bot0/status", EpisodeStatus)
        self.listen("bot0/odom", Odometry)
        self.cmd_vel = self.node.create_publisher(Twist, "bot0/cmd_vel", common.SENSOR_QOS)
        self.wheels = self.node.create_publisher(
            Float64MultiArray, "bot0/wheel_speeds_cm_s", common.SENSOR_QOS
        )

    def listen(self, topic: str, msg_type: Any, latched: bool = False) -> None:
        from footbot_sim.nodes import common

        qos = common.LATCHED_QOS if latched else common.SENSOR_QOS
        self.heard[topic] = []
        self.subs.append(self.node.create_subscription(msg_type, topic, self.heard[topic].append, qos))

    @property
    def statuses(self) -> list[Any]:
        return self.heard["bot0/status"]

    def start_episode(self) -> None:
        """Wait until every topic is matched, then reset: tick 0 is heard on every topic."""
        from neatnav_interfaces.srv import ResetEpisode

        spin_until(self.node, lambda: all(s.get_publisher_count() >= 1 for s in self.subs), 120.0, self.log)
        spin_until(self.node, lambda: self.cmd_vel.get_subscription_count() >= 1, 30.0, self.log)
        reset = self.node.create_client(ResetEpisode, "bot0/reset_episode")
        answer = call(self.node, reset, ResetEpisode.Request())
        assert answer.success  # type: ignore[attr-defined]
        self.simulator = answer.simulator  # type: ignore[attr-defined]
        spin_until(self.node, lambda: bool(self.statuses) and self.statuses[-1].tick == 0, 30.0, self.log)

    def send(self, publisher: Any, msg: Any) -> Any:
        """Publish one command and wait for the tick it triggers (lockstep); returns its status."""
        before = self.statuses[-1].tick
        publisher.publish(msg)
        spin_until(self.node, lambda: self.statuses[-1].tick == before + 1, 30.0, self.log)
        return self.statuses[-1]

    def twist(self, linear: float, angular: float) -> Any:
        from geometry_msgs.msg import Twist

        msg = Twist()
        msg.linear.x, msg.angular.z = linear, angular
        return self.send(self.cmd_vel, msg)

    def close(self) -> None:
        self.node.destroy_node()


def _stop(process: Any) -> None:
    assert stop_nodes(process) == [0]  # a clean exit on SIGINT


def test_twist_in_si_units_drives_at_that_speed_and_bad_commands_are_rejected(tmp_path: Path) -> None:
    import rclpy
    from footbot_sim.environment import empty_arena
    from footbot_sim.environment_io import save_environment
    from geometry_msgs.msg import Twist
    from std_msgs.msg import Float64MultiArray

    arena = save_environment(dataclasses.replace(empty_arena(), name="arena"), tmp_path / "arena.json")
    domain, log = domain_id(), tmp_path / "sim.log"
    sim = node_process(SIMULATOR, {"environment": str(arena), "autostart": "false"}, domain, log)
    rclpy.init(domain_id=domain)
    probe = LockstepProbe(log)
    try:
        probe.start_episode()
        probe.twist(0.1, 0.0)  # tick 1 moves with zero speeds (ARGoS)
        track = [probe.twist(0.1, 0.0) for _ in range(40)]
        # The last 10 ticks (1 s of sim time) in free space: 0.1 m/s straight ahead, as commanded (to the
        # 1e-7 of ARGoS's float32 wheel constants, which the engine reproduces).
        first, last = track[-11], track[-1]
        assert math.hypot(last.x - first.x, last.y - first.y) / 1.0 == pytest.approx(0.1, rel=1e-7)
        assert last.yaw == pytest.approx(0.0, abs=1e-12) and not last.collided
        odom = probe.heard["bot0/odom"][-1]
        assert odom.twist.twist.linear.x == pytest.approx(0.1, rel=1e-7)
        assert odom.twist.twist.linear.y == pytest.approx(0.0, abs=1e-12)
        # 1 rad/s turns by 0.1 rad per tick, in place once the forward speed is gone.
        turns = [probe.twist(0.0, 1.0) for _ in range(11)]
        assert turns[-1].yaw - turns[-2].yaw == pytest.approx(0.1, rel=1e-6)
        assert math.hypot(turns[-1].x - turns[-2].x, turns[-1].y - turns[-2].y) < 1e-9
        assert probe.heard["bot0/odom"][-1].twist.twist.angular.z == pytest.approx(1.0, rel=1e-6)
        # 1 m/s needs 100 cm/s per wheel: scaled down to the 34.35 cm/s clamp, i.e. 0.3435 m/s.
        fast = [probe.twist(1.0, 0.0) for _ in range(11)]
        step = math.hypot(fast[-1].x - fast[-2].x, fast[-1].y - fast[-2].y)
        assert step == pytest.approx(0.03435, rel=1e-6)
        # Bad commands: no tick, one warning each, and the node keeps serving.
        stalled = probe.statuses[-1].tick
        probe.wheels.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))
        probe.wheels.publish(Float64MultiArray(data=[float("nan"), 0.0]))
        bad = Twist()
        bad.linear.x = float("inf")
        probe.cmd_vel.publish(bad)
        spin_until(probe.node, lambda: log.read_text().count("rejected message") >= 3, 30.0, log)
        assert probe.statuses[-1].tick == stalled and sim.poll() is None
        text = log.read_text()
        assert "expected 2 values" in text and "must be finite" in text and "cmd_vel" in text
        assert probe.send(probe.wheels, Float64MultiArray(data=[10.0, 10.0])).tick == stalled + 1
    finally:
        probe.close()
        rclpy.try_shutdown()
        _stop(sim)


def test_clock_tf_map_goal_and_scan_follow_the_ros_conventions(tmp_path: Path, kim209_dir: Path) -> None:
    import rclpy
    from footbot_sim.environment import load_environment
    from footbot_sim.ros_msgs import grid_cells, quaternion_to_yaw, ranges_to_proximity, stamp_ns
    from footbot_sim.sensors import EVOLVED_12
    from footbot_sim.world import cell_grid
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import OccupancyGrid
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Float64, Float64MultiArray
    from tf2_msgs.msg import TFMessage

    env_path = kim209_dir / "rand_env_1.png"
    domain, log = domain_id(), tmp_path / "sim.log"
    # use_sim_time is accepted (the simulator is the clock's source and paces itself on the steady clock).
    params = {"environment": str(env_path), "autostart": "false", "use_sim_time": "true"}
    sim = node_process(SIMULATOR, params, domain, log)
    rclpy.init(domain_id=domain)
    probe = LockstepProbe(log)
    for topic, msg_type in (
        ("/clock", Clock),
        ("/tf", TFMessage),
        ("bot0/proximity", LaserScan),
        ("bot0/goal", PointStamped),
        ("bot0/goal_range", Float64),
    ):
        probe.listen(topic, msg_type)
    probe.listen("/tf_static", TFMessage, latched=True)
    probe.listen("/map", OccupancyGrid, latched=True)
    try:
        probe.start_episode()
        for _ in range(30):
            probe.send(probe.wheels, Float64MultiArray(data=[20.0, 15.0]))
        heard, statuses = probe.heard, probe.statuses
        # Topics are separate readers: the last tick's other messages may still be queued behind its status.
        # Every frame (also one resent to a listener the simulator saw join) carries each topic once.
        topics = ("/clock", "/tf", "bot0/odom", "bot0/goal_range", "bot0/proximity", "bot0/goal")
        spin_until(probe.node, lambda: all(len(heard[t]) == len(statuses) for t in topics), 10.0)
        # /clock: 0.1 s of sim time per tick, exactly, from 0 at the reset (never backwards; a frame resent
        # to a listener that joined repeats its tick's time).
        clock = [stamp_ns(c.clock) for c in heard["/clock"]]
        assert clock == sorted(clock) and sorted(set(clock)) == [k * 100_000_000 for k in range(31)]
        # tf: odom -> bot0/base_link on /tf is the odometry pose, stamp for stamp.
        odoms = {stamp_ns(o.header.stamp): o for o in heard["bot0/odom"]}
        assert len(odoms) == 31
        assert {stamp_ns(m.transforms[0].header.stamp) for m in heard["/tf"]} == set(odoms)
        for message in heard["/tf"]:
            (frame,) = message.transforms
            odom = odoms[stamp_ns(frame.header.stamp)]
            assert (frame.header.frame_id, frame.child_frame_id) == ("odom", "bot0/base_link")
            assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "bot0/base_link")
            t, p = frame.transform.translation, odom.pose.pose.position
            assert (t.x, t.y, t.z) == (p.x, p.y, p.z)
            yaw = quaternion_to_yaw(odom.pose.pose.orientation)
            assert quaternion_to_yaw(frame.transform.rotation) == yaw
        last = odoms[30 * 100_000_000].pose.pose.position
        assert (last.x, last.y) == (statuses[-1].x, statuses[-1].y)
        # every status is stamped with the instance the reset answered: node, host and process
        assert probe.simulator == f"/simulator@{socket.gethostname()}:{sim.pid}"
        assert {s.simulator for s in statuses} == {probe.simulator}
        static = {(f.header.frame_id, f.child_frame_id): f for m in heard["/tf_static"] for f in m.transforms}
        assert set(static) == {("map", "odom"), ("bot0/base_link", "bot0/proximity")}
        assert static[("map", "odom")].transform.rotation.w == 1.0
        # The map is the loaded maze: its cells are the union of the wall squares, in the map frame.
        env = load_environment(env_path)
        (grid,) = heard["/map"]
        occupied, origin, resolution = grid_cells(grid)
        assert grid.header.frame_id == "map" and resolution == pytest.approx(env.resolution_m)
        assert np.array_equal(occupied, cell_grid(env.pixels, env.wall_box_px) != 0)
        assert origin == pytest.approx((env.origin_m[0] - env.wall_half_m, env.origin_m[1] - env.wall_half_m))
        rows, cols = np.nonzero(env.pixels)  # every wall pixel's centre lies in an occupied cell
        wx, wy = env.origin_m[0] + rows * env.resolution_m, env.origin_m[1] + cols * env.resolution_m
        i, j = ((wx - origin[0]) / resolution).astype(int), ((wy - origin[1]) / resolution).astype(int)
        assert occupied[i, j].all()
        assert occupied.mean() < 0.5
        # Goal: a point in odom, and its range in metres (the status keeps the controllers' exact cm).
        goal = heard["bot0/goal"][-1]
        assert goal.header.frame_id == "odom" and (goal.point.x, goal.point.y) == env.goal
        assert heard["bot0/goal_range"][-1].data == statuses[-1].range_cm / 100.0
        # The scan: EVOLVED_12 is evenly spaced, ranges from the robot centre in its proximity frame.
        scan = heard["bot0/proximity"][-1]
        assert scan.header.frame_id == "bot0/proximity" and stamp_ns(scan.header.stamp) == 30 * 100_000_000
        assert scan.angle_min == pytest.approx(math.pi / 24)
        assert scan.angle_increment == pytest.approx(math.pi / 6)
        assert scan.angle_max == pytest.approx(math.pi / 24 + 11 * math.pi / 6) and len(scan.ranges) == 12
        assert scan.range_min == pytest.approx(EVOLVED_12.ray_origin_radius_m)
        readings = ranges_to_proximity(scan.ranges, EVOLVED_12.ray_origin_radius_m)
        assert np.allclose(readings, list(statuses[-1].proximity), atol=1e-6, rtol=0)
    finally:
        probe.close()
        rclpy.try_shutdown()
        _stop(sim)
