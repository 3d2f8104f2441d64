"""Sensor configurations of the Foot-bot (facts §4, I-Bug facts §1) and the goal range/bearing model.

Proximity rays start on the body surface, at `ray_origin_radius_m` from the centre in the ray direction,
and read the distance in metres from that start to the first wall hit, or 0 when nothing is hit within
`ray_length_m` (the fork's distance sensor). Rays are cast box by box against the wall squares, and a square
that contains the ray's start is ignored (Chipmunk 6, argos-dynamics-facts §4): a ray starting inside a
wall, as it does while the robot presses into one, reads the next face it enters from outside. The
range-and-bearing sensor sits above the walls, so range and bearing ignore walls. Disabled range and bearing
read 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footbot_sim.constants import BODY_RADIUS_M


@dataclass(frozen=True)
class SensorConfig:
    """A sensor set: proximity rays (angles in rad CCW from forward, origin radius and length in m) and
    whether the goal range and bearing are sensed (disabled ones read 0).
    """

    ray_angles: tuple[float, ...]  # rad, CCW from forward
    ray_origin_radius_m: float = BODY_RADIUS_M
    ray_length_m: float = 0.1
    range: bool = True
    bearing: bool = True

    def __post_init__(self) -> None:
        if not all(math.isfinite(a) for a in self.ray_angles):
            raise ValueError(f"SensorConfig: field 'ray_angles' must be finite, got {self.ray_angles}")
        if not (math.isfinite(self.ray_length_m) and self.ray_length_m > 0):
            raise ValueError(f"SensorConfig: field 'ray_length_m' must be > 0, got {self.ray_length_m}")
        if not (math.isfinite(self.ray_origin_radius_m) and self.ray_origin_radius_m >= 0):
            raise ValueError(
                f"SensorConfig: field 'ray_origin_radius_m' must be >= 0, got {self.ray_origin_radius_m}"
            )

    @property
    def n_rays(self) -> int:
        """Number of proximity rays."""
        return len(self.ray_angles)

    def angles_array(self) -> np.ndarray:
        """The ray angles as float64 [n_rays] (rad, CCW from forward)."""
        return np.asarray(self.ray_angles, dtype=np.float64).reshape(-1)


# The 12 proximity rays of the evolved controllers (facts §4): π/24 + i·π/6, 0.1 m.
EVOLVED_12 = SensorConfig(
    ray_angles=tuple(math.pi / 24 + i * math.pi / 6 for i in range(12)), ray_length_m=0.1
)

# The 24 beams of the I-Bug robot (I-Bug facts §1): a 4-beam ring, then a 20-beam front wedge, 2 m.
IBUG_24 = SensorConfig(
    ray_angles=(0.0, math.pi / 2, math.pi, -math.pi / 2) + tuple(-0.52 + k * 0.0525 for k in range(20)),
    ray_length_m=2.0,
)

# The no-bearing task: range to the goal only.
RANGE_ONLY = SensorConfig(ray_angles=(), ray_length_m=0.1, range=True, bearing=False)


def goal_range_bearing(
    x: np.ndarray, y: np.ndarray, yaw: np.ndarray, goal: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Range (cm, centre to centre, through walls) and bearing (robot frame, CCW positive, [-π, π]).

    `goal` is float64 [N, 2]. The same formula as the numba kernel, so both engines agree bit for bit.
    """
    dx = goal[:, 0] - x
    dy = goal[:, 1] - y
    cos_yaw = np.cos(yaw)
    sin_yaw = np.sin(yaw)
    forward = cos_yaw * dx + sin_yaw * dy
    left = -sin_yaw * dx + cos_yaw * dy
    return 100.0 * np.sqrt(dx * dx + dy * dy), np.arctan2(left, forward)
