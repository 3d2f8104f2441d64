"""numba kernels of the batched engine: the ARGoS drive, disc-vs-cell contact, box-by-box rays, step.

Imported lazily by `footbot_sim.engine` (numba is slow to import). Kernels are compiled once and cached
on disk (`cache=True`); fastmath stays off so results are deterministic and match the pymunk reference.
Parallel loops run over robots, which are independent, so the thread count never changes results.
Two exact shortcuts keep robots away from walls cheap: no contact queries when no solid cell lies within
reach of the disc over the whole tick, and no ray traversal when no solid cell lies within the rays'
reach; both read the Chebyshev clearance grid of the `WorldBatch`.

Two motion models share the kernel (`engine.EpisodeParams.physics`): ARGOS, the default (the closed form
of ARGoS dynamics2d, argos-dynamics-facts §2-§3: 10 substeps, force-limited velocity joint, Coulomb wall
friction, no push-out), and KINEMATIC (the unicycle model with frictionless projection out of walls).
"""

from __future__ import annotations

import math
import os

# Passive OpenMP waiting: on a machine shared with other jobs, spinning worker threads steal the cores
# the other gang member needs (measured 10x slower under load). Must be set before libgomp starts.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402
from numba import prange  # noqa: E402

from footbot_sim.constants import (  # noqa: E402
    ARGOS_CM_TO_M,
    ARGOS_HALF,
    ARGOS_MAX_DV_M_S,
    ARGOS_SUBSTEP_S,
    ARGOS_SUBSTEPS,
    ARGOS_WALL_MU,
    ARGOS_WHEEL_BASE_M,
    DT_S,
    WHEEL_BASE_M,
)
from footbot_sim.jit import compiled_as, hot  # noqa: E402

TWO_PI = 2.0 * math.pi
CONTACT_EPS_M = 1e-9  # a disc this close to a wall counts as touching it (crash flag)
MAX_CONTACT_ITERATIONS = 6
MIN_PUSH_M = 1e-13  # pushes below this are rounding noise; stop iterating
# A centre within this of a cell's side range counts as facing the side: the seam between two adjacent
# wall cells (whose shared face coordinates can differ by an ulp) must not act as a corner whose slanted
# normal would drift a robot pressed against a flat wall sideways.
SEAM_SNAP_M = 1e-12
MAX_SUBSTEP_M = 0.02  # kinematic model: longest unresolved move, well under the radius and the 0.1 m wall
# Every wheel command is clamped to this whatever `max_wheel` says (10 m/s, 30 times the Foot-bot's top
# speed): it bounds the contact search (cells within one tick's travel) and the kinematic substeps, so no
# command, however large, makes a tick run long. Nothing physical comes near it (I-Bug's arcs need 37 cm/s).
HARD_WHEEL_LIMIT_CM_S = 1000.0
# Rows of the contact scratch that drivers pass to `move_robot`: the cells within one tick's reach of a
# disc at the clamped speeds (5 x 5 at 0.1 m cells); more are listed in several passes (`wall_cells`).
CONTACT_SCRATCH_CELLS = 36
# Robots per prange iteration in the batch kernels: they share one contact scratch.
ROBOTS_PER_CHUNK = 16
PHYSICS_ARGOS = 0
PHYSICS_KINEMATIC = 1

# The kernels' argument groups, passed as tuples so that each signature names a group once (numba
# unpacks them for free). Arrays hold one entry per robot unless noted; outputs are written in place.
# geometry: the WorldBatch's solid, clearance, boxes, box_cells [W], lower_left [W, 2], goal [W, 2], cell_m
Geometry = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]
# poses: world index, x, y, yaw
Poses = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# drive: world-frame velocity vx, vy (m/s) and angular speed omega (rad/s), carried between ticks
Drive = tuple[np.ndarray, np.ndarray, np.ndarray]
# status: collided, done, success, steps, path_length
Status = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# motion: physics (PHYSICS_*), max_wheel (cm/s), radius (m), success_radius (m), time_limit (ticks)
Motion = tuple[int, float, float, float, int]
# sensing: ray_cos, ray_sin (per ray), ray_origin, ray_length, use_range, use_bearing
Sensing = tuple[np.ndarray, np.ndarray, float, float, bool, bool]
# readings (outputs): proximity [N, rays], range_cm, bearing
Readings = tuple[np.ndarray, np.ndarray, np.ndarray]


