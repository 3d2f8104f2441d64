"""Pure conversions between ROS 2 messages and the simulator's arrays (no rclpy, no running graph).

The topic contract is docs/interfaces.md ("ROS 2"). Fillers set attributes of a message object they are
given; readers only use attribute access, so they accept rclpy messages and the objects that
mcap-ros2-support or rosbags decode alike. Units are SI (REP 103) unless a name says otherwise.

- Time: tick k of an episode is sim time k * 0.1 s (`/clock` and every header stamp).
- Proximity: each group of evenly spaced beams of a sensor preset is one `sensor_msgs/LaserScan` in the
  `<robot>/proximity` frame (at the robot centre). A beam starts on the body surface, so its range from
  the frame origin is `ray_origin_radius + reading`; REP 117: a beam that hits nothing (reading 0 in the
  simulator) is `+inf`. EVOLVED_12 is one group; the I-Bug set is a 4-beam ring (0, pi/2, pi, 3pi/2) and a
  20-beam front wedge. Per-group LaserScans (rather than one PointCloud2) keep what a scan means to ROS
  tools: RViz/Foxglove draw them as scans and a Nav2 costmap clears along +inf / max-range beams, which a
  point cloud cannot say.
- Commands: `cmd_vel` is SI (m/s, rad/s), mapped to wheels by the differential-drive formula with the
  0.14 m wheelbase; when a wheel would pass the clamp both wheels are scaled down together (the
  curvature, i.e. the path, is kept). `wheel_speeds_cm_s` is the original controllers' [left, right] cm/s.
- Map: the exact wall geometry (the `WorldBatch` cells: the union of the wall squares) as an occupancy
  grid in the map frame, 100 = wall, 0 = free.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from footbot_sim.constants import DT_S, WHEEL_BASE_M

NS_PER_TICK = int(round(DT_S * 1e9))
EVEN_TOLERANCE_RAD = 1e-9
OCCUPIED, FREE = 100, 0
# EpisodeStatus fields in message order (neatnav_interfaces/msg/EpisodeStatus, besides the header).
STATUS_FIELDS = (
    "robot",
    "episode",
    "tick",
    "done",
    "success",
    "collided",
    "path_length_m",
    "distance_m",
    "env",
    "sensors",
    "simulator",
    "range_cm",
    "bearing",
    "x",
    "y",
    "yaw",
    "proximity",
)


class MessageError(ValueError):
    """A message that breaks the topic contract (wrong length, NaN, inf...)."""


# ---------------------------------------------------------------------------------------------- time
def tick_stamp(tick: int) -> tuple[int, int]:
    """(sec, nanosec) of tick `tick`'s sim time."""
    return divmod(int(tick) * NS_PER_TICK, 1_000_000_000)


def set_stamp(header: Any, tick: int) -> None:
    """Stamp `header` with tick `tick`'s sim time."""
    header.stamp.sec, header.stamp.nanosec = tick_stamp(tick)


def stamp_ns(stamp: Any) -> int:
    """builtin_interfaces/Time -> nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def stamp_to_tick(header: Any) -> int:
    """The tick of a header's stamp (inverse of `set_stamp`, rounded to the nearest tick)."""
    return int(round(stamp_ns(header.stamp) / NS_PER_TICK))


def fill_clock(msg: Any, tick: int) -> Any:
    """rosgraph_msgs/Clock of tick `tick`."""
    msg.clock.sec, msg.clock.nanosec = tick_stamp(tick)
    return msg


# ---------------------------------------------------------------------------------------------- proximity
@dataclass(frozen=True)
class ScanGroup:
    """Beams [start, stop) of a preset, evenly spaced: beam start + k is at angle_min + k * increment."""

    name: str
    start: int
    stop: int
    angle_min: float
    angle_increment: float

    @property
    def size(self) -> int:
        """Number of beams in the group."""
        return self.stop - self.start

    @property
    def angle_max(self) -> float:
        """Angle (rad) of the group's last beam."""
        return self.angle_min + (self.size - 1) * self.angle_increment


def _wrapped_step(a: float, b: float) -> float:
    """b - a in (-pi, pi]: the I-Bug ring 0, pi/2, pi, -pi/2 is evenly spaced by pi/2."""
    step = math.remainder(b - a, 2.0 * math.pi)
    return math.pi if step == -math.pi else step


