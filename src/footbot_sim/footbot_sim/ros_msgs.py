"""Pure conversions between ROS 2 messages and the simulator's arrays (no rclpy, no running graph).

The topic/message contract is documented in docs/interfaces.md ("ROS 2 topics"). Readers here only use
attribute access, so they accept rclpy messages and the objects that mcap-ros2-support decodes alike.

- Proximity is a `sensor_msgs/LaserScan` in the preset's beam order. REP 117: a beam that hits nothing
  (reading 0 in the simulator) is `+inf`; any finite value is the hit distance in metres from the ray start.
  `ranges_to_proximity(proximity_to_ranges(p))` returns `p` rounded to float32 (the field's type), and
  `proximity_to_ranges(ranges_to_proximity(r))` returns `r` exactly.
- The I-Bug beams are not evenly spaced, so `angle_increment` cannot describe them: for uneven presets the
  scan carries `angle_increment = 0` and the true beam angles are those of the preset named in the status
  message (`sensors`); for even presets (EVOLVED_12) min/increment are exact.
- Time stamps are simulated time: tick k of an episode is stamped k * 0.1 s.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import MISSING, dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from footbot_sim.constants import DT_S, WHEEL_BASE_M

# I-Bug ROS bridge (ibug-facts §5): wheel cm/s = (v -+ 0.07 w) / 0.029112741.
TWIST_WHEEL_HALF_BASE_M = 0.07
TWIST_TO_CM_S_DIVISOR = 0.029112741
NS_PER_TICK = int(round(DT_S * 1e9))


class MessageError(ValueError):
    """A message that breaks the topic contract (wrong length, NaN, malformed JSON…)."""


# ---------------------------------------------------------------------------------------------- proximity
def proximity_to_ranges(proximity: np.ndarray) -> np.ndarray:
    """Simulator readings (0 = nothing hit) -> LaserScan ranges (inf = nothing hit), float32."""
    values = np.asarray(proximity, dtype=np.float64).ravel()
    ranges = values.astype(np.float32)
    ranges[values == 0.0] = np.inf
    return ranges


def ranges_to_proximity(ranges: Sequence[float], expected: int | None = None) -> np.ndarray:
    """LaserScan ranges -> simulator readings; +inf (and a 0 return) mean nothing hit."""
    values = np.asarray(ranges, dtype=np.float32).astype(np.float64)
    if expected is not None and values.size != expected:
        raise MessageError(f"proximity: expected {expected} ranges, got {values.size}")
    if np.isnan(values).any() or (values < 0).any() or np.isneginf(values).any():
        raise MessageError("proximity: ranges must be >= 0 or +inf (no NaN, no negative values)")
    values[np.isposinf(values)] = 0.0
    return values


@lru_cache(maxsize=16)
def scan_angles(ray_angles: tuple[float, ...]) -> tuple[float, float, float]:
    """(angle_min, angle_max, angle_increment) for a beam set; increment 0 when beams are uneven."""
    angles = np.asarray(ray_angles, dtype=np.float64)
    if angles.size == 0:
        return 0.0, 0.0, 0.0
    if angles.size == 1:
        return float(angles[0]), float(angles[0]), 0.0
    steps = np.diff(angles)
    even = bool(np.allclose(steps, steps[0], rtol=0.0, atol=1e-9))
    return float(angles[0]), float(angles[-1]), float(steps[0]) if even else 0.0


def fill_laser_scan(msg: Any, proximity: np.ndarray, ray_angles: Sequence[float], ray_length_m: float,
                    tick: int, frame_id: str) -> Any:
    """Fill a sensor_msgs/LaserScan with one robot's proximity readings."""
    set_stamp(msg.header, tick)
    msg.header.frame_id = frame_id
    msg.angle_min, msg.angle_max, msg.angle_increment = scan_angles(tuple(ray_angles))
    msg.time_increment = 0.0
    msg.scan_time = DT_S
    msg.range_min = 0.0
    msg.range_max = float(ray_length_m)
    # Plain floats (float32 when stored): cheaper than numpy for a couple of dozen beams per tick.
    msg.ranges = [math.inf if value == 0.0 else value for value in proximity.tolist()]
    return msg


# ---------------------------------------------------------------------------------------------- time
def set_stamp(header: Any, tick: int) -> None:
    nanoseconds = int(tick) * NS_PER_TICK
    header.stamp.sec, header.stamp.nanosec = divmod(nanoseconds, 1_000_000_000)