@hot()
def wrap_angle(angle: float) -> float:
    """Angle in [-π, π)."""
    return angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)


@hot()
def is_solid(solid: np.ndarray, world: int, i: int, j: int) -> bool:
    """Cell occupancy; everything outside the grid is solid."""
    if i < 0 or j < 0 or i >= solid.shape[1] or j >= solid.shape[2]:
        return True
    return solid[world, i, j] != 0


@hot()
def wall_margin(
    clearance: np.ndarray, world: int, left_x: float, low_y: float, cell: float, x: float, y: float
) -> float:
    """A lower bound on the distance from (x, y) to every wall: (Chebyshev clearance − 1)·cell."""
    i = int(math.floor((x - left_x) / cell))
    j = int(math.floor((y - low_y) / cell))
    if i < 0 or j < 0 or i >= clearance.shape[1] or j >= clearance.shape[2]:
        return 0.0
    return (clearance[world, i, j] - 1.0) * cell


@hot()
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
    i: int,
    j: int,
) -> float:
    """Distance from (ox, oy) in cell (i, j) along the unit direction (dx, dy) to the first solid cell; -1
    if none ≤ length.

    Amanatides–Woo traversal with incremental crossing distances; the returned hit distance is recomputed
    from the exact face coordinate, so it agrees with an exact box query to ~1e-15 m. The start must lie
    in a free cell (`cast_ray_boxes` handles starts inside walls): then no wall square contains it, and the
    first solid cell entered is the nearest entry into any square.
    """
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


@hot()
def box_entry(
    x0: float, x1: float, y0: float, y1: float, ox: float, oy: float, inv_dx: float, inv_dy: float
) -> float:
    """Distance along the ray (unit direction with inverse components inv_dx, inv_dy; inf for a zero
    component) at which it enters the box [x0, x1] × [y0, y1] from outside; -1 if it misses.

    A box that strictly contains the start is ignored (-1), as Chipmunk 6 ignores it (argos-dynamics-facts
    §4); a start on the boundary reads 0, as in Chipmunk.
    """
    if x0 < ox < x1 and y0 < oy < y1:
        return -1.0
    near = -math.inf
    far = math.inf
    if math.isfinite(inv_dx):
        ta = (x0 - ox) * inv_dx
        tb = (x1 - ox) * inv_dx
        near = max(near, min(ta, tb))
        far = min(far, max(ta, tb))
    elif not (x0 <= ox <= x1):
        return -1.0
    if math.isfinite(inv_dy):
        ta = (y0 - oy) * inv_dy
        tb = (y1 - oy) * inv_dy
        near = max(near, min(ta, tb))
        far = min(far, max(ta, tb))
    elif not (y0 <= oy <= y1):
        return -1.0
    if near > far or far < 0.0:
        return -1.0
    return max(near, 0.0)


@hot()
def cast_ray_boxes(
    solid: np.ndarray,
    boxes: np.ndarray,
    world: int,
    box_cells: int,
    left_x: float,
    low_y: float,
    cell: float,
    ox: float,
    oy: float,
    dx: float,
    dy: float,
    length: float,
    i: int,
    j: int,
) -> float:
    """`cast_ray` for a start inside the walls: the nearest entry into a wall square not containing the start.

    Only a robot touching a wall gets here (its retained overlap puts ray starts inside squares). Wall
    squares of neighbouring pixels overlap, so the union says nothing about their faces: the traversal
    walks the cells along the ray and tests the individual squares covering each solid one, in order of
    distance, until a hit nearer than the next cell. Solid cells that no square covers (outside the grid,
    batch padding) are entered at their boundary. -1 if nothing is hit within `length`.
    """
    rows = solid.shape[1]
    cols = solid.shape[2]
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
    inv_dx = 1.0 / dx if dx != 0.0 else math.inf
    inv_dy = 1.0 / dy if dy != 0.0 else math.inf
    best = math.inf
    t_cell = 0.0  # where the ray enters cell (i, j)
    while t_cell <= length and t_cell <= best:
        if i < 0 or j < 0 or i >= rows or j >= cols:
            if t_cell > 0.0:
                best = min(best, t_cell)
                break
        elif solid[world, i, j] != 0:
            covered = False
            for k in range(box_cells):
                bi = i - k
                if bi < 0:
                    break
                for m in range(box_cells):
                    bj = j - m
                    if bj < 0:
                        break
                    if boxes[world, bi, bj] == 0:
                        continue
                    covered = True
                    hit = box_entry(
                        left_x + bi * cell,
                        left_x + (bi + box_cells) * cell,
                        low_y + bj * cell,
                        low_y + (bj + box_cells) * cell,
                        ox,
                        oy,
                        inv_dx,
                        inv_dy,
                    )
                    if hit >= 0.0 and hit < best:
                        best = hit
            if not covered and t_cell > 0.0:
                best = min(best, t_cell)
        if t_x <= t_y:
            t_cell = t_x
            i += step_i
            t_x += delta_x
        else:
            t_cell = t_y
            j += step_j
            t_y += delta_y
    return best if best <= length else -1.0


