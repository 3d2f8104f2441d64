"""The `Environment` dataclass and its checks (geometry, poses, goal reachability).

Geometry (facts §5): pixel (row r, column c) is the square of side `wall_box_px * resolution_m` centred on
world X = origin_x + r * resolution_m, Y = origin_y + c * resolution_m. Rows map to X (a transpose, no flip).
Everything outside the pixel grid counts as solid. The defaults are the original (kim) geometry.
Import these names from `footbot_sim.environment`; the file formats live in `footbot_sim.environment_io`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from footbot_sim.constants import BODY_RADIUS_M

KIM_SIZE_PX = 140
KIM_RESOLUTION_M = 0.1
KIM_ORIGIN_M = (-7.0, -7.0)
KIM_WALL_BOX_PX = 2
KIM_START = (-5.5, -5.5, 0.0)
KIM_GOAL = (4.0, 4.0)
KIM_ASTAR_START_PX = (20, 20)
KIM_ASTAR_GOAL_PX = (110, 110)


class EnvironmentFormatError(ValueError):
    """Malformed or invalid environment file / parameters (a ValueError, so the CLI prints one line)."""


@dataclass(frozen=True, eq=False)
class Environment:
    """One static indoor environment: a wall-pixel grid plus start pose, goal and A* cells."""

    pixels: np.ndarray  # uint8 [H, W], 1 = wall, 0 = free; read-only
    resolution_m: float = KIM_RESOLUTION_M
    origin_m: tuple[float, float] = KIM_ORIGIN_M
    wall_box_px: int = KIM_WALL_BOX_PX
    start: tuple[float, float, float] = KIM_START
    goal: tuple[float, float] = KIM_GOAL
    name: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    astar_start_px: tuple[int, int] = KIM_ASTAR_START_PX
    astar_goal_px: tuple[int, int] = KIM_ASTAR_GOAL_PX

    def __post_init__(self) -> None:
        pixels = np.asarray(self.pixels)
        if pixels.flags.writeable or pixels.dtype != np.uint8 or not pixels.flags.c_contiguous:
            # A private read-only copy: frozen means frozen (engines cache geometry derived from it).
            pixels = np.array(pixels, dtype=np.uint8, order="C")
            pixels.setflags(write=False)
        object.__setattr__(self, "pixels", pixels)

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.pixels.shape[0]), int(self.pixels.shape[1])

    @property
    def wall_half_m(self) -> float:
        """Half side of one wall square."""
        return 0.5 * self.wall_box_px * self.resolution_m

    def pixel_to_world(self, row: float, col: float) -> tuple[float, float]:
        return (self.origin_m[0] + row * self.resolution_m, self.origin_m[1] + col * self.resolution_m)

    def world_to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """The pixel whose centre is nearest to world (x, y) (may lie outside the grid)."""
        return (
            int(math.floor((x - self.origin_m[0]) / self.resolution_m + 0.5)),
            int(math.floor((y - self.origin_m[1]) / self.resolution_m + 0.5)),
        )

    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the pixel grid's area (pixel squares of side resolution)."""
        h, w = self.shape
        half = 0.5 * self.resolution_m
        return (
            self.origin_m[0] - half,
            self.origin_m[0] + (h - 1) * self.resolution_m + half,
            self.origin_m[1] - half,
            self.origin_m[1] + (w - 1) * self.resolution_m + half,
        )

    def disc_hits_wall(self, x: float, y: float, radius: float = BODY_RADIUS_M) -> bool:
        """True when a disc at (x, y) overlaps a wall square or leaves the grid (outside is solid)."""
        x_min, x_max, y_min, y_max = self.extent_m()
        if x - radius < x_min or x + radius > x_max or y - radius < y_min or y + radius > y_max:
            return True
        reach = radius + self.wall_half_m
        r0, c0 = self.world_to_pixel(x - reach, y - reach)
        r1, c1 = self.world_to_pixel(x + reach, y + reach)
        h, w = self.shape
        r0, c0, r1, c1 = max(r0 - 1, 0), max(c0 - 1, 0), min(r1 + 1, h - 1), min(c1 + 1, w - 1)
        rows, cols = np.nonzero(self.pixels[r0 : r1 + 1, c0 : c1 + 1])
        if rows.size == 0:
            return False
        cx = self.origin_m[0] + (rows + r0) * self.resolution_m
        cy = self.origin_m[1] + (cols + c0) * self.resolution_m
        # Distance from the disc centre to each square (0 inside it).
        dx = np.maximum(np.abs(x - cx) - self.wall_half_m, 0.0)
        dy = np.maximum(np.abs(y - cy) - self.wall_half_m, 0.0)
        return bool(np.any(dx * dx + dy * dy < radius * radius))


