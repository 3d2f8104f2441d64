"""numba kernels of the batched engine: grid ray casting (Amanatides–Woo DDA), disc-vs-cell contact, step.

Imported lazily by `footbot_sim.engine` (numba is slow to import). Kernels are compiled once and cached
on disk (`cache=True`); fastmath stays off so results are deterministic and match the pymunk reference.
Parallel loops run over robots, which are independent, so the thread count never changes results.
Two exact shortcuts keep robots away from walls cheap: no contact queries when no solid cell lies within
reach of the swept disc, and no ray traversal when no solid cell lies within the rays' reach; both read
the Chebyshev clearance grid of the `WorldBatch`.
"""

from __future__ import annotations

import math
import os
import types
from collections.abc import Callable
from typing import Any

# Passive OpenMP waiting: on a machine shared with other jobs, spinning worker threads steal the cores
# the other gang member needs (measured 10x slower under load). Must be set before libgomp starts.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402

TWO_PI = 2.0 * math.pi
CONTACT_EPS_M = 1e-9  # a disc this close to a wall counts as touching it (crash flag)
MAX_CONTACT_ITERATIONS = 6
MIN_PUSH_M = 1e-13  # pushes below this are rounding noise; stop iterating
# A centre within this of a cell's side range counts as facing the side: the seam between two adjacent
# wall cells (whose shared face coordinates can differ by an ulp) must not act as a corner whose slanted
# normal would drift a robot pressed against a flat wall sideways.
SEAM_SNAP_M = 1e-12

# The kernels' argument groups, passed as tuples so that each signature names a group once (numba
# unpacks them for free). Arrays hold one entry per robot unless noted; outputs are written in place.
# geometry: the WorldBatch's solid, clearance, lower_left [W, 2], goal [W, 2] and cell_m
Geometry = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]
# poses: world index, x, y, yaw
Poses = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# status: collided, done, success, steps, path_length
Status = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# motion: max_wheel (cm/s), dt, wheel_base, radius, max_substep_m, success_radius, time_limit (ticks)
Motion = tuple[float, float, float, float, float, float, int]
# sensing: ray_cos, ray_sin (per ray), ray_origin, ray_length, use_range, use_bearing
Sensing = tuple[np.ndarray, np.ndarray, float, float, bool, bool]
# readings (outputs): proximity [N, rays], range_cm, bearing
Readings = tuple[np.ndarray, np.ndarray, np.ndarray]


@njit(cache=True)
def wrap_angle(angle: float) -> float:
    """Angle in [-π, π)."""
    return angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)


@njit(cache=True)
def is_solid(solid: np.ndarray, world: int, i: int, j: int) -> bool:
    """Cell occupancy; everything outside the grid is solid."""
    if i < 0 or j < 0 or i >= solid.shape[1] or j >= solid.shape[2]:
        return True
    return solid[world, i, j] != 0


@njit(cache=True)
def wall_margin(
    clearance: np.ndarray, world: int, left_x: float, low_y: float, cell: float, x: float, y: float
) -> float:
    """A lower bound on the distance from (x, y) to every wall: (Chebyshev clearance − 1)·cell."""
    i = int(math.floor((x - left_x) / cell))
    j = int(math.floor((y - low_y) / cell))
    if i < 0 or j < 0 or i >= clearance.shape[1] or j >= clearance.shape[2]:
        return 0.0
    return (clearance[world, i, j] - 1.0) * cell