@hot()
def wall_cells(
    solid: np.ndarray,
    world: int,
    left_x: float,
    low_y: float,
    cell: float,
    x: float,
    y: float,
    reach: float,
    cells: np.ndarray,
    first: int,
) -> tuple[int, float, int]:
    """The solid cells within `reach` of (x, y), in (i, j) order, into `cells` (rows [x0, x1, y0, y1, i, j]).

    The search window is scanned from its position `first` until `cells` is full: returns (count, distance
    from (x, y) to the nearest cell listed, inf if none, the window position to resume from or -1 once the
    window is exhausted). The list lives in a scratch the driver passes, so no tick allocates; a window
    with more cells than the scratch holds (very fast robots, tiny cells) is listed in several passes, in
    the same order, so the contacts are the same.
    """
    i0 = int(math.floor((x - reach - left_x) / cell))
    i1 = int(math.floor((x + reach - left_x) / cell))
    j0 = int(math.floor((y - reach - low_y) / cell))
    j1 = int(math.floor((y + reach - low_y) / cell))
    rows = j1 - j0 + 1
    window = (i1 - i0 + 1) * rows
    capacity = cells.shape[0]
    count = 0
    nearest = math.inf
    for position in range(first, window):
        i = i0 + position // rows
        j = j0 + position % rows
        if not is_solid(solid, world, i, j):
            continue
        x0 = left_x + i * cell
        x1 = x0 + cell
        ddx = x - min(max(x, x0), x1)
        y0 = low_y + j * cell
        y1 = y0 + cell
        ddy = y - min(max(y, y0), y1)
        distance = math.sqrt(ddx * ddx + ddy * ddy)
        if distance > reach:
            continue  # out of reach for the whole tick
        if count == capacity:
            return count, nearest, position
        nearest = min(nearest, distance)
        cells[count, 0] = x0
        cells[count, 1] = x1
        cells[count, 2] = y0
        cells[count, 3] = y1
        cells[count, 4] = i
        cells[count, 5] = j
        count += 1
    return count, nearest, -1


