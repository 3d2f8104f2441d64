"""Message <-> array conversions (no ROS graph needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from footbot_sim.world import WorldBatch, cell_grid
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from footbot_sim import ros_msgs
from neatnav_interfaces.msg import EpisodeStatus


def test_proximity_round_trip_through_ranges_from_the_robot_centre() -> None:
    rng = np.random.default_rng(4)
    proximity = np.where(rng.random(24) < 0.3, 0.0, rng.random(24) * 2.0)
    ranges = ros_msgs.proximity_to_ranges(proximity, BODY_RADIUS_M)
    assert ranges.dtype == np.float32
    assert np.array_equal(np.isinf(ranges), proximity == 0.0)  # REP 117: no return = +inf
    hit = proximity > 0
    assert np.allclose(ranges[hit], proximity[hit] + BODY_RADIUS_M, rtol=1e-7, atol=0)
    back = ros_msgs.ranges_to_proximity(ranges, BODY_RADIUS_M)
    assert np.array_equal(back == 0.0, proximity == 0.0)
    assert np.abs(back - proximity).max() < 2e-7  # float32 of a ~2 m range
    assert np.array_equal(ros_msgs.proximity_to_ranges(back, BODY_RADIUS_M), ranges)
    # A hit at the very ray start that float32 put inside the body is still a hit, not "nothing".
    assert ros_msgs.ranges_to_proximity([np.float32(BODY_RADIUS_M) * 0.999], BODY_RADIUS_M)[0] > 0
    with pytest.raises(ros_msgs.MessageError, match="NaN"):
        ros_msgs.ranges_to_proximity([float("nan")], BODY_RADIUS_M)
    with pytest.raises(ros_msgs.MessageError, match="expected 12 ranges, got 3"):
        ros_msgs.ranges_to_proximity([1.0, 1.0, 1.0], BODY_RADIUS_M, expected=12)


def _beam_angles(groups: tuple[ros_msgs.ScanGroup, ...]) -> list[float]:
    return [g.angle_min + k * g.angle_increment for g in groups for k in range(g.size)]


def test_scan_groups_describe_every_beam_with_evenly_spaced_scans() -> None:
    (even,) = ros_msgs.scan_groups(EVOLVED_12.ray_angles)
    assert (even.name, even.size) == ("", 12)
    assert even.angle_min == pytest.approx(math.pi / 24)
    assert even.angle_increment == pytest.approx(math.pi / 6)
    ring, wedge = ros_msgs.scan_groups(IBUG_24.ray_angles, ("ring", "wedge"))
    assert (ring.name, ring.start, ring.stop, wedge.start, wedge.stop) == ("ring", 0, 4, 4, 24)
    assert ring.angle_increment == pytest.approx(math.pi / 2)
    assert ring.angle_max == pytest.approx(1.5 * math.pi)
    assert wedge.angle_min == pytest.approx(-0.52) and wedge.angle_increment == pytest.approx(0.0525)
    # The scans' angles are the preset's, beam for beam (the ring's 3pi/2 is its -pi/2).
    got = np.array(_beam_angles((ring, wedge)))
    expected = np.array(IBUG_24.ray_angles)
    assert np.allclose(np.remainder(got - expected + math.pi, 2 * math.pi) - math.pi, 0.0, atol=1e-9)
    assert ros_msgs.scan_groups(()) == ()
    scan = ros_msgs.fill_laser_scan(
        LaserScan(), [math.inf] * 20, wedge, BODY_RADIUS_M, 2.0, tick=123, frame_id="bot0/proximity"
    )
    assert ros_msgs.stamp_to_tick(scan.header) == 123 and scan.header.stamp.sec == 12
    assert scan.range_min == pytest.approx(BODY_RADIUS_M)
    assert scan.range_max == pytest.approx(2.0 + BODY_RADIUS_M)
    assert scan.angle_max == pytest.approx(-0.52 + 19 * 0.0525)


def test_clock_and_stamps_count_ticks_of_a_tenth_of_a_second() -> None:
    clock = ros_msgs.fill_clock(Clock(), 12345)
    assert (clock.clock.sec, clock.clock.nanosec) == (1234, 500_000_000)
    assert ros_msgs.stamp_ns(clock.clock) == 12345 * 100_000_000


def test_wheel_messages_are_validated() -> None:
    assert ros_msgs.wheel_speeds_from_data([1.5, -2.0]).tolist() == [1.5, -2.0]
    with pytest.raises(ros_msgs.MessageError, match="expected 2 values"):
        ros_msgs.wheel_speeds_from_data([1.0, 2.0, 3.0])
    with pytest.raises(ros_msgs.MessageError, match="finite"):
        ros_msgs.wheel_speeds_from_data([float("nan"), 0.0])


def test_twist_is_si_differential_drive_with_the_clamp_keeping_the_arc() -> None:
    assert ros_msgs.twist_to_wheels(0.1, 0.0).tolist() == pytest.approx([10.0, 10.0])  # 0.1 m/s = 10 cm/s
    left, right = ros_msgs.twist_to_wheels(0.0, 1.0)  # 1 rad/s in place
    assert (left, right) == pytest.approx((-7.0, 7.0))
    assert ros_msgs.wheels_to_body_velocity(np.array([left, right])) == pytest.approx((0.0, 1.0))
    # An arc of radius 0.5 m too fast for the 34.35 cm/s clamp: slower, same radius.
    wheels = ros_msgs.twist_to_wheels(1.0, 2.0, max_wheel_cm_s=34.35)
    forward, turn = ros_msgs.wheels_to_body_velocity(wheels)
    assert abs(wheels).max() == pytest.approx(34.35) and forward / turn == pytest.approx(0.5)
    with pytest.raises(ros_msgs.MessageError, match="finite"):
        ros_msgs.twist_to_wheels(float("inf"), 0.0)


def test_occupancy_grid_holds_the_exact_wall_cells_in_map_coordinates(kim209_dir: object) -> None:
    from footbot_sim.environment import load_environment

    env = load_environment(kim209_dir / "rand_env_7.png")  # type: ignore[operator]
    worlds = WorldBatch.from_environments([env])
    rows, cols = worlds.shape[0]
    layout = ros_msgs.occupancy_layout(worlds.solid[0, :rows, :cols], worlds.lower_left[0], worlds.cell_m)
    grid = ros_msgs.fill_occupancy_grid(OccupancyGrid(), layout, "map")
    occupied, origin, resolution = ros_msgs.grid_cells(grid)
    assert np.array_equal(occupied, cell_grid(env.pixels, env.wall_box_px) != 0)
    assert (grid.info.width, grid.info.height) == (rows, cols) and resolution == pytest.approx(0.1)
    # A world point (x, y) lies in grid row floor((y - oy)/res), column floor((x - ox)/res): check one wall.
    r, c = map(int, np.argwhere(env.pixels)[len(np.argwhere(env.pixels)) // 2])
    x, y = env.pixel_to_world(r, c)
    i, j = int((x - origin[0]) / resolution), int((y - origin[1]) / resolution)
    assert grid.data[j * grid.info.width + i] == ros_msgs.OCCUPIED


def test_status_message_round_trip_and_quaternions() -> None:
    class Q:
        x = y = 0.0
        z, w = ros_msgs.yaw_to_quaternion(-2.9)[2:]

    assert ros_msgs.quaternion_to_yaw(Q()) == pytest.approx(-2.9, abs=1e-15)
    fields = dict(
        robot="bot0",
        episode=2,
        tick=17,
        done=False,
        success=False,
        collided=True,
        path_length_m=1.25,
        distance_m=9.5,
        env="rand_env_1",
        sensors="ibug_24",
        simulator="/simulator@host:42",
        range_cm=950.0000000000001,
        bearing=0.1,
        x=-5.4,
        y=-5.5,
        yaw=0.3,
        proximity=[0.0, 0.25],
    )
    msg = ros_msgs.fill_status(EpisodeStatus(), "map", **fields)
    assert ros_msgs.stamp_to_tick(msg.header) == 17 and msg.header.frame_id == "map"
    assert ros_msgs.status_to_dict(msg) == {**fields, "stamp_s": 1.7}  # float64 fields are exact
    with pytest.raises(TypeError, match="missing field"):
        ros_msgs.fill_status(EpisodeStatus(), "map", robot="bot0")
