"""The interface packages that scripts/build_interfaces.py generates into the venv, over real DDS."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosutil import domain_id, ros_env

pytestmark = pytest.mark.ros

# A second process: serves neatnav_interfaces/srv/GetEpisodeStatus and publishes tf2_msgs/msg/TFMessage.
_PEER = """
import rclpy
from geometry_msgs.msg import TransformStamped
from neatnav_interfaces.srv import GetEpisodeStatus
from tf2_msgs.msg import TFMessage

rclpy.init()
node = rclpy.create_node("interfaces_peer")

def serve(request, response):
    response.available = True
    response.status.robot, response.status.tick = "bot7", 42
    response.status.range_cm = 950.0000000000001          # float64 travels exactly (CDR)
    response.status.proximity = [0.0, 0.0123456789012345, 1.9999999999999998]
    return response

node.create_service(GetEpisodeStatus, "peer/episode_status", serve)
pub = node.create_publisher(TFMessage, "/tf", 10)

def tick():
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = "odom", "bot7/base_link"
    t.transform.translation.x, t.transform.rotation.w = 1.25, 1.0
    pub.publish(TFMessage(transforms=[t]))

node.create_timer(0.05, tick)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


def test_generated_interfaces_round_trip_between_processes(tmp_path: Path) -> None:
    import rclpy
    from tf2_msgs.msg import TFMessage

    from neatnav_interfaces.srv import GetEpisodeStatus

    domain = domain_id()
    log = tmp_path / "peer.log"
    peer = subprocess.Popen(
        [sys.executable, "-c", _PEER], env=ros_env(domain), stdout=log.open("wb"), stderr=subprocess.STDOUT
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("interfaces_probe")
    heard: list[TFMessage] = []
    node.create_subscription(TFMessage, "/tf", heard.append, 10)
    try:
        client = node.create_client(GetEpisodeStatus, "peer/episode_status")
        assert client.wait_for_service(timeout_sec=30.0), log.read_text()
        future = client.call_async(GetEpisodeStatus.Request())
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        answer = future.result()
        deadline = time.monotonic() + 10.0
        while not heard and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        peer.terminate()
        peer.wait(timeout=10)
    assert answer is not None and answer.available
    status = answer.status
    assert (status.robot, status.tick, status.range_cm) == ("bot7", 42, 950.0000000000001)
    assert list(answer.status.proximity) == [0.0, 0.0123456789012345, 1.9999999999999998]
    assert heard, log.read_text()
    transform = heard[0].transforms[0]
    assert (transform.header.frame_id, transform.child_frame_id) == ("odom", "bot7/base_link")
    assert transform.transform.translation.x == 1.25


def test_definitions_are_installed_where_bags_and_ros_tools_look() -> None:
    """share/<pkg>/msg|srv and the ament index, as a colcon install lays them out."""
    prefix = Path(sys.prefix)
    assert (
        prefix / "share/tf2_msgs/msg/TFMessage.msg"
    ).read_text().strip() == "geometry_msgs/TransformStamped[] transforms"
    for name in (
        "ResetEpisode",
        "LoadEnvironment",
        "GetEpisodeStatus",
        "Evaluate",
        "StartRun",
        "RunStatus",
        "StopRun",
    ):
        assert (prefix / f"share/neatnav_interfaces/srv/{name}.srv").is_file()
    assert (prefix / "share/neatnav_interfaces/msg/EpisodeStatus.msg").is_file()
    index = prefix / "share/ament_index/resource_index"
    assert (index / "packages/neatnav_interfaces").is_file() and (index / "packages/tf2_msgs").is_file()
    assert "msg/EpisodeStatus.msg" in (index / "rosidl_interfaces/neatnav_interfaces").read_text()