@hot()
def slide_on_walls(
    solid: np.ndarray,
    world: int,
    cells: np.ndarray,
    count: int,
    x: float,
    y: float,
    vx: float,
    vy: float,
    radius: float,
    mu: float,
) -> tuple[float, float, bool]:
    """The ARGoS contact rule at one substep against `wall_cells`: the new velocity, and whether the disc
    touches a wall.

    For each wall contact with outward normal n and V·n < 0 (argos-dynamics-facts §3): the inward part
    j = −V·n is removed, then the tangential part shrinks by min(|V_t|, μ·j). Nothing pushes the disc
    out (Chipmunk's 0.1 m slop), so an overlap made by the substep that hit is kept and the robot only
    stops approaching. Contacts are with the union of the cells: a face, or a corner of the union. A cell
    corner on the face of a solid neighbour is no corner of the union (it would tilt the normal of a flat
    wall at every seam between squares), so it is left to that neighbour.
    """
    touching = False
    reach = radius + CONTACT_EPS_M
    for c in range(count):
        x0, x1, y0, y1 = cells[c, 0], cells[c, 1], cells[c, 2], cells[c, 3]
        cx = min(max(x, x0), x1)
        cy = min(max(y, y0), y1)
        ddx = x - cx
        ddy = y - cy
        d2 = ddx * ddx + ddy * ddy
        if d2 > reach * reach:
            continue
        if cx != x and cy != y:
            i, j = int(cells[c, 4]), int(cells[c, 5])
            if is_solid(solid, world, i - 1 if cx == x0 else i + 1, j) or is_solid(
                solid, world, i, j - 1 if cy == y0 else j + 1
            ):
                continue
        touching = True
        if d2 >= radius * radius:
            continue
        if d2 > 0.0:
            dist = math.sqrt(d2)
            nx = ddx / dist
            ny = ddy / dist
        else:
            # Centre inside the cell (only beyond the model: an impact faster than the radius per substep):
            # the nearest face's normal.
            nx, ny = -1.0, 0.0
            best = x - x0
            if x1 - x < best:
                best, nx, ny = x1 - x, 1.0, 0.0
            if y - y0 < best:
                best, nx, ny = y - y0, 0.0, -1.0
            if y1 - y < best:
                nx, ny = 0.0, 1.0
        vn = vx * nx + vy * ny
        if vn < 0.0:
            impulse = -vn  # per unit mass, m/s
            vx += impulse * nx
            vy += impulse * ny
            tx = -ny
            ty = nx
            vt = vx * tx + vy * ty
            cut = min(abs(vt), mu * impulse)
            new_vt = vt - cut if vt > 0.0 else vt + cut
            vx += (new_vt - vt) * tx
            vy += (new_vt - vt) * ty
    return vx, vy, touching


@hot()
def argos_substep(
    x: float, y: float, yaw: float, vx: float, vy: float, omega: float, target_vx: float, target_vy: float
) -> tuple[float, float, float, float, float]:
    """One 0.01 s substep without contact: the pose advances with the current velocity, then the velocity
    moves toward the target by at most the 15 N joint's 0.0892857 m/s; (x, y, yaw, vx, vy)."""
    x += vx * ARGOS_SUBSTEP_S
    y += vy * ARGOS_SUBSTEP_S
    yaw += omega * ARGOS_SUBSTEP_S
    dvx = target_vx - vx
    dvy = target_vy - vy
    dv2 = dvx * dvx + dvy * dvy
    if dv2 > ARGOS_MAX_DV_M_S * ARGOS_MAX_DV_M_S:
        scale = ARGOS_MAX_DV_M_S / math.sqrt(dv2)
        dvx *= scale
        dvy *= scale
    return x, y, yaw, vx + dvx, vy + dvy


