"""Message <-> array conversions (no ROS graph needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from sensor_msgs.msg import LaserScan

from footbot_sim import ros_msgs


def test_proximity_round_trip_is_exact_both_ways() -> None:
    rng = np.random.default_rng(4)
    proximity = np.where(rng.random(24) < 0.3, 0.0, rng.random(24) * 2.0)
    ranges = ros_msgs.proximity_to_ranges(proximity)
    assert ranges.dtype == np.float32
    assert np.array_equal(np.isinf(ranges), proximity == 0.0)          # REP 117: no return = +inf
    back = ros_msgs.ranges_to_proximity(ranges)
    assert np.array_equal(back, proximity.astype(np.float32).astype(np.float64))
    assert np.array_equal(ros_msgs.proximity_to_ranges(back), ranges)


def test_laser_scan_fields_and_stamps() -> None:
    scan = ros_msgs.fill_laser_scan(LaserScan(), np.array([0.0] * 11 + [0.05]), EVOLVED_12.ray_angles,
                                    0.1, tick=123, frame_id="bot0/base_link")
    assert ros_msgs.stamp_to_tick(scan.header) == 123 and scan.header.stamp.sec == 12
    assert scan.angle_increment == pytest.approx(math.pi / 6)             # even beams: exact layout
    assert scan.range_max == pytest.approx(0.1) and math.isinf(scan.ranges[0])
    uneven = ros_msgs.fill_laser_scan(LaserScan(), np.zeros(24), IBUG_24.ray_angles, 2.0, 0, "f")
    assert uneven.angle_increment == 0.0                                  # I-Bug beams: see the status preset
    with pytest.raises(ros_msgs.MessageError, match="NaN"):
        ros_msgs.ranges_to_proximity([float("nan")])
    with pytest.raises(ros_msgs.MessageError, match="expected 12 ranges, got 3"):
        ros_msgs.ranges_to_proximity([1.0, 1.0, 1.0], expected=12)


def test_wheel_messages_are_validated() -> None:
    assert ros_msgs.wheel_speeds_from_data([1.5, -2.0]).tolist() == [1.5, -2.0]
    with pytest.raises(ros_msgs.MessageError, match="expected 2 values"):
        ros_msgs.wheel_speeds_from_data([1.0, 2.0, 3.0])
    with pytest.raises(ros_msgs.MessageError, match="finite"):
        ros_msgs.wheel_speeds_from_data([float("nan"), 0.0])


def test_twist_uses_the_ibug_bridge_mapping() -> None:
    left, right = ros_msgs.twist_to_wheels(1.0, 0.0)
    assert left == right == pytest.approx(34.35, abs=0.01)                # v = 1 is 34.35 cm/s
    left, right = ros_msgs.twist_to_wheels(0.0, -2.5)
    forward, turn = ros_msgs.wheels_to_body_velocity(np.array([left, right]))
    assert forward == pytest.approx(0.0) and turn == pytest.approx(-0.859, abs=1e-3)
    left, right = ros_msgs.twist_to_wheels(1.0, 1 / 0.8)                 # the 0.8 m arc
    forward, turn = ros_msgs.wheels_to_body_velocity(np.array([left, right]))
    assert forward / turn == pytest.approx(0.8)


def test_yaw_quaternion_and_status_round_trip() -> None:
    class Q:
        x = y = 0.0
        z, w = ros_msgs.yaw_to_quaternion(-2.9)[2:]

    assert ros_msgs.quaternion_to_yaw(Q()) == pytest.approx(-2.9, abs=1e-15)
    status = ros_msgs.EpisodeStatus("bot0", 2, 17, False, False, True, 1.25, 9.5, "rand_env_1", "ibug_24",
                                    range_cm=950.0000000000001, bearing=0.1, x=-5.4, y=-5.5, yaw=0.3)
    assert ros_msgs.EpisodeStatus.from_json(status.to_json()) == status   # JSON floats are exact
    with pytest.raises(ros_msgs.MessageError, match="missing field"):
        ros_msgs.EpisodeStatus.from_json('{"robot": "bot0"}')
    with pytest.raises(ros_msgs.MessageError, match="not JSON"):
        ros_msgs.EpisodeStatus.from_json("{oops")
