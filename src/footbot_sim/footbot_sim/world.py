"""`WorldBatch`: the collision and sensor geometry of N environments as padded arrays.

Every wall of an `Environment` is a union of axis-aligned squares of side `wall_box_px · resolution`
centred on wall pixels, i.e. squares on a regular lattice. We therefore build a grid of square cells of
side `resolution` whose union equals the union of the wall squares *exactly*:

- the cell lattice is offset so that cell boundaries sit `wall_box_px · resolution / 2` away from pixel
  centres (for `wall_box_px = 2` the boundaries are the pixel centres: the grid is shifted half a pixel;
  for `wall_box_px = 1` it is the pixel grid itself);
- cell (i, j) is solid iff one of the pixels (i − k, j − l), 0 ≤ k, l < wall_box_px, is a wall (a
  `wall_box_px × wall_box_px` dilation).

The cell grid has `H + wall_box_px − 1` rows, so it reaches `(wall_box_px − 1) / 2` pixels beyond the pixel
grid; everything outside the cell grid is solid. (For the kim PNGs the 3 px border makes the difference
between "outside the pixel grid" and "outside the cell grid" invisible.) Grids of different sizes are
padded with solid cells to the largest one, which changes nothing because outside is solid anyway.

The union answers every query whose answer depends only on the solid set (contact, and rays that start
outside every wall). ARGoS rays are box-by-box queries that ignore a box containing the ray's start
(argos-dynamics-facts §4), so the batch also keeps the individual squares: `boxes[w, i, j]` = 1 where a
square's lower corner is cell (i, j); it covers cells i … i + b − 1 and j … j + b − 1 with b = `box_cells[w]`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


class EnvironmentLike(Protocol):
    """The fields of `footbot_sim.environment.Environment` that the engines read (read-only, so that the
    frozen Environment dataclass satisfies the protocol)."""

    @property
    def pixels(self) -> np.ndarray:
        """uint8 [H, W] wall grid: nonzero = wall pixel, 0 = free."""

    @property
    def resolution_m(self) -> float:
        """Side of a pixel in metres."""

    @property
    def origin_m(self) -> tuple[float, float]:
        """World (X, Y) in metres of the centre of pixel (0, 0)."""

    @property
    def wall_box_px(self) -> int:
        """Side of a wall square in pixels."""

    @property
    def start(self) -> tuple[float, float, float]:
        """Start pose (X m, Y m, yaw rad)."""

    @property
    def goal(self) -> tuple[float, float]:
        """Goal (X, Y) in metres."""

    @property
    def name(self) -> str:
        """Environment name (for messages and results)."""


def cell_grid(pixels: np.ndarray, wall_box_px: int) -> np.ndarray:
    """The exact cell occupancy (uint8) of the union of `wall_box_px`-pixel squares on wall pixels."""
    height, width = pixels.shape
    wall = pixels != 0
    solid = np.zeros((height + wall_box_px - 1, width + wall_box_px - 1), dtype=bool)
    for di in range(wall_box_px):
        for dj in range(wall_box_px):
            solid[di : di + height, dj : dj + width] |= wall
    return solid.astype(np.uint8)


CLEARANCE_CAP_CELLS = 8  # clearances are only used a few cells out; cap the distance transform there


def chebyshev_clearance(solid: np.ndarray, cap: int = CLEARANCE_CAP_CELLS) -> np.ndarray:
    """uint8 [N, Hc, Wc]: Chebyshev distance in cells from each cell to the nearest solid one (capped).

    Outside the grid counts as solid. A point in a cell of clearance k is at least (k − 1)·cell_m from
    every wall, which lets the kernels skip contact and short-ray work for robots away from walls.
    """
    n, rows, cols = solid.shape
    reached = np.ones((n, rows + 2, cols + 2), dtype=bool)  # a solid ring stands for "outside"
    reached[:, 1:-1, 1:-1] = solid != 0
    clearance = np.where(reached, 0, cap).astype(np.uint8)
    for k in range(1, cap):
        grown = reached.copy()
        grown[:, 1:, :] |= reached[:, :-1, :]
        grown[:, :-1, :] |= reached[:, 1:, :]
        wide = grown.copy()
        wide[:, :, 1:] |= grown[:, :, :-1]
        wide[:, :, :-1] |= grown[:, :, 1:]
        clearance[wide & ~reached] = k
        reached = wide
    return np.ascontiguousarray(clearance[:, 1:-1, 1:-1])


def _check_environment(env: Any, index: int) -> None:
    """Reject an environment whose fields cannot describe a lattice of wall squares."""
    label = f"environment #{index} ({getattr(env, 'name', '?')!r})"
    for field in ("pixels", "resolution_m", "origin_m", "wall_box_px", "start", "goal"):
        if not hasattr(env, field):
            raise ValueError(f"{label}: missing field {field!r}")
    pixels = np.asarray(env.pixels)
    if pixels.ndim != 2 or pixels.size == 0:
        raise ValueError(f"{label}: field 'pixels' must be a non-empty 2-D array, got shape {pixels.shape}")
    if not (isinstance(env.wall_box_px, int | np.integer) and env.wall_box_px >= 1):
        raise ValueError(f"{label}: field 'wall_box_px' must be an integer >= 1, got {env.wall_box_px!r}")
    if not (math.isfinite(float(env.resolution_m)) and float(env.resolution_m) > 0):
        raise ValueError(f"{label}: field 'resolution_m' must be a positive number, got {env.resolution_m!r}")
    for field, size in (("origin_m", 2), ("start", 3), ("goal", 2)):
        values = np.asarray(getattr(env, field), dtype=float)
        if values.shape != (size,) or not np.all(np.isfinite(values)):
            raise ValueError(f"{label}: field {field!r} must be {size} finite numbers, got {values.tolist()}")


@dataclass
class WorldBatch:
    """Geometry of N environments: `solid[w]` is the cell grid of world w (1 = wall, padded with 1)."""

    solid: np.ndarray  # uint8 [N, Hc, Wc]
    cell_m: float
    lower_left: np.ndarray  # float64 [N, 2]: world (X, Y) of the lower corner of cell (0, 0)
    start: np.ndarray  # float64 [N, 3]
    goal: np.ndarray  # float64 [N, 2]
    names: list[str]
    shape: np.ndarray  # int32 [N, 2]: unpadded cell-grid size of each world (for drawing / pymunk)
    clearance: np.ndarray  # uint8 [N, Hc, Wc]: `chebyshev_clearance(solid)`
    boxes: np.ndarray  # uint8 [N, Hc, Wc]: 1 at the lower corner cell of each wall square (= wall pixels)
    box_cells: np.ndarray  # int32 [N]: side of a wall square in cells (the environment's wall_box_px)

    @property
    def n(self) -> int:
        """Number of worlds."""
        return int(self.solid.shape[0])

    @classmethod
    def from_environments(cls, envs: Sequence[EnvironmentLike]) -> WorldBatch:
        """The batch of `envs` (all of one resolution), grids padded to the largest; ValueError if invalid."""
        envs = list(envs)
        if not envs:
            raise ValueError("WorldBatch.from_environments: the list of environments is empty")
        for index, env in enumerate(envs):
            _check_environment(env, index)
        cell_m = float(envs[0].resolution_m)
        for index, env in enumerate(envs):
            # One cell size for the whole batch keeps the kernels' lattice arithmetic shared.
            if abs(float(env.resolution_m) - cell_m) > 1e-12:
                raise ValueError(
                    f"environment #{index} ({env.name!r}): resolution_m {env.resolution_m} differs from "
                    f"the batch's {cell_m}; batch environments of one resolution only"
                )
        grids = [cell_grid(np.asarray(env.pixels), int(env.wall_box_px)) for env in envs]
        rows = max(grid.shape[0] for grid in grids)
        cols = max(grid.shape[1] for grid in grids)
        solid = np.ones((len(envs), rows, cols), dtype=np.uint8)
        boxes = np.zeros((len(envs), rows, cols), dtype=np.uint8)
        for index, grid in enumerate(grids):
            solid[index, : grid.shape[0], : grid.shape[1]] = grid
            pixels = np.asarray(envs[index].pixels) != 0
            boxes[index, : pixels.shape[0], : pixels.shape[1]] = pixels
        # The lattice boundaries sit half a wall square away from the pixel centres.
        lower_left = np.array(
            [
                [
                    float(env.origin_m[0]) - env.wall_box_px * cell_m / 2,
                    float(env.origin_m[1]) - env.wall_box_px * cell_m / 2,
                ]
                for env in envs
            ],
            dtype=np.float64,
        )
        return cls(
            solid=solid,
            cell_m=cell_m,
            lower_left=lower_left,
            start=np.array([env.start for env in envs], dtype=np.float64).reshape(len(envs), 3),
            goal=np.array([env.goal for env in envs], dtype=np.float64).reshape(len(envs), 2),
            names=[str(getattr(env, "name", f"env{index}")) for index, env in enumerate(envs)],
            shape=np.array([grid.shape for grid in grids], dtype=np.int32),
            clearance=chebyshev_clearance(solid),
            boxes=boxes,
            box_cells=np.array([int(env.wall_box_px) for env in envs], dtype=np.int32),
        )

    def is_solid(self, world: int, x: float, y: float) -> bool:
        """Whether the world point lies in a wall cell (or outside the grid)."""
        i = math.floor((x - self.lower_left[world, 0]) / self.cell_m)
        j = math.floor((y - self.lower_left[world, 1]) / self.cell_m)
        if i < 0 or j < 0 or i >= self.solid.shape[1] or j >= self.solid.shape[2]:
            return True
        return bool(self.solid[world, i, j])

    def wall_distance(self, world: int, x: np.ndarray, y: np.ndarray, reach_m: float = 0.5) -> np.ndarray:
        """Distance from each point to the nearest solid cell within `reach_m` (else `reach_m`); 0 inside.

        A vectorised numpy helper for tests and pose sampling, independent of the numba kernels.
        """
        x = np.atleast_1d(np.asarray(x, dtype=np.float64))
        y = np.atleast_1d(np.asarray(y, dtype=np.float64))
        reach_cells = int(math.ceil(reach_m / self.cell_m)) + 1
        best = np.full(x.shape, reach_m, dtype=np.float64)
        ci = np.floor((x - self.lower_left[world, 0]) / self.cell_m).astype(np.int64)
        cj = np.floor((y - self.lower_left[world, 1]) / self.cell_m).astype(np.int64)
        rows, cols = self.solid.shape[1:]
        for di in range(-reach_cells, reach_cells + 1):
            for dj in range(-reach_cells, reach_cells + 1):
                i, j = ci + di, cj + dj
                inside = (i >= 0) & (j >= 0) & (i < rows) & (j < cols)
                solid = np.ones(x.shape, dtype=bool)
                solid[inside] = self.solid[world, i[inside], j[inside]] != 0
                x0 = self.lower_left[world, 0] + i * self.cell_m
                y0 = self.lower_left[world, 1] + j * self.cell_m
                dx = np.maximum(np.maximum(x0 - x, x - (x0 + self.cell_m)), 0.0)
                dy = np.maximum(np.maximum(y0 - y, y - (y0 + self.cell_m)), 0.0)
                dist = np.hypot(dx, dy)
                best = np.where(solid, np.minimum(best, dist), best)
        return best