@hot()
def drive_argos(
    solid: np.ndarray,
    clearance: np.ndarray,
    world: int,
    left_x: float,
    low_y: float,
    cell: float,
    x: float,
    y: float,
    yaw: float,
    vx: float,
    vy: float,
    omega: float,
    left: float,
    right: float,
    radius: float,
    scratch: np.ndarray,
) -> tuple[float, float, float, float, float, float, bool]:
    """One tick of the ARGoS dynamics2d drive: (x, y, yaw, vx, vy, omega, touched) after it.

    Closed form of argos-dynamics-facts §2: the target velocity V* is ½(v_l + v_r) along the heading at
    the start of the tick and ω* = (v_r − v_l)/0.14f (wheels in cm/s times 0.01f); both wheels at 0 mean
    rest. Each of the 10 substeps of 0.01 s first advances the pose with the current velocity, then moves
    V toward V* by at most the 15 N joint's 0.0892857 m/s, applies the wall contacts, and sets ω = ω*.
    """
    if left == 0.0 and right == 0.0:
        target_vx = 0.0
        target_vy = 0.0
        target_omega = 0.0
    else:
        v_left = left * ARGOS_CM_TO_M
        v_right = right * ARGOS_CM_TO_M
        speed = (v_left + v_right) * ARGOS_HALF
        target_vx = speed * math.cos(yaw)
        target_vy = speed * math.sin(yaw)
        target_omega = (v_right - v_left) / ARGOS_WHEEL_BASE_M
    # |V| never exceeds max(|V|, |V*|) during the tick (each substep moves V toward V*, contacts only
    # shrink it), so substep k ends within k·|V|max·h of the start: contact queries start at the first
    # substep that can reach a wall, and there are none when no wall is in reach this tick.
    speed_max = max(math.sqrt(vx * vx + vy * vy), math.sqrt(target_vx * target_vx + target_vy * target_vy))
    reach = radius + 2.0 * CONTACT_EPS_M + DT_S * speed_max
    touched = False
    if wall_margin(clearance, world, left_x, low_y, cell, x, y) <= reach:
        x_start = x
        y_start = y
        count, nearest, more = wall_cells(solid, world, left_x, low_y, cell, x, y, reach, scratch, 0)
        listed = more < 0  # every cell in reach fits the scratch: one list for the whole tick
        while more >= 0:  # the nearest over the rest of the window (the lists are made again below)
            _, rest, more = wall_cells(solid, world, left_x, low_y, cell, x, y, reach, scratch, more)
            nearest = min(nearest, rest)
        gap = nearest - radius - 2.0 * CONTACT_EPS_M
        first_query = ARGOS_SUBSTEPS + 1
        if gap <= DT_S * speed_max:
            first_query = max(1, int(gap / (ARGOS_SUBSTEP_S * speed_max))) if gap > 0.0 else 1
        for sub in range(1, ARGOS_SUBSTEPS + 1):
            x, y, yaw, vx, vy = argos_substep(x, y, yaw, vx, vy, omega, target_vx, target_vy)
            if sub >= first_query:
                if listed:
                    vx, vy, touching = slide_on_walls(
                        solid, world, scratch, count, x, y, vx, vy, radius, ARGOS_WALL_MU
                    )
                else:  # the same cells in the same order, one scratch-full at a time
                    touching = False
                    more = 0
                    while more >= 0:
                        part, _, more = wall_cells(
                            solid, world, left_x, low_y, cell, x_start, y_start, reach, scratch, more
                        )
                        vx, vy, touched_part = slide_on_walls(
                            solid, world, scratch, part, x, y, vx, vy, radius, ARGOS_WALL_MU
                        )
                        touching = touching or touched_part
                touched = touched or touching
            omega = target_omega
    else:
        for _ in range(ARGOS_SUBSTEPS):
            x, y, yaw, vx, vy = argos_substep(x, y, yaw, vx, vy, omega, target_vx, target_vy)
            omega = target_omega
    return x, y, yaw, vx, vy, omega, touched


@hot()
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


