"""MCAP episode bags: ros2 profile, standard readers, crash safety, replay."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from evolution_manager.ros.bag import (
    EpisodeRecorder,
    SimTimeLog,
    cdr_stamp_ns,
    message_definition,
    qos_profiles_yaml,
    read_bag,
)
from geometry_msgs.msg import TransformStamped
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from rosutil import REPO, domain_id, ros_env
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from tf2_msgs.msg import TFMessage

LATCHED = qos_profiles_yaml(
    [{"history": "UNKNOWN", "depth": 0, "reliability": "RELIABLE", "durability": "TRANSIENT_LOCAL"}]
)


def test_schema_embeds_nested_definitions() -> None:
    text = message_definition("nav_msgs/msg/Odometry")
    for nested in (
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
    ):
        assert f"\n{'=' * 80}\nMSG: {nested}\n" in text
    with pytest.raises(FileNotFoundError, match="NoSuch.msg"):
        message_definition("std_msgs/msg/NoSuch")


def _write(path: Path, ticks: int, tick_ns: int = 1) -> None:
    with EpisodeRecorder(path, metadata={"env_name": "demo"}) as bag:
        for tick in range(ticks):
            scan = LaserScan(ranges=[0.5, float("inf")])
            scan.header.stamp.sec = tick
            odom = Odometry()
            odom.pose.pose.position.x = tick * 0.25
            at = tick * tick_ns
            bag.write("/bot0/proximity", "sensor_msgs/msg/LaserScan", serialize_message(scan), at)
            bag.write("/bot0/odom", "nav_msgs/msg/Odometry", serialize_message(odom), at)
            bag.write("/bot0/status", "std_msgs/msg/String", serialize_message(String(data=str(tick))), at)


def test_log_times_are_sim_time_from_stamps_else_the_latest_clock() -> None:
    clock, transform, odom = Clock(), TransformStamped(), Odometry()
    clock.clock.sec, clock.clock.nanosec = 12, 300_000_000
    transform.header.stamp.sec, transform.header.stamp.nanosec = 7, 5
    odom.header.stamp.sec = -1  # a stamp before the epoch still decodes (int32 seconds)
    assert cdr_stamp_ns("rosgraph_msgs/msg/Clock", serialize_message(clock)) == 12_300_000_000
    assert (
        cdr_stamp_ns("tf2_msgs/msg/TFMessage", serialize_message(TFMessage(transforms=[transform])))
        == 7_000_000_005
    )
    assert cdr_stamp_ns("tf2_msgs/msg/TFMessage", serialize_message(TFMessage())) is None
    assert cdr_stamp_ns("nav_msgs/msg/Odometry", serialize_message(odom)) == -1_000_000_000
    assert cdr_stamp_ns("std_msgs/msg/Float64", serialize_message(Float64(data=3.0))) is None
    log = SimTimeLog()
    assert log.log_time("std_msgs/msg/Float64", serialize_message(Float64())) == 0
    assert log.log_time("rosgraph_msgs/msg/Clock", serialize_message(clock)) == 12_300_000_000
    assert log.log_time("std_msgs/msg/Float64", serialize_message(Float64())) == 12_300_000_000
    assert log.log_time("nav_msgs/msg/Odometry", serialize_message(odom)) == -1_000_000_000  # its own


def test_rosbags_reads_the_bag_with_its_offered_qos(tmp_path: Path) -> None:
    """rosbags (a second reader, rosbag2-aware) decodes every message and the latched topic's QoS."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = tmp_path / "ep.mcap"
    with EpisodeRecorder(path) as bag:
        tf = TFMessage(transforms=[TransformStamped()])
        bag.write("/tf_static", "tf2_msgs/msg/TFMessage", serialize_message(tf), 0, LATCHED)
        for tick in range(1, 31):
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = divmod(tick * 100_000_000, 1_000_000_000)
            bag.write("/clock", "rosgraph_msgs/msg/Clock", serialize_message(clock), tick * 100_000_000)
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        start, end = reader.start_time, reader.end_time
    assert len(decoded) == 31 and decoded[-1].clock.sec == 3
    assert qos["/tf_static"][0].durability.name == "TRANSIENT_LOCAL" and qos["/clock"] == []
    assert (start, end - 1) == (0, 3_000_000_000)
    assert read_bag(path).latched("/tf_static") and not read_bag(path).latched("/clock")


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
        [
            sys.executable,
            "-m",
            "neatnav.cli",
            "launch",
            "--env",
            str(kim209_dir / "rand_env_3.png"),
            "--controller",
            "ibug",
            "--rate",
            "5",
            "--record",
            str(bag_path),
        ],
        env=ros_env(domain_id()),
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 180  # generous: a cold numba cache compiles first
        # ~150 kB: the latched map (~20 kB) and some 100 ticks of every topic.
        while (not bag_path.exists() or bag_path.stat().st_size < 150_000) and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        launch.send_signal(signal.SIGKILL)
        launch.wait()
    bag = read_bag(bag_path)
    assert bag.truncated  # no footer: the process never finished it
    assert "environment.png" in bag.attachments
    statuses = [m.message for m in bag.topic("status")]  # neatnav_interfaces/msg/EpisodeStatus
    assert statuses and not statuses[-1].done  # killed mid-episode
    ticks = [s.tick for s in statuses]
    assert ticks == sorted(ticks) and ticks[-1] >= 10
    from evolution_manager.ros.replay import render

    out = render(bag_path, tmp_path / "killed.png")
    assert out.stat().st_size > 10_000


@pytest.mark.ros
def test_replay_publishes_the_recorded_topics(tmp_path: Path) -> None:
    """`neatnav replay --publish` sends every recorded message again, in order, at sim-time pace x --rate."""
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS

    path = tmp_path / "ep.mcap"
    _write(path, 20, tick_ns=100_000_000)  # 20 ticks of 0.1 s sim time: 1.9 s from first to last
    domain = domain_id()
    command = [
        sys.executable,
        "-m",
        "neatnav.cli",
        "replay",
        str(path),
        "--publish",
        "--rate",
        "2",
        "--domain-id",
        str(domain),
    ]
    player = subprocess.Popen(
        command, env=ros_env(domain), cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("replay_probe")
    heard: list[tuple[str, float]] = []
    node.create_subscription(
        String, "/bot0/status", lambda m: heard.append((m.data, time.monotonic())), SENSOR_QOS
    )
    try:
        deadline = time.monotonic() + 30
        while len(heard) < 20 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        output = player.communicate(timeout=30)[0].decode()
    assert [data for data, _ in heard] == [str(t) for t in range(20)], output
    assert "published 60 messages" in output
    # 1.9 s of sim time at rate 2 takes 0.95 s (a lower bound: a loaded machine may only be slower).
    assert heard[-1][1] - heard[0][1] > 0.85