# ----------------------------------------------------------------------------------------------------
# validation


def dilate_3x3(mask: np.ndarray, iterations: int = 1) -> np.ndarray:
    """3x3 binary dilation (8-neighbours); pixels beyond the edge do not contribute."""
    out = mask.copy()
    for _ in range(iterations):
        grown = out.copy()
        grown[1:, :] |= out[:-1, :]
        grown[:-1, :] |= out[1:, :]
        wide = grown.copy()
        wide[:, 1:] |= grown[:, :-1]
        wide[:, :-1] |= grown[:, 1:]
        out = wide
    return out


def reachable(pixels: np.ndarray, start_px: tuple[int, int], goal_px: tuple[int, int]) -> bool:
    """Whether free pixels connect start and goal 8-connectedly (the A* move set)."""
    free = pixels == 0
    if not (free[start_px] and free[goal_px]):
        return False
    reach = np.zeros_like(free)
    reach[start_px] = True
    # Constrained dilation until the front stops growing: ~ path-length iterations of cheap array ops.
    while not reach[goal_px]:
        grown = dilate_3x3(reach) & free
        if np.array_equal(grown, reach):
            return False
        reach = grown
    return True


def validate_environment(env: Environment, source: str = "<environment>") -> Environment:
    """Check the poses and the goal's reachability; raises EnvironmentFormatError naming `source`."""
    h, w = env.shape
    if env.pixels.ndim != 2 or h < 3 or w < 3:
        raise EnvironmentFormatError(
            f"{source}: pixel grid must be 2-D and at least 3x3, got {env.pixels.shape}"
        )
    if not np.all((env.pixels == 0) | (env.pixels == 1)):
        raise EnvironmentFormatError(f"{source}: pixel grid must hold only 0 (free) and 1 (wall)")
    sx, sy, _ = env.start
    if env.disc_hits_wall(sx, sy):
        raise EnvironmentFormatError(
            f"{source}: start ({sx:g}, {sy:g}) is inside a wall (robot disc radius {BODY_RADIUS_M} m "
            "overlaps a wall square or the grid edge)"
        )
    gx, gy = env.goal
    if env.disc_hits_wall(gx, gy):
        raise EnvironmentFormatError(
            f"{source}: goal ({gx:g}, {gy:g}) is inside a wall (robot disc radius {BODY_RADIUS_M} m "
            "overlaps a wall square or the grid edge)"
        )
    for label, cell in (("astar_start_px", env.astar_start_px), ("astar_goal_px", env.astar_goal_px)):
        r, c = cell
        if not (0 <= r < h and 0 <= c < w):
            raise EnvironmentFormatError(f"{source}: {label} {list(cell)} is outside the {h}x{w} grid")
        if env.pixels[r, c]:
            raise EnvironmentFormatError(f"{source}: {label} {list(cell)} is a wall pixel")
    if not reachable(env.pixels, env.astar_start_px, env.astar_goal_px):
        raise EnvironmentFormatError(
            f"{source}: goal unreachable: no 8-connected free pixel path from A* start "
            f"{list(env.astar_start_px)} to A* goal {list(env.astar_goal_px)}"
        )
    return env