@hot()
def sense_one(
    solid: np.ndarray,
    clearance: np.ndarray,
    boxes: np.ndarray,
    box_cells: int,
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
        ox = x + ray_origin * dx
        oy = y + ray_origin * dy
        i = int(math.floor((ox - left_x) / cell))
        j = int(math.floor((oy - low_y) / cell))
        if is_solid(solid, world, i, j):
            # The start lies in a wall (a robot touching it): box by box, skipping the boxes around it.
            hit = cast_ray_boxes(
                solid, boxes, world, box_cells, left_x, low_y, cell, ox, oy, dx, dy, ray_length, i, j
            )
        else:
            hit = cast_ray(solid, world, left_x, low_y, cell, ox, oy, dx, dy, ray_length, i, j)
        proximity_row[r] = hit if hit > 0.0 else 0.0
    off_x = gx - x
    off_y = gy - y
    range_cm = 100.0 * math.sqrt(off_x * off_x + off_y * off_y) if use_range else 0.0
    bearing = 0.0
    if use_bearing:
        bearing = math.atan2(-sin_yaw * off_x + cos_yaw * off_y, cos_yaw * off_x + sin_yaw * off_y)
    return range_cm, bearing


@hot()
def sense_robot(k: int, geometry: Geometry, poses: Poses, sensing: Sensing, readings: Readings) -> None:
    """Fill robot k's row of the readings."""
    solid, clearance, boxes, box_cells, lower_left, goal, cell = geometry
    world, x, y, yaw = poses
    ray_cos, ray_sin, ray_origin, ray_length, use_range, use_bearing = sensing
    proximity, range_cm, bearing = readings
    w = world[k]
    range_cm[k], bearing[k] = sense_one(
        solid,
        clearance,
        boxes,
        box_cells[w],
        w,
        lower_left[w, 0],
        lower_left[w, 1],
        cell,
        x[k],
        y[k],
        yaw[k],
        goal[w, 0],
        goal[w, 1],
        ray_cos,
        ray_sin,
        ray_origin,
        ray_length,
        use_range,
        use_bearing,
        proximity[k],
    )


@hot()
def drive_kinematic(
    solid: np.ndarray,
    clearance: np.ndarray,
    world: int,
    left_x: float,
    low_y: float,
    cell: float,
    x: float,
    y: float,
    yaw: float,
    left: float,
    right: float,
    radius: float,
) -> tuple[float, float, float, float, float, float, bool]:
    """One tick of the kinematic model: (x, y, yaw, vx, vy, omega, touched) after it.

    The unicycle moves exactly at the commanded speeds, v·(cos ψ, sin ψ)·dt with ψ the heading at the start
    of the tick, then ψ += ω·dt; the move is split into substeps of at most `MAX_SUBSTEP_M`, each followed
    by a frictionless projection out of the walls (`resolve_contact`). No state carries over.
    """
    speed = (left + right) / 2.0 / 100.0
    omega = (right - left) / (100.0 * WHEEL_BASE_M)
    move_x = speed * math.cos(yaw) * DT_S
    move_y = speed * math.sin(yaw) * DT_S
    n_sub = max(1, int(math.ceil(math.sqrt(move_x * move_x + move_y * move_y) / MAX_SUBSTEP_M)))
    sub_x = move_x / n_sub
    sub_y = move_y / n_sub
    px = x
    py = y
    touched = False
    # Walls farther than the move plus the radius: the same substeps without contact queries.
    margin = wall_margin(clearance, world, left_x, low_y, cell, px, py)
    near_wall = margin <= radius + 2.0 * CONTACT_EPS_M + math.sqrt(move_x * move_x + move_y * move_y)
    for _ in range(n_sub):
        px += sub_x
        py += sub_y
        if near_wall:
            px, py, touching = resolve_contact(solid, world, left_x, low_y, cell, px, py, radius)
            touched = touched or touching
    return px, py, yaw + omega * DT_S, speed * math.cos(yaw), speed * math.sin(yaw), omega, touched


@hot()
def tick_robot(
    solid: np.ndarray,
    clearance: np.ndarray,
    w: int,
    left_x: float,
    low_y: float,
    cell: float,
    goal_x: float,
    goal_y: float,
    motion: Motion,
    x: float,
    y: float,
    yaw: float,
    vx: float,
    vy: float,
    omega: float,
    steps: int,
    path_length: float,
    left: float,
    right: float,
    scratch: np.ndarray,
) -> tuple[float, float, float, float, float, float, bool, int, float, bool, bool]:
    """One tick of one robot that is not done, on plain values: drive, contact, termination.

    Returns (x, y, yaw, vx, vy, omega, touched, steps, path_length, success, done). The one definition of
    a tick: `move_robot` (a robot of the batch arrays) and the whole-episode kernel (a robot held in local
    variables for its whole episode) both call it.
    """
    physics, max_wheel, radius, success_radius, time_limit = motion
    # Non-finite commands are a controller fault: stand still rather than corrupt the state.
    if not math.isfinite(left):
        left = 0.0
    if not math.isfinite(right):
        right = 0.0
    limit = min(max_wheel, HARD_WHEEL_LIMIT_CM_S)
    left = min(max(left, -limit), limit)
    right = min(max(right, -limit), limit)
    if physics == PHYSICS_KINEMATIC:
        px, py, new_yaw, vx, vy, omega, touched = drive_kinematic(
            solid, clearance, w, left_x, low_y, cell, x, y, yaw, left, right, radius
        )
    else:
        px, py, new_yaw, vx, vy, omega, touched = drive_argos(
            solid, clearance, w, left_x, low_y, cell, x, y, yaw, vx, vy, omega, left, right, radius, scratch
        )
    path_length += math.sqrt((px - x) ** 2 + (py - y) ** 2)
    steps += 1
    off_x = goal_x - px
    off_y = goal_y - py
    success = False
    done = False
    if math.sqrt(off_x * off_x + off_y * off_y) < success_radius:
        success = True
        done = True
    elif steps >= time_limit:
        done = True
    return px, py, wrap_angle(new_yaw), vx, vy, omega, touched, steps, path_length, success, done


@hot()
def move_robot(
    k: int,
    geometry: Geometry,
    poses: Poses,
    drive: Drive,
    status: Status,
    wheels: np.ndarray,
    motion: Motion,
    scratch: np.ndarray,
) -> None:
    """One tick of robot k, in place (`tick_robot` on its row): drive, contact, crash flag, termination.
    Done robots stay put.

    `scratch` (float64 [CONTACT_SCRATCH_CELLS, 6]) holds the contact cells; a driver passes one per thread.
    """
    solid, clearance, boxes, box_cells, lower_left, goal, cell = geometry
    world, x, y, yaw = poses
    vx, vy, omega = drive
    collided, done, success, steps, path_length = status
    if done[k]:
        return
    w = world[k]
    (x[k], y[k], yaw[k], vx[k], vy[k], omega[k], touched, steps[k], path_length[k], success[k], done[k]) = (
        tick_robot(
            solid,
            clearance,
            w,
            lower_left[w, 0],
            lower_left[w, 1],
            cell,
            goal[w, 0],
            goal[w, 1],
            motion,
            x[k],
            y[k],
            yaw[k],
            vx[k],
            vy[k],
            omega[k],
            steps[k],
            path_length[k],
            wheels[k, 0],
            wheels[k, 1],
            scratch,
        )
    )
    if touched:
        collided[k] = True


def _sense_all(geometry: Geometry, poses: Poses, sensing: Sensing, readings: Readings) -> None:
    """Sense every robot."""
    for k in prange(poses[1].shape[0]):
        sense_robot(k, geometry, poses, sensing, readings)


def _step_all(
    geometry: Geometry,
    poses: Poses,
    drive: Drive,
    status: Status,
    wheels: np.ndarray,
    motion: Motion,
    sensing: Sensing,
    readings: Readings,
    contact: np.ndarray,
) -> None:
    """One tick for every robot, in place: move, then sense (`contact`: one scratch per chunk of robots)."""
    n = poses[1].shape[0]
    for chunk in prange((n + ROBOTS_PER_CHUNK - 1) // ROBOTS_PER_CHUNK):
        scratch = contact[chunk]
        for k in range(chunk * ROBOTS_PER_CHUNK, min(n, (chunk + 1) * ROBOTS_PER_CHUNK)):
            move_robot(k, geometry, poses, drive, status, wheels, motion, scratch)
            sense_robot(k, geometry, poses, sensing, readings)


def _advance_all(
    geometry: Geometry,
    poses: Poses,
    drive: Drive,
    status: Status,
    wheels: np.ndarray,
    motion: Motion,
    sensing: Sensing,
    readings: Readings,
    contact: np.ndarray,
) -> None:
    """One tick for every robot, in place, keeping readings between ticks (the caller counts the done).

    A robot done before the tick stays put, so its readings of the last tick (kept in `readings`) are
    what sensing would give again: only robots still running are sensed.
    """
    done = status[1]
    n = poses[1].shape[0]
    for chunk in prange((n + ROBOTS_PER_CHUNK - 1) // ROBOTS_PER_CHUNK):
        scratch = contact[chunk]
        for k in range(chunk * ROBOTS_PER_CHUNK, min(n, (chunk + 1) * ROBOTS_PER_CHUNK)):
            if not done[k]:
                move_robot(k, geometry, poses, drive, status, wheels, motion, scratch)
                sense_robot(k, geometry, poses, sensing, readings)


# Each body compiled twice: threads for big batches, the calling thread for small ones. One body, so
# both give bit-identical results.
sense_batch = compiled_as(_sense_all, "sense_batch", parallel=True)
sense_serial = compiled_as(_sense_all, "sense_serial", parallel=False)
step_batch = compiled_as(_step_all, "step_batch", parallel=True)
step_serial = compiled_as(_step_all, "step_serial", parallel=False)
advance_batch = compiled_as(_advance_all, "advance_batch", parallel=True)
advance_serial = compiled_as(_advance_all, "advance_serial", parallel=False)