@njit(cache=True)
def cast_ray(
    solid: np.ndarray,
    world: int,
    left_x: float,
    low_y: float,
    cell: float,
    ox: float,
    oy: float,
    dx: float,
    dy: float,
    length: float,
) -> float:
    """Distance from (ox, oy) along the unit direction (dx, dy) to the first solid cell; -1 if none ≤ length.

    Amanatides–Woo traversal with incremental crossing distances; the returned hit distance is recomputed
    from the exact face coordinate, so it agrees with an exact box query to ~1e-15 m.
    """
    i = int(math.floor((ox - left_x) / cell))
    j = int(math.floor((oy - low_y) / cell))
    if is_solid(solid, world, i, j):
        return 0.0
    step_i = 1 if dx > 0.0 else (-1 if dx < 0.0 else 0)
    step_j = 1 if dy > 0.0 else (-1 if dy < 0.0 else 0)
    t_x = math.inf
    t_y = math.inf
    delta_x = math.inf
    delta_y = math.inf
    if step_i != 0:
        t_x = (left_x + (i + (1 if step_i > 0 else 0)) * cell - ox) / dx
        delta_x = cell / abs(dx)
    if step_j != 0:
        t_y = (low_y + (j + (1 if step_j > 0 else 0)) * cell - oy) / dy
        delta_y = cell / abs(dy)
    while True:
        if t_x <= t_y:
            if t_x > length:
                return -1.0
            i += step_i
            if is_solid(solid, world, i, j):
                # Entered through the face at the lower (step +1) or upper (step −1) side of cell i.
                return (left_x + (i if step_i > 0 else i + 1) * cell - ox) / dx
            t_x += delta_x
        else:
            if t_y > length:
                return -1.0
            j += step_j
            if is_solid(solid, world, i, j):
                return (low_y + (j if step_j > 0 else j + 1) * cell - oy) / dy
            t_y += delta_y


@njit(cache=True)
def resolve_contact(
    solid: np.ndarray, world: int, left_x: float, low_y: float, cell: float, x: float, y: float, radius: float
) -> tuple[float, float, bool]:
    """Push the disc out of wall cells along the contact normal; returns (x, y, touching).

    Each iteration finds the deepest penetrating cell (closest point of the square to the centre) and
    moves the centre to exactly `radius` from it along the normal; the tangential part of the motion is
    kept, which is what makes the robot slide along walls. A few iterations settle concave corners.
    """
    touching = False
    reach = radius + CONTACT_EPS_M
    for _ in range(MAX_CONTACT_ITERATIONS):
        i0 = int(math.floor((x - reach - left_x) / cell))
        i1 = int(math.floor((x + reach - left_x) / cell))
        j0 = int(math.floor((y - reach - low_y) / cell))
        j1 = int(math.floor((y + reach - low_y) / cell))
        best_push = 0.0
        best_nx = 0.0
        best_ny = 0.0
        for i in range(i0, i1 + 1):
            x0 = left_x + i * cell
            x1 = x0 + cell
            cx = x if x0 - SEAM_SNAP_M <= x <= x1 + SEAM_SNAP_M else min(max(x, x0), x1)
            for j in range(j0, j1 + 1):
                if not is_solid(solid, world, i, j):
                    continue
                y0 = low_y + j * cell
                y1 = y0 + cell
                cy = y if y0 - SEAM_SNAP_M <= y <= y1 + SEAM_SNAP_M else min(max(y, y0), y1)
                ddx = x - cx
                ddy = y - cy
                d2 = ddx * ddx + ddy * ddy
                if d2 > reach * reach:
                    continue
                touching = True
                if d2 >= radius * radius:
                    continue
                if d2 > 0.0:
                    dist = math.sqrt(d2)
                    push = radius - dist
                    nx = ddx / dist
                    ny = ddy / dist
                else:
                    # Centre inside the square (only after a start in a wall): leave by the nearest face.
                    push = x - x0
                    nx = -1.0
                    ny = 0.0
                    if x1 - x < push:
                        push = x1 - x
                        nx = 1.0
                    if y - y0 < push:
                        push = y - y0
                        nx = 0.0
                        ny = -1.0
                    if y1 - y < push:
                        push = y1 - y
                        nx = 0.0
                        ny = 1.0
                    push += radius
                if push > best_push:
                    best_push = push
                    best_nx = nx
                    best_ny = ny
        if best_push < MIN_PUSH_M:
            break
        x += best_nx * best_push
        y += best_ny * best_push
    return x, y, touching


