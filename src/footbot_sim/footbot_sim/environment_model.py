"""The `Environment` dataclass and its checks (geometry, poses, goal reachability).

Geometry (facts §5): pixel (row r, column c) is the square of side `wall_box_px * resolution_m` centred on
world X = origin_x + r * resolution_m, Y = origin_y + c * resolution_m. Rows map to X (a transpose, no flip).
Everything outside the pixel grid counts as solid. The defaults are the original (kim) geometry.
Import these names from `footbot_sim.environment`; the file formats live in `footbot_sim.environment_io`.

Limits (checked by `validate_environment` and by the readers before they allocate anything): each side
of the pixel grid at most `MAX_GRID_SIDE_PX`, at most `MAX_GRID_CELLS` pixels in all, `wall_box_px` at
most `MAX_WALL_BOX_PX`, `resolution_m` within `RESOLUTION_RANGE_M`, origin, start and goal within
`MAX_COORD_M` of zero. Validation runs in time linear in the number of pixels (`footbot_sim.reachability`).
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


# Size limits (see the module docstring): a 2048 x 2048 grid validates in about a second and a few hundred
# MB; far past anything the generator (`MAX_SIZE_M` in `footbot_sim.generator`) or the original writes.
MAX_GRID_SIDE_PX = 4096
MAX_GRID_CELLS = 2048 * 2048
MAX_WALL_BOX_PX = 8
RESOLUTION_RANGE_M = (1e-3, 10.0)
MAX_COORD_M = 1e6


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
        """(rows H, columns W) of the pixel grid."""
        return int(self.pixels.shape[0]), int(self.pixels.shape[1])

    @property
    def wall_half_m(self) -> float:
        """Half side of one wall square."""
        return 0.5 * self.wall_box_px * self.resolution_m

    def pixel_to_world(self, row: float, col: float) -> tuple[float, float]:
        """World (X, Y) in m of the centre of pixel (row, col)."""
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
    """Whether free pixels connect start and goal with the A* move set (8 moves, no diagonal-wall
    crossing); linear time."""
    from footbot_sim.reachability import pixels_connected  # numba: only when validating

    free = np.asarray(pixels) == 0
    if not (free[start_px] and free[goal_px]):
        return False
    return pixels_connected(pixels, start_px, goal_px)


def check_grid_size(height: int, width: int, source: str) -> None:
    """Refuse a grid shape beyond the documented limits (before anything of that size is allocated)."""
    if height < 3 or width < 3:
        raise EnvironmentFormatError(f"{source}: pixel grid must be at least 3x3, got {height}x{width}")
    if height > MAX_GRID_SIDE_PX or width > MAX_GRID_SIDE_PX or height * width > MAX_GRID_CELLS:
        raise EnvironmentFormatError(
            f"{source}: pixel grid {height}x{width} is too large (at most {MAX_GRID_SIDE_PX} px a side "
            f"and {MAX_GRID_CELLS} px in all)"
        )


def check_geometry(resolution_m: float, origin_m: Any, wall_box_px: int, source: str) -> None:
    """Refuse a pixel pitch, origin or wall-square size outside the documented limits."""
    low, high = RESOLUTION_RANGE_M
    if not (math.isfinite(resolution_m) and low <= resolution_m <= high):
        raise EnvironmentFormatError(
            f"{source}: resolution_m must lie in [{low:g}, {high:g}] m, got {resolution_m!r}"
        )
    if not all(math.isfinite(v) and abs(v) <= MAX_COORD_M for v in origin_m):
        raise EnvironmentFormatError(
            f"{source}: origin_m must be finite and within {MAX_COORD_M:g} m of 0, got {list(origin_m)}"
        )
    if not 1 <= wall_box_px <= MAX_WALL_BOX_PX:
        raise EnvironmentFormatError(
            f"{source}: wall_box_px must lie in [1, {MAX_WALL_BOX_PX}], got {wall_box_px}"
        )


def validate_environment(env: Environment, source: str = "<environment>") -> Environment:
    """Check sizes, poses and solvability; raises EnvironmentFormatError naming `source`.

    Solvable means: the A* cells connect with the A* move set, and the robot's disc can drive from the
    world start to the world goal on the exact wall cells (`footbot_sim.reachability`). Linear time.
    """
    if env.pixels.ndim != 2:
        raise EnvironmentFormatError(f"{source}: pixel grid must be 2-D, got shape {env.pixels.shape}")
    h, w = env.shape
    check_grid_size(h, w, source)
    check_geometry(float(env.resolution_m), env.origin_m, int(env.wall_box_px), source)
    if not np.all((env.pixels == 0) | (env.pixels == 1)):
        raise EnvironmentFormatError(f"{source}: pixel grid must hold only 0 (free) and 1 (wall)")
    for label, pose in (("start", env.start), ("goal", env.goal)):
        if not all(math.isfinite(v) and abs(v) <= MAX_COORD_M for v in pose):
            raise EnvironmentFormatError(
                f"{source}: {label} must be finite and within {MAX_COORD_M:g} m of 0, got {list(pose)}"
            )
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
            f"{list(env.astar_start_px)} to A* goal {list(env.astar_goal_px)} (diagonal moves between "
            "two wall pixels are not allowed)"
        )
    from footbot_sim.reachability import disc_path_exists  # numba: only when validating

    ok, why = disc_path_exists(
        env.pixels, env.wall_box_px, env.resolution_m, env.origin_m, BODY_RADIUS_M, (sx, sy), (gx, gy)
    )
    if not ok:
        raise EnvironmentFormatError(
            f"{source}: goal unreachable: {why} (start ({sx:g}, {sy:g}), goal ({gx:g}, {gy:g}), "
            f"disc radius {BODY_RADIUS_M} m)"
        )
    return env