@lru_cache(maxsize=16)
def scan_groups(ray_angles: tuple[float, ...], names: tuple[str, ...] = ()) -> tuple[ScanGroup, ...]:
    """Split a beam list into maximal runs of consecutive, evenly spaced beams (the LaserScan layout).

    A run's increment is the (wrapped) step between its first two beams; a beam that breaks it starts the
    next run. Groups are named by `names` in order, else `group<k>`; one group is named "".
    """
    angles = [float(a) for a in ray_angles]
    bounds: list[tuple[int, int, float]] = []
    start = 0
    while start < len(angles):
        stop, step = start + 1, 0.0
        if stop < len(angles):
            step = _wrapped_step(angles[start], angles[stop])
            stop += 1
            while (
                stop < len(angles)
                and abs(_wrapped_step(angles[stop - 1], angles[stop]) - step) <= EVEN_TOLERANCE_RAD
            ):
                stop += 1
        bounds.append((start, stop, step))
        start = stop
    if len(bounds) == 1:
        labels: Sequence[str] = ("",)
    elif len(names) == len(bounds):
        labels = names
    else:
        labels = [f"group{k}" for k in range(len(bounds))]
    pairs = zip(labels, bounds, strict=True)
    return tuple(ScanGroup(label, a, b, angles[a], step) for label, (a, b, step) in pairs)


def proximity_to_ranges(proximity: np.ndarray, origin_radius_m: float) -> np.ndarray:
    """Simulator readings (metres from the ray start, 0 = nothing hit) -> LaserScan ranges, float32.

    A range is measured from the scan frame's origin (the robot centre): origin radius + reading.
    """
    values = np.asarray(proximity, dtype=np.float64).ravel()
    ranges = (values + float(origin_radius_m)).astype(np.float32)
    ranges[values == 0.0] = np.inf
    return ranges


def ranges_to_proximity(
    ranges: Sequence[float], origin_radius_m: float, expected: int | None = None
) -> np.ndarray:
    """LaserScan ranges -> simulator readings; +inf means nothing hit (reading 0).

    The inverse of `proximity_to_ranges` up to float32 rounding. A finite range that rounding put inside
    the body (a hit at the very ray start) reads as the smallest positive distance, not as "no hit".
    """
    values = np.asarray(ranges, dtype=np.float32).astype(np.float64)
    if expected is not None and values.size != expected:
        raise MessageError(f"proximity: expected {expected} ranges, got {values.size}")
    if np.isnan(values).any() or (values < 0).any():
        raise MessageError("proximity: ranges must be >= 0 or +inf (no NaN, no negative values)")
    hit = np.isfinite(values)
    readings = np.zeros(values.size, dtype=np.float64)
    readings[hit] = np.maximum(values[hit] - float(origin_radius_m), np.finfo(np.float64).tiny)
    return readings


def fill_laser_scan(
    msg: Any,
    ranges: Sequence[float],
    group: ScanGroup,
    origin_radius_m: float,
    ray_length_m: float,
    tick: int,
    frame_id: str,
) -> Any:
    """Fill a sensor_msgs/LaserScan with one beam group's ranges (from `proximity_to_ranges`)."""
    set_stamp(msg.header, tick)
    msg.header.frame_id = frame_id
    msg.angle_min, msg.angle_max = group.angle_min, group.angle_max
    msg.angle_increment = group.angle_increment
    msg.time_increment = 0.0  # every beam is read at the tick's instant
    msg.scan_time = DT_S
    msg.range_min = float(origin_radius_m)
    msg.range_max = float(origin_radius_m + ray_length_m)
    msg.ranges = ranges
    return msg


# ---------------------------------------------------------------------------------------------- commands
# The accepted command range (a physically meaningful order for a 34.35 cm/s robot, with room for the
# unclamped I-Bug set-up): faster commands are refused (the node keeps running), never simulated.
MAX_COMMAND_CM_S = 1000.0  # wheel speed, cm/s (10 m/s)
MAX_TWIST_RAD_S = 2 * MAX_COMMAND_CM_S / 100.0 / WHEEL_BASE_M  # the spin of two opposite 10 m/s wheels