@njit(cache=True)
def sense_one(
    solid: np.ndarray,
    clearance: np.ndarray,
    world: int,
    left_x: float,
    low_y: float,
    cell: float,
    x: float,
    y: float,
    yaw: float,
    gx: float,
    gy: float,
    ray_cos: np.ndarray,
    ray_sin: np.ndarray,
    ray_origin: float,
    ray_length: float,
    use_range: bool,
    use_bearing: bool,
    proximity_row: np.ndarray,
) -> tuple[float, float]:
    """Fill one robot's proximity row; return (range_cm, bearing)."""
    need_heading = ray_cos.shape[0] > 0 or use_bearing
    cos_yaw = math.cos(yaw) if need_heading else 1.0
    sin_yaw = math.sin(yaw) if need_heading else 0.0
    reach = ray_origin + ray_length
    # Short rays (the evolved robot's 0.1 m) usually see nothing: one lookup replaces 12 traversals.
    all_clear = ray_cos.shape[0] > 0 and wall_margin(clearance, world, left_x, low_y, cell, x, y) > reach
    for r in range(ray_cos.shape[0]):
        if all_clear:
            proximity_row[r] = 0.0
            continue
        # cos/sin(yaw + a) by rotation: same angle to ~1e-16 rad, far cheaper than 2 trig calls.
        dx = cos_yaw * ray_cos[r] - sin_yaw * ray_sin[r]
        dy = sin_yaw * ray_cos[r] + cos_yaw * ray_sin[r]
        hit = cast_ray(
            solid, world, left_x, low_y, cell, x + ray_origin * dx, y + ray_origin * dy, dx, dy, ray_length
        )
        proximity_row[r] = hit if hit > 0.0 else 0.0
    off_x = gx - x
    off_y = gy - y
    range_cm = 100.0 * math.sqrt(off_x * off_x + off_y * off_y) if use_range else 0.0
    bearing = 0.0
    if use_bearing:
        bearing = math.atan2(-sin_yaw * off_x + cos_yaw * off_y, cos_yaw * off_x + sin_yaw * off_y)
    return range_cm, bearing


@njit(cache=True)
def sense_robot(k: int, geometry: Geometry, poses: Poses, sensing: Sensing, readings: Readings) -> None:
    """Fill robot k's row of the readings."""
    solid, clearance, lower_left, goal, cell = geometry
    world, x, y, yaw = poses
    ray_cos, ray_sin, ray_origin, ray_length, use_range, use_bearing = sensing
    proximity, range_cm, bearing = readings
    w = world[k]
    range_cm[k], bearing[k] = sense_one(
        solid, clearance, w, lower_left[w, 0], lower_left[w, 1], cell, x[k], y[k], yaw[k],
        goal[w, 0], goal[w, 1], ray_cos, ray_sin, ray_origin, ray_length, use_range, use_bearing,
        proximity[k],
    )  # fmt: skip