def stamp_to_tick(header: Any) -> int:
    return int(round((header.stamp.sec * 1_000_000_000 + header.stamp.nanosec) / NS_PER_TICK))


# ---------------------------------------------------------------------------------------------- wheels
def wheel_speeds_from_data(data: Sequence[float]) -> np.ndarray:
    """std_msgs/Float64MultiArray.data on `wheel_speeds` -> float64[2] (left, right) cm/s, validated."""
    values = np.asarray(list(data), dtype=np.float64)
    if values.shape != (2,):
        raise MessageError(f"wheel_speeds: expected 2 values [left, right] in cm/s, got {values.size}")
    if not np.isfinite(values).all():
        raise MessageError(f"wheel_speeds: values must be finite, got {values.tolist()}")
    return values


def twist_to_wheels(linear: float, angular: float) -> np.ndarray:
    """geometry_msgs/Twist (linear.x, angular.z in I-Bug twist units) -> wheel speeds in cm/s."""
    if not (math.isfinite(linear) and math.isfinite(angular)):
        raise MessageError(f"cmd_vel: linear.x and angular.z must be finite, got {linear}, {angular}")
    left = (linear - TWIST_WHEEL_HALF_BASE_M * angular) / TWIST_TO_CM_S_DIVISOR
    right = (linear + TWIST_WHEEL_HALF_BASE_M * angular) / TWIST_TO_CM_S_DIVISOR
    return np.array([left, right], dtype=np.float64)


def wheels_to_body_velocity(wheel_cm_s: np.ndarray) -> tuple[float, float]:
    """Differential drive: (left, right) cm/s -> (forward m/s, yaw rate rad/s) of the body."""
    left, right = (float(v) / 100.0 for v in wheel_cm_s)
    return (left + right) / 2.0, (right - left) / WHEEL_BASE_M


# ---------------------------------------------------------------------------------------------- pose
def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation about +Z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def quaternion_to_yaw(orientation: Any) -> float:
    """Yaw in (-pi, pi] of a quaternion message (x, y, z, w fields)."""
    x, y, z, w = (float(orientation.x), float(orientation.y), float(orientation.z), float(orientation.w))
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def fill_pose(pose: Any, x: float, y: float, yaw: float) -> None:
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), 0.0
    qx, qy, qz, qw = yaw_to_quaternion(float(yaw))
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = qx, qy, qz, qw


# ---------------------------------------------------------------------------------------------- status
@dataclass
class EpisodeStatus:
    """Payload of `status` (std_msgs/String, JSON): where the episode stands after a tick."""

    robot: str
    episode: int            # counts resets, from 0
    tick: int               # ticks simulated in this episode (0 = just reset)
    done: bool
    success: bool
    collided: bool
    path_length_m: float
    distance_m: float       # centre-to-centre distance to the goal
    env: str                # environment name
    sensors: str            # sensor preset name (gives the beam angles of `proximity`)
    # The tick's scalar readings, exact (JSON floats round-trip): the same values as goal_range,
    # goal_bearing and the pose topics, so a controller needs only `proximity` + `status` per tick.
    range_cm: float = 0.0
    bearing: float = 0.0
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    # The raw proximity readings (metres, 0 = nothing hit, float64): lets a controller run from `status`
    # alone (sensor_source "status"), exactly, with one message per tick.
    proximity: list[float] | None = None

    def to_json(self) -> str:
        # vars() instead of asdict(): this runs once per tick in the simulator's hot path.
        return json.dumps(vars(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> EpisodeStatus:
        try:
            payload = json.loads(text)
        except json.JSONDecodeError as exc:
            raise MessageError(f"status: not JSON ({exc.msg} at char {exc.pos})") from exc
        if not isinstance(payload, dict):
            raise MessageError("status: expected a JSON object")
        required = [n for n, f in cls.__dataclass_fields__.items() if f.default is MISSING]
        missing = [name for name in required if name not in payload]
        if missing:
            raise MessageError(f"status: missing field(s) {', '.join(missing)}")
        return cls(**{name: payload[name] for name in cls.__dataclass_fields__ if name in payload})


def observation_vector(proximity: np.ndarray, range_cm: float, bearing: float, x: float, y: float,
                       yaw: float, collided: bool, done: bool) -> dict[str, np.ndarray]:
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