def wheel_speeds_from_data(data: Sequence[float]) -> np.ndarray:
    """std_msgs/Float64MultiArray.data on `wheel_speeds_cm_s` -> float64[2] (left, right) cm/s, validated."""
    values = np.asarray(list(data), dtype=np.float64)
    if values.shape != (2,):
        raise MessageError(f"wheel_speeds_cm_s: expected 2 values [left, right] in cm/s, got {values.size}")
    if not np.isfinite(values).all():
        raise MessageError(f"wheel_speeds_cm_s: values must be finite, got {values.tolist()}")
    if float(np.abs(values).max()) > MAX_COMMAND_CM_S:
        raise MessageError(
            f"wheel_speeds_cm_s: values must be within ±{MAX_COMMAND_CM_S:g} cm/s, got {values.tolist()}"
        )
    return values


def twist_to_wheels(
    linear_m_s: float, angular_rad_s: float, max_wheel_cm_s: float | None = None
) -> np.ndarray:
    """geometry_msgs/Twist (linear.x m/s, angular.z rad/s) -> (left, right) wheel speeds in cm/s.

    Differential drive with the 0.14 m wheelbase. With a clamp, a command that would drive a wheel past it
    is scaled down as a whole, so the robot follows the commanded arc more slowly.
    """
    if not (math.isfinite(linear_m_s) and math.isfinite(angular_rad_s)):
        raise MessageError(
            f"cmd_vel: linear.x and angular.z must be finite, got {linear_m_s}, {angular_rad_s}"
        )
    if abs(linear_m_s) > MAX_COMMAND_CM_S / 100.0 or abs(angular_rad_s) > MAX_TWIST_RAD_S:
        raise MessageError(
            f"cmd_vel: linear.x must be within ±{MAX_COMMAND_CM_S / 100.0:g} m/s and angular.z within "
            f"±{MAX_TWIST_RAD_S:g} rad/s, got {linear_m_s}, {angular_rad_s}"
        )
    turn = WHEEL_BASE_M / 2.0 * angular_rad_s
    wheels = np.array([linear_m_s - turn, linear_m_s + turn]) * 100.0
    fastest = float(np.abs(wheels).max())
    if max_wheel_cm_s is not None and fastest > max_wheel_cm_s:
        wheels *= max_wheel_cm_s / fastest
    return wheels


def wheels_to_body_velocity(wheel_cm_s: np.ndarray) -> tuple[float, float]:
    """Differential drive: (left, right) cm/s -> (forward m/s, yaw rate rad/s) of the body."""
    left, right = (float(v) / 100.0 for v in wheel_cm_s)
    return (left + right) / 2.0, (right - left) / WHEEL_BASE_M


# ---------------------------------------------------------------------------------------------- pose, tf
def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation about +Z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def quaternion_to_yaw(orientation: Any) -> float:
    """Yaw in (-pi, pi] of a quaternion message (x, y, z, w fields)."""
    x, y, z, w = (float(orientation.x), float(orientation.y), float(orientation.z), float(orientation.w))
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _set_rotation(q: Any, yaw: float) -> None:
    q.x, q.y, q.z, q.w = yaw_to_quaternion(float(yaw))


def fill_pose(pose: Any, x: float, y: float, yaw: float) -> None:
    """Set a geometry_msgs/Pose to (x, y, 0) m with heading `yaw` (rad) about Z."""
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), 0.0
    _set_rotation(pose.orientation, yaw)


def fill_transform(msg: Any, parent: str, child: str, x: float, y: float, yaw: float, tick: int) -> Any:
    """geometry_msgs/TransformStamped: `child`'s pose in `parent` at tick `tick`."""
    set_stamp(msg.header, tick)
    msg.header.frame_id, msg.child_frame_id = parent, child
    t = msg.transform.translation
    t.x, t.y, t.z = float(x), float(y), 0.0
    _set_rotation(msg.transform.rotation, yaw)
    return msg


def fill_point(msg: Any, x: float, y: float, tick: int, frame_id: str) -> Any:
    """geometry_msgs/PointStamped at (x, y, 0)."""
    set_stamp(msg.header, tick)
    msg.header.frame_id = frame_id
    msg.point.x, msg.point.y, msg.point.z = float(x), float(y), 0.0
    return msg


# ---------------------------------------------------------------------------------------------- map
@dataclass(frozen=True)
class GridLayout:
    """An occupancy grid: cell (i, j) spans [origin + (i, j) * resolution, + resolution) in the map frame."""

    width: int  # cells along map X
    height: int  # cells along map Y
    resolution_m: float
    origin_m: tuple[float, float]  # map (X, Y) of the lower corner of cell (0, 0)
    data: np.ndarray  # int8 [height * width], row-major in Y (index = j * width + i)


