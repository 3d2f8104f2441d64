"""MCAP episode bags: ros2 profile, standard readers, crash safety, replay."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from evolution_manager.ros.bag import EpisodeRecorder, message_definition, read_bag
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosutil import REPO, domain_id, ros_env
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String


def test_schema_embeds_nested_definitions() -> None:
    text = message_definition("nav_msgs/msg/Odometry")
    for nested in ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
                   "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                   "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3"):
        assert f"\n{'=' * 80}\nMSG: {nested}\n" in text
    with pytest.raises(FileNotFoundError, match="NoSuch.msg"):
        message_definition("std_msgs/msg/NoSuch")


def _write(path: Path, ticks: int) -> None:
    with EpisodeRecorder(path, metadata={"env_name": "demo"}) as bag:
        for tick in range(ticks):
            scan = LaserScan(ranges=[0.5, float("inf")])
            scan.header.stamp.sec = tick
            odom = Odometry()
            odom.pose.pose.position.x = tick * 0.25
            bag.write("/bot0/proximity", "sensor_msgs/msg/LaserScan", serialize_message(scan), tick)
            bag.write("/bot0/odom", "nav_msgs/msg/Odometry", serialize_message(odom), tick)
            bag.write("/bot0/status", "std_msgs/msg/String", serialize_message(String(data=str(tick))), tick)


def test_standard_reader_decodes_every_message(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    _write(path, 50)
    header = make_reader(path.open("rb")).get_header()
    assert header.profile == "ros2"
    decoded = list(read_ros2_messages(path))
    assert len(decoded) == 150
    odom = [m.ros_msg for m in decoded if m.channel.topic == "/bot0/odom"]
    assert [o.pose.pose.position.x for o in odom] == [t * 0.25 for t in range(50)]
    assert {m.schema.encoding for m in decoded} == {"ros2msg"}
    assert {m.channel.message_encoding for m in decoded} == {"cdr"}
    bag = read_bag(path)
    assert not bag.truncated and bag.episode["env_name"] == "demo" and len(bag.messages) == 150


@pytest.mark.ros
def test_a_recording_killed_mid_episode_stays_readable(tmp_path: Path, kim209_dir: Path) -> None:
    """SIGKILL `neatnav launch --record` (real nodes, real-time pace) and read what it left."""
    bag_path = tmp_path / "killed.mcap"
    launch = subprocess.Popen(
        [sys.executable, "-m", "neatnav.cli", "launch", "--env", str(kim209_dir / "rand_env_3.png"),
         "--controller", "ibug", "--rate", "5", "--record", str(bag_path)],
        env=ros_env(domain_id()), cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 180   # generous: a cold numba cache compiles first
        while (not bag_path.exists() or bag_path.stat().st_size < 60_000) and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        launch.send_signal(signal.SIGKILL)
        launch.wait()
    bag = read_bag(bag_path)
    assert bag.truncated                                       # no footer: the process never finished it
    assert "environment.png" in bag.attachments
    statuses = [json.loads(m.message.data) for m in bag.topic("status")]
    assert statuses and not statuses[-1]["done"]                 # killed mid-episode
    ticks = [s["tick"] for s in statuses]
    assert ticks == sorted(ticks) and ticks[-1] >= 10
    from evolution_manager.ros.replay import render

    out = render(bag_path, tmp_path / "killed.png")
    assert out.stat().st_size > 10_000


@pytest.mark.ros
def test_replay_publishes_the_recorded_topics(tmp_path: Path) -> None:
    """`neatnav replay --publish` sends every recorded message again, in order, at the recorded pace."""
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS

    path = tmp_path / "ep.mcap"
    _write(path, 20)   # log times 0..19 ns apart: played back at once
    domain = domain_id()
    command = [sys.executable, "-m", "neatnav.cli", "replay", str(path), "--publish",
               "--domain-id", str(domain)]
    player = subprocess.Popen(command, env=ros_env(domain), cwd=REPO, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("replay_probe")
    heard: list[str] = []
    node.create_subscription(String, "/bot0/status", lambda m: heard.append(m.data), SENSOR_QOS)
    try:
        deadline = time.monotonic() + 30
        while len(heard) < 20 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        output = player.communicate(timeout=30)[0].decode()
    assert heard == [str(t) for t in range(20)], output
    assert "published 60 messages" in output
