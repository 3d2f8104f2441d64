"""Linear-time solvability checks of an environment: the robot's disc and the A* move set.

Two questions, both answered by one breadth-first search (numba, cached on disk) in time linear in the
number of cells:

- **Can the robot's disc drive from the start to the goal?** The walls are the exact cell grid of
  `footbot_sim.world.cell_grid` (cells of side `resolution_m`, outside the grid solid). Disc centres are
  tried on the lattice of half cells (pitch `resolution_m / 2`): it holds every cell corner, edge
  midpoint and centre, so the point of a wall square nearest to a lattice point is a lattice point too,
  and the exact distance to the walls follows from a Euclidean distance transform on the lattice
  (Felzenszwalb and Huttenlocher, linear). A lattice point is free when that distance is at least the
  disc radius. Two 4-adjacent free points are joined: the disc sliding between them sweeps nothing that
  the two end discs miss, because wall edges lie on lattice coordinates. The half-cell pitch puts the
  centre line of every axis-aligned gap on the lattice, so a gap wider than the disc is never missed; a
  diagonal wall (squares touching at a corner) and a one-pixel gap narrower than the disc are closed.
- **Do the A* cells connect?** 8 moves on free pixels, as `footbot_sim.astar` searches, where a diagonal
  move between two wall pixels that touch at their corners is refused (it would cross a solid wall).

Library code: no ROS, no files.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from footbot_sim.world import cell_grid

# Lattice steps in the 4 (then 4 more diagonal) directions.
_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@njit(cache=True)
def _squared_distance(marked: np.ndarray, cap: int) -> np.ndarray:
    """Squared Euclidean distance (lattice units) from each point to the nearest marked one, min(., cap^2).

    Column scans then a lower envelope of parabolas per row (Felzenszwalb-Huttenlocher): linear. Capping the
    column distances keeps every value small and finite, which makes the envelope arithmetic exact; results
    below cap^2 are exact.
    """
    rows, cols = marked.shape
    big = cap * cap
    f = np.empty((rows, cols), dtype=np.float64)
    for j in range(cols):
        dist = cap
        for i in range(rows):
            dist = 0 if marked[i, j] else min(dist + 1, cap)
            f[i, j] = dist
        dist = cap
        for i in range(rows - 1, -1, -1):
            dist = 0 if marked[i, j] else min(dist + 1, cap)
            if dist < f[i, j]:
                f[i, j] = dist
    for i in range(rows):
        for j in range(cols):
            f[i, j] = f[i, j] * f[i, j]
    out = np.empty((rows, cols), dtype=np.float64)
    v = np.empty(cols, dtype=np.int64)
    z = np.empty(cols + 1, dtype=np.float64)
    for i in range(rows):
        k = 0
        v[0] = 0
        z[0] = -1e300
        z[1] = 1e300
        for q in range(1, cols):
            s = ((f[i, q] + q * q) - (f[i, v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            while s <= z[k]:
                k -= 1
                s = ((f[i, q] + q * q) - (f[i, v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = 1e300
        k = 0
        for q in range(cols):
            while z[k + 1] < q:
                k += 1
            d = (q - v[k]) * (q - v[k]) + f[i, v[k]]
            out[i, q] = min(d, big)
    return out


@njit(cache=True)
def _connected(
    free: np.ndarray,
    seeds: np.ndarray,
    targets: np.ndarray,
    eight: bool,
    dr: np.ndarray,
    dc: np.ndarray,
) -> bool:
    """Breadth-first search over `free` from the seed points; True once a target point is reached.

    4 moves, or 8 where a diagonal move is refused when both cells it passes between are not free.
    """
    rows, cols = free.shape
    seen = np.zeros((rows, cols), dtype=np.bool_)
    goal = np.zeros((rows, cols), dtype=np.bool_)
    for t in range(targets.shape[0]):
        goal[targets[t, 0], targets[t, 1]] = True
    queue = np.empty(rows * cols, dtype=np.int64)
    head = 0
    tail = 0
    for s in range(seeds.shape[0]):
        r, c = seeds[s, 0], seeds[s, 1]
        if free[r, c] and not seen[r, c]:
            seen[r, c] = True
            queue[tail] = r * cols + c
            tail += 1
    moves = 8 if eight else 4
    while head < tail:
        cur = queue[head]
        head += 1
        r = cur // cols
        c = cur - r * cols
        if goal[r, c]:
            return True
        for k in range(moves):
            nr = r + dr[k]
            nc = c + dc[k]
            if nr < 0 or nr >= rows or nc < 0 or nc >= cols or seen[nr, nc] or not free[nr, nc]:
                continue
            if k >= 4 and not free[nr, c] and not free[r, nc]:
                continue  # between two walls touching at a corner
            seen[nr, nc] = True
            queue[tail] = nr * cols + nc
            tail += 1
    return False


def pixels_connected(pixels: np.ndarray, start_px: tuple[int, int], goal_px: tuple[int, int]) -> bool:
    """Whether free pixels connect the two cells with the A* move set (8 moves, no diagonal-wall crossing)."""
    free = np.ascontiguousarray(np.asarray(pixels) == 0)
    seeds = np.array([start_px], dtype=np.int64)
    targets = np.array([goal_px], dtype=np.int64)
    return bool(_connected(free, seeds, targets, True, _DR, _DC))


def disc_lattice(pixels: np.ndarray, wall_box_px: int, resolution_m: float, radius_m: float) -> np.ndarray:
    """bool [2*Hc+1, 2*Wc+1]: half-cell lattice points where a disc of `radius_m` touches no wall.

    Lattice point (a, b) is the world point `lower_left + (a, b) * resolution_m / 2`, with `lower_left` the
    lower corner of the cell grid (`origin_m - wall_box_px * resolution_m / 2`).
    """
    solid = cell_grid(np.asarray(pixels), int(wall_box_px)) != 0
    rows, cols = solid.shape
    marked = np.zeros((2 * rows + 1, 2 * cols + 1), dtype=np.uint8)
    # A solid cell (i, j) covers the closed 3x3 block of lattice points from (2i, 2j).
    for di in range(3):
        for dj in range(3):
            marked[di : di + 2 * rows : 2, dj : dj + 2 * cols : 2] |= solid
    # Outside the cell grid is solid: its boundary touches the walls.
    marked[0, :] = marked[-1, :] = marked[:, 0] = marked[:, -1] = 1
    reach = 2.0 * radius_m / resolution_m  # the radius in lattice steps
    cap = int(math.ceil(reach)) + 1
    return _squared_distance(marked, cap) >= reach * reach


def lattice_points_near(
    x: float, y: float, lower_left: tuple[float, float], pitch_m: float, shape: tuple[int, int]
) -> np.ndarray:
    """int64 [K, 2]: the (up to 4) lattice points at the corners of the lattice square holding (x, y)."""
    u = (x - lower_left[0]) / pitch_m
    v = (y - lower_left[1]) / pitch_m
    points = {
        (a, b)
        for a in (math.floor(u), math.ceil(u))
        for b in (math.floor(v), math.ceil(v))
        if 0 <= a < shape[0] and 0 <= b < shape[1]
    }
    return np.array(sorted(points), dtype=np.int64).reshape(-1, 2)


def disc_path_exists(
    pixels: np.ndarray,
    wall_box_px: int,
    resolution_m: float,
    origin_m: tuple[float, float],
    radius_m: float,
    start_xy: tuple[float, float],
    goal_xy: tuple[float, float],
) -> tuple[bool, str]:
    """Whether a disc of `radius_m` can drive from `start_xy` to `goal_xy` (world metres).

    Returns (ok, why): `why` says which end has no room when a pose has no free lattice point beside it.
    """
    free = np.ascontiguousarray(disc_lattice(pixels, wall_box_px, resolution_m, radius_m))
    pitch = resolution_m / 2.0
    half_box = wall_box_px * resolution_m / 2.0
    lower_left = (float(origin_m[0]) - half_box, float(origin_m[1]) - half_box)
    ends = []
    for label, (x, y) in (("start", start_xy), ("goal", goal_xy)):
        points = lattice_points_near(x, y, lower_left, pitch, free.shape)
        points = points[free[points[:, 0], points[:, 1]]] if points.size else points
        if points.shape[0] == 0:
            return False, f"the {label} ({x:g}, {y:g}) leaves the robot's disc no room to move"
        ends.append(points)
    ok = bool(_connected(free, ends[0], ends[1], False, _DR, _DC))
    return ok, "" if ok else "no path for the robot's disc between them"