def occupancy_layout(solid: np.ndarray, lower_left: Sequence[float], cell_m: float) -> GridLayout:
    """A world's solid cells (uint8 [X cells, Y cells], as `WorldBatch.solid` without its padding).

    The simulator's cell (i, j) is along (X, Y); nav_msgs/OccupancyGrid stores rows of constant Y.
    """
    cells = np.asarray(solid) != 0
    data = np.where(cells.T, OCCUPIED, FREE).astype(np.int8).ravel()
    return GridLayout(
        int(cells.shape[0]),
        int(cells.shape[1]),
        float(cell_m),
        (float(lower_left[0]), float(lower_left[1])),
        data,
    )


def fill_occupancy_grid(msg: Any, layout: GridLayout, frame_id: str, tick: int = 0) -> Any:
    """nav_msgs/OccupancyGrid of `layout` in frame `frame_id`, stamped (and map_load_time) at tick `tick`."""
    set_stamp(msg.header, tick)
    msg.header.frame_id = frame_id
    info = msg.info
    info.map_load_time.sec, info.map_load_time.nanosec = tick_stamp(tick)
    info.resolution = layout.resolution_m
    info.width, info.height = layout.width, layout.height
    fill_pose(info.origin, layout.origin_m[0], layout.origin_m[1], 0.0)
    msg.data = layout.data.tolist()
    return msg


def grid_cells(msg: Any) -> tuple[np.ndarray, tuple[float, float], float]:
    """An OccupancyGrid back as (bool [X cells, Y cells] occupied, origin (X, Y), resolution)."""
    info = msg.info
    data = np.asarray(msg.data, dtype=np.int16).reshape(int(info.height), int(info.width))
    origin = (float(info.origin.position.x), float(info.origin.position.y))
    return data.T >= 50, origin, float(info.resolution)


# ---------------------------------------------------------------------------------------------- status
def fill_status(msg: Any, frame_id: str, **fields: Any) -> Any:
    """neatnav_interfaces/msg/EpisodeStatus from the STATUS_FIELDS values (all required), stamped by tick."""
    missing = [name for name in STATUS_FIELDS if name not in fields]
    if missing:
        raise TypeError(f"fill_status: missing field(s) {', '.join(missing)}")
    set_stamp(msg.header, fields["tick"])
    msg.header.frame_id = frame_id
    for name in STATUS_FIELDS:
        setattr(msg, name, fields[name])
    return msg


def status_to_dict(msg: Any) -> dict[str, Any]:
    """An EpisodeStatus message (rclpy, or as a bag reader decodes it) as plain JSON-able values."""
    out: dict[str, Any] = {}
    for name in STATUS_FIELDS:
        # a bag recorded before a field existed decodes without it: "" (strings are the only additions)
        value = getattr(msg, name, "")
        if name == "proximity":
            out[name] = [float(v) for v in value]
        elif isinstance(value, (bool, np.bool_)):
            out[name] = bool(value)
        elif isinstance(value, (int, np.integer)):
            out[name] = int(value)
        elif isinstance(value, (float, np.floating)):
            out[name] = float(value)
        else:
            out[name] = str(value)
    out["stamp_s"] = stamp_ns(msg.header.stamp) / 1e9
    return out


def observation_vector(
    proximity: np.ndarray,
    range_cm: float,
    bearing: float,
    x: float,
    y: float,
    yaw: float,
    collided: bool,
    done: bool,
) -> dict[str, np.ndarray]:
    """One robot's reading as the n = 1 columns of footbot_sim.engine.Observation (keyword arguments)."""
    return {
        "proximity": np.asarray(proximity, dtype=np.float64).reshape(1, -1),
        "range_cm": np.array([range_cm], dtype=np.float64),
        "bearing": np.array([bearing], dtype=np.float64),
        "x": np.array([x], dtype=np.float64),
        "y": np.array([y], dtype=np.float64),
        "yaw": np.array([yaw], dtype=np.float64),
        "collided": np.array([collided], dtype=bool),
        "done": np.array([done], dtype=bool),
    }


def finite_float(value: float, topic: str) -> float:
    """A scalar sensor value, rejecting NaN (inf is allowed: it is a legal "no return")."""
    number = float(value)
    if math.isnan(number):
        raise MessageError(f"{topic}: value is NaN")
    return number