@njit(cache=True)
def move_robot(
    k: int, geometry: Geometry, poses: Poses, status: Status, wheels: np.ndarray, motion: Motion
) -> None:
    """One tick of robot k, in place: drive, contact, crash flag, termination. Done robots stay put."""
    solid, clearance, lower_left, goal, cell = geometry
    world, x, y, yaw = poses
    collided, done, success, steps, path_length = status
    max_wheel, dt, wheel_base, radius, max_substep_m, success_radius, time_limit = motion
    if done[k]:
        return
    w = world[k]
    left = wheels[k, 0]
    right = wheels[k, 1]
    # Non-finite commands are a controller fault: stand still rather than corrupt the state.
    if not math.isfinite(left):
        left = 0.0
    if not math.isfinite(right):
        right = 0.0
    left = min(max(left, -max_wheel), max_wheel)
    right = min(max(right, -max_wheel), max_wheel)
    speed = (left + right) / 2.0 / 100.0
    omega = (right - left) / (100.0 * wheel_base)
    # Chipmunk's update: position with the velocity held over the step, angle with ω.
    move_x = speed * math.cos(yaw[k]) * dt
    move_y = speed * math.sin(yaw[k]) * dt
    n_sub = max(1, int(math.ceil(math.sqrt(move_x * move_x + move_y * move_y) / max_substep_m)))
    sub_x = move_x / n_sub
    sub_y = move_y / n_sub
    px = x[k]
    py = y[k]
    touched = False
    # Walls farther than the move plus the radius: the same substeps without contact queries.
    margin = wall_margin(clearance, w, lower_left[w, 0], lower_left[w, 1], cell, px, py)
    near_wall = margin <= radius + 2.0 * CONTACT_EPS_M + math.sqrt(move_x * move_x + move_y * move_y)
    for _ in range(n_sub):
        px += sub_x
        py += sub_y
        if near_wall:
            px, py, touching = resolve_contact(
                solid, w, lower_left[w, 0], lower_left[w, 1], cell, px, py, radius
            )
            touched = touched or touching
    path_length[k] += math.sqrt((px - x[k]) ** 2 + (py - y[k]) ** 2)
    x[k] = px
    y[k] = py
    yaw[k] = wrap_angle(yaw[k] + omega * dt)
    if touched:
        collided[k] = True
    steps[k] += 1
    off_x = goal[w, 0] - px
    off_y = goal[w, 1] - py
    if math.sqrt(off_x * off_x + off_y * off_y) < success_radius:
        success[k] = True
        done[k] = True
    elif steps[k] >= time_limit:
        done[k] = True


def _sense_all(geometry: Geometry, poses: Poses, sensing: Sensing, readings: Readings) -> None:
    """Sense every robot."""
    for k in prange(poses[1].shape[0]):
        sense_robot(k, geometry, poses, sensing, readings)


def _step_all(
    geometry: Geometry,
    poses: Poses,
    status: Status,
    wheels: np.ndarray,
    motion: Motion,
    sensing: Sensing,
    readings: Readings,
) -> None:
    """One tick for every robot, in place: move, then sense."""
    for k in prange(poses[1].shape[0]):
        move_robot(k, geometry, poses, status, wheels, motion)
        sense_robot(k, geometry, poses, sensing, readings)


def _advance_all(geometry: Geometry, poses: Poses, status: Status, wheels: np.ndarray, motion: Motion,
                 sensing: Sensing, readings: Readings) -> int:  # fmt: skip
    """One tick for every robot, in place, keeping readings between ticks; returns the robots done.

    A robot done before the tick stays put, so its readings of the last tick (kept in `readings`) are
    what sensing would give again: only robots still running are sensed.
    """
    done = status[1]
    n_done = 0
    for k in prange(poses[1].shape[0]):
        if not done[k]:
            move_robot(k, geometry, poses, status, wheels, motion)
            sense_robot(k, geometry, poses, sensing, readings)
        if done[k]:
            n_done += 1
    return n_done


def _compile(body: Callable[..., None], name: str, *, parallel: bool) -> Any:
    """`body` compiled under its own name: prange threads over robots with parallel=True, runs as range
    without. A renamed copy of the function, because numba keys its disk cache by the function's name
    and bytecode, not by the compile flags: two dispatchers of one function would load each other's code.
    """
    func = types.FunctionType(body.__code__, body.__globals__, name)
    func.__qualname__ = name
    where = "threads over robots" if parallel else "on the calling thread: no thread start-up cost"
    func.__doc__ = f"{(body.__doc__ or '').rstrip('.')} ({where})."
    return njit(cache=True, parallel=parallel)(func)


# Each body compiled twice: threads for big batches, the calling thread for small ones. One body, so
# both give bit-identical results.
sense_batch = _compile(_sense_all, "sense_batch", parallel=True)
sense_serial = _compile(_sense_all, "sense_serial", parallel=False)
step_batch = _compile(_step_all, "step_batch", parallel=True)
step_serial = _compile(_step_all, "step_serial", parallel=False)
advance_batch = _compile(_advance_all, "advance_batch", parallel=True)
advance_serial = _compile(_advance_all, "advance_serial", parallel=False)
