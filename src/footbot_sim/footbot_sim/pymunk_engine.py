"""`PymunkEngine`: the reference physics, a replica of ARGoS dynamics2d on pymunk (Chipmunk).

Same `reset` / `step` API and tick order as `footbot_sim.engine.Engine`, written as a plain per-robot
Python loop over pymunk objects; slow, and used to hold the batched engine's closed form to account.

The Foot-bot, configured as argos-dynamics-facts §2-§3 say:
- a kinematic control body that gets, once per tick, the target velocity V* = ½(v_l + v_r) along the
  robot's heading at the start of the tick and ω* = (v_r − v_l)/0.14f (v = wheel cm/s × 0.01f; both wheels
  at 0 mean rest); each wheel is clamped and NaN read as 0 as in the batched engine;
- a base body of 1.6f kg tied to it by a pivot joint (anchors at both centres, max bias 0, max force 15 N)
  and a gear joint (max bias 0, max torque 150 N·m), so the joints only match velocities;
- a gripper body of 0.08 kg at the base's centre, pinned to it by a pivot joint and a gear joint (max bias 0,
  max torque 150); its 0.01 m disc on the front rim is a sensor shape that never collides. Both bodies
  have Chipmunk's moment of a disc of radius 2R (the diameter passed as the radius in ARGoS);
- 10 Chipmunk steps of 0.01 s per tick, 10 solver iterations, no gravity, no damping, slop 0.1 m;
- friction 0.7 on the robot's disc and 0.1 on the walls (Chipmunk multiplies them: 0.07), elasticity 0.

Walls. One `pymunk.Space` per world used. For contact the walls are the boundary of the `WorldBatch`'s
solid cells (the union of the wall squares, outside the grid solid) as static segments, collinear edges
merged into one segment per straight face: a flat wall has no seams whose box corners would tilt the
contact normal, as in the original's one box per Hough line, and the segments' end caps are set so that
a convex corner is met once and only by a disc beyond both its faces (`boundary_segments`); this is the
batched engine's contact geometry. Robots collide with walls only (shape filters), so several robots
share one space without meeting. For proximity rays the walls are the
individual 0.2 m squares (one static box per wall pixel, in a separate query space). pymunk reports a
hit at distance 0 for a ray that starts inside a box, unlike Chipmunk 6, so the rays apply ARGoS's rule
themselves: boxes that contain the ray's start are skipped, and the nearest remaining entry is read.

The crash flag is set whenever Chipmunk reports a robot-wall contact (pre-solve callback) during the tick.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk

from footbot_sim.constants import (
    ARGOS_BODY_MASS_KG,
    ARGOS_CM_TO_M,
    ARGOS_GRIPPER_MASS_KG,
    ARGOS_HALF,
    ARGOS_MAX_FORCE_N,
    ARGOS_MAX_TORQUE_NM,
    ARGOS_SUBSTEP_S,
    ARGOS_SUBSTEPS,
    ARGOS_WHEEL_BASE_M,
    BODY_RADIUS_M,
    COLLISION_SLOP_M,
    ROBOT_FRICTION,
    WALL_FRICTION,
)
from footbot_sim.engine import EpisodeParams, Observation, RobotState, check_wheels, new_state, wrap_angles
from footbot_sim.sensors import SensorConfig, goal_range_bearing
from footbot_sim.world import WorldBatch

SOLVER_ITERATIONS = 10
GRIPPER_RADIUS_M = 0.01
WALL_CATEGORY = 0b01
ROBOT_CATEGORY = 0b10
ROBOT_COLLISION_TYPE = 1
WALL_COLLISION_TYPE = 2
FRAME_CELLS = 20  # thickness of the solid frame of ray boxes around the grid
WALL_QUERY = pymunk.ShapeFilter(mask=WALL_CATEGORY)

Point = tuple[float, float]
Segment = tuple[Point, Point, Point, Point]  # a, b, and the neighbour points before a and after b


def boundary_segments(solid: np.ndarray, lower_left: tuple[float, float], cell: float) -> list[Segment]:
    """The boundary of the solid cells (outside the grid solid) as segments, one per straight run of faces.

    Each segment comes with its neighbour points for Chipmunk's end-cap test (`Segment.set_neighbors`), so
    that a disc meets a convex corner of the union exactly once, as the batched engine does: the vertical
    face of the corner takes the corner contact (its neighbour is the far end of the horizontal face), and
    the horizontal face rejects every end-cap contact there (its neighbour is its own extension). Without
    it, the face around a corner would push a robot that only overlaps the first face (its centre still
    abreast of it) with a slanted normal. Other ends keep no test (at a concave vertex a disc whose centre
    lies outside the walls never meets an end cap).
    """
    rows, cols = solid.shape
    padded = np.ones((rows + 2, cols + 2), dtype=bool)  # the solid ring stands for "outside"
    padded[1:-1, 1:-1] = solid != 0
    ends: list[tuple[tuple[float, float], tuple[float, float], tuple[int, int], tuple[int, int]]] = []
    # Faces at x = left + i·cell between cells i − 1 and i (padded rows i and i + 1), solid on side sx.
    for i in range(rows + 1):
        x = lower_left[0] + i * cell
        for faces, sx in (
            (padded[i, 1:-1] & ~padded[i + 1, 1:-1], -1),
            (padded[i + 1, 1:-1] & ~padded[i, 1:-1], 1),
        ):
            for lo, hi in _runs(faces):
                # The solid cell at each end, as the quadrant it occupies around that end point.
                ends.append(
                    ((x, lower_left[1] + lo * cell), (x, lower_left[1] + hi * cell), (sx, 1), (sx, -1))
                )
    for j in range(cols + 1):
        y = lower_left[1] + j * cell
        for faces, sy in (
            (padded[1:-1, j] & ~padded[1:-1, j + 1], -1),
            (padded[1:-1, j + 1] & ~padded[1:-1, j], 1),
        ):
            for lo, hi in _runs(faces):
                ends.append(
                    ((lower_left[0] + lo * cell, y), (lower_left[0] + hi * cell, y), (1, sy), (-1, sy))
                )
    # A corner of one solid cell joins the two segment ends that share the point and the quadrant.
    corner: dict[tuple[float, float, int, int], list[tuple[int, int]]] = {}
    for index, (a, b, qa, qb) in enumerate(ends):
        corner.setdefault((*a, *qa), []).append((index, 1))
        corner.setdefault((*b, *qb), []).append((index, 0))
    segments: list[Segment] = []
    for a, b, qa, qb in ends:
        vertical = a[0] == b[0]
        points: list[Point] = []
        for end, other, key in ((a, b, (*a, *qa)), (b, a, (*b, *qb))):
            partners = [ends[k][far] for k, far in corner[key] if ends[k][0:2] != (a, b)]
            if not partners:
                points.append(end)  # no end-cap test
            elif vertical:
                points.append(partners[0])
            else:
                points.append((2 * end[0] - other[0], 2 * end[1] - other[1]))  # straight on: no end cap
        segments.append((a, b, points[0], points[1]))
    return segments


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges [a, b) of the True runs."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def drive_target(left: float, right: float, heading: float) -> tuple[float, float, float]:
    """The control body's (vx, vy, ω) for wheel speeds in cm/s (already clamped and finite)."""
    if left == 0.0 and right == 0.0:
        return 0.0, 0.0, 0.0
    v_left = left * ARGOS_CM_TO_M
    v_right = right * ARGOS_CM_TO_M
    speed = (v_left + v_right) * ARGOS_HALF
    return speed * math.cos(heading), speed * math.sin(heading), (v_right - v_left) / ARGOS_WHEEL_BASE_M


class ArgosRobot:
    """The bodies, shapes and joints of one Foot-bot at rest at (x, y, yaw); `parts` go into a space."""

    def __init__(self, x: float, y: float, yaw: float) -> None:
        moment = pymunk.moment_for_circle(ARGOS_BODY_MASS_KG, 0.0, 2.0 * BODY_RADIUS_M)
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.base = pymunk.Body(ARGOS_BODY_MASS_KG, moment)
        self.gripper = pymunk.Body(ARGOS_GRIPPER_MASS_KG, moment)
        for body in (self.control, self.base, self.gripper):
            body.position = (x, y)
            body.angle = yaw
        self.shape = pymunk.Circle(self.base, BODY_RADIUS_M)
        self.shape.friction = ROBOT_FRICTION
        self.shape.elasticity = 0.0
        self.shape.collision_type = ROBOT_COLLISION_TYPE
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=WALL_CATEGORY)
        grip = pymunk.Circle(self.gripper, GRIPPER_RADIUS_M, (BODY_RADIUS_M, 0.0))
        grip.sensor = True
        grip.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=0)
        drive = pymunk.PivotJoint(self.control, self.base, (0.0, 0.0), (0.0, 0.0))
        drive.max_bias, drive.max_force = 0.0, ARGOS_MAX_FORCE_N
        steer = pymunk.GearJoint(self.control, self.base, 0.0, 1.0)
        steer.max_bias, steer.max_force = 0.0, ARGOS_MAX_TORQUE_NM
        pin = pymunk.PivotJoint(self.base, self.gripper, (0.0, 0.0), (0.0, 0.0))
        turret = pymunk.GearJoint(self.base, self.gripper, 0.0, 1.0)
        turret.max_bias, turret.max_force = 0.0, ARGOS_MAX_TORQUE_NM
        self.parts: tuple[Any, ...] = (
            self.control,
            self.base,
            self.gripper,
            self.shape,
            grip,
            drive,
            steer,
            pin,
            turret,
        )


class PymunkEngine:
    """Reference engine: the ARGoS replica on pymunk, one Python-level robot and 12/24 ray queries each."""

    def __init__(
        self, worlds: WorldBatch, sensors: SensorConfig, params: EpisodeParams | None = None
    ) -> None:
        self.worlds = worlds
        self.sensors = sensors
        self.params = params if params is not None else EpisodeParams()
        if self.params.physics != "argos":
            raise ValueError(f"PymunkEngine: only physics 'argos' is replicated, got {self.params.physics!r}")
        self._spaces: dict[int, pymunk.Space] = {}
        self._ray_spaces: dict[int, tuple[pymunk.Space, dict[int, tuple[float, float, float, float]]]] = {}
        self._robots: list[ArgosRobot] = []
        self._touched: np.ndarray = np.zeros(0, dtype=bool)
        self._robot_of_shape: dict[int, int] = {}

    # -- geometry -------------------------------------------------------------------------------------

    def space(self, world: int) -> pymunk.Space:
        """The (cached) space holding the contact walls of one world, which its robots share."""
        if world not in self._spaces:
            self._spaces[world] = self.new_space(world)
        return self._spaces[world]

    def _grid(self, world: int) -> tuple[np.ndarray, float, float, float]:
        rows, cols = (int(v) for v in self.worlds.shape[world])
        left_x, low_y = (float(v) for v in self.worlds.lower_left[world])
        return self.worlds.solid[world, :rows, :cols] != 0, left_x, low_y, self.worlds.cell_m

    def new_space(self, world: int) -> pymunk.Space:
        """A new space with the contact walls of one world and the ARGoS solver settings."""
        space = pymunk.Space()
        space.iterations = SOLVER_ITERATIONS
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.collision_slop = COLLISION_SLOP_M
        solid, left_x, low_y, cell = self._grid(world)
        for a, b, prev, after in boundary_segments(solid, (left_x, low_y), cell):
            wall = pymunk.Segment(space.static_body, a, b, 0.0)
            wall.set_neighbors(prev, after)
            wall.friction = WALL_FRICTION
            wall.elasticity = 0.0
            wall.collision_type = WALL_COLLISION_TYPE
            wall.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY)
            space.add(wall)
        space.on_collision(ROBOT_COLLISION_TYPE, WALL_COLLISION_TYPE, pre_solve=self._on_contact)
        return space

    def ray_space(self, world: int) -> tuple[pymunk.Space, dict[int, tuple[float, float, float, float]]]:
        """A query-only space of the world's wall squares, and each box's (x0, y0, x1, y1) by shape id."""
        if world not in self._ray_spaces:
            space = pymunk.Space()
            bounds: dict[int, tuple[float, float, float, float]] = {}
            solid, left_x, low_y, cell = self._grid(world)
            rows, cols = solid.shape
            size = int(self.worlds.box_cells[world])
            cells = [
                (i, j, i + size, j + size) for i, j in np.argwhere(self.worlds.boxes[world] != 0).tolist()
            ]
            f = FRAME_CELLS
            cells += [
                (-f, -f, 0, cols + f),
                (rows, -f, rows + f, cols + f),
                (0, -f, rows, 0),
                (0, cols, rows, cols + f),
            ]
            for i0, j0, i1, j1 in cells:
                box = (left_x + i0 * cell, low_y + j0 * cell, left_x + i1 * cell, low_y + j1 * cell)
                shape = pymunk.Poly.create_box_bb(space.static_body, pymunk.BB(*box), radius=0.0)
                shape.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY)
                space.add(shape)
                bounds[id(shape)] = box
            self._ray_spaces[world] = (space, bounds)
        return self._ray_spaces[world]

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        for shape in arbiter.shapes:
            robot = self._robot_of_shape.get(id(shape))
            if robot is not None:
                self._touched[robot] = True

    # -- API ------------------------------------------------------------------------------------------

    def reset(self, world_index: Any, start: Any = None) -> tuple[RobotState, Observation]:
        """Fresh robots (as `engine.reset`), each added to its world's pymunk space; the old ones removed."""
        for robot in self._robots:
            if robot.base.space is not None:
                robot.base.space.remove(*robot.parts)
        state = new_state(self.worlds, world_index, start)
        self._robots = []
        self._robot_of_shape = {}
        self._touched = np.zeros(state.n, dtype=bool)
        for k in range(state.n):
            robot = ArgosRobot(float(state.x[k]), float(state.y[k]), float(state.yaw[k]))
            self.space(int(state.world[k])).add(*robot.parts)
            self._robots.append(robot)
            self._robot_of_shape[id(robot.shape)] = k
        return state, self.observe(state)

    def step(self, state: RobotState, wheel_cm_s: Any) -> tuple[RobotState, Observation]:
        """One tick with pymunk (10 substeps of the ARGoS drive), as `engine.step`; returns a new state."""
        if state.n != len(self._robots):
            raise ValueError(f"PymunkEngine.step: state has {state.n} robots, the engine {len(self._robots)}")
        wheels = check_wheels(wheel_cm_s, state.n)
        wheels = np.where(np.isfinite(wheels), wheels, 0.0)
        clamp = self.params.wheel_clamp
        wheels = np.minimum(np.maximum(wheels, -clamp), clamp)
        nxt = state.copy()
        active = np.flatnonzero(~nxt.done)
        robots = [self._robots[k] for k in active.tolist()]
        for robot, (left, right) in zip(robots, wheels[active].tolist(), strict=True):
            vx, vy, omega = drive_target(left, right, robot.base.angle)
            robot.control.velocity = (vx, vy)
            robot.control.angular_velocity = omega
        self._touched[:] = False
        for world in sorted(set(nxt.world[active].tolist())):
            space = self._spaces[world]
            for _ in range(ARGOS_SUBSTEPS):
                space.step(ARGOS_SUBSTEP_S)
        after = np.array(
            [(*r.base.position, r.base.angle, *r.base.velocity, r.base.angular_velocity) for r in robots]
        ).reshape(-1, 6)
        nxt.path_length[active] += np.hypot(after[:, 0] - nxt.x[active], after[:, 1] - nxt.y[active])
        nxt.x[active], nxt.y[active] = after[:, 0], after[:, 1]
        nxt.yaw[active] = wrap_angles(after[:, 2])
        nxt.vx[active], nxt.vy[active], nxt.omega[active] = after[:, 3], after[:, 4], after[:, 5]
        nxt.collided[active] |= self._touched[active]
        nxt.steps[active] += 1
        goal = self.worlds.goal[nxt.world[active]]
        arrived = np.hypot(goal[:, 0] - after[:, 0], goal[:, 1] - after[:, 1]) < float(
            self.params.success_radius_m
        )
        nxt.success[active] = arrived
        nxt.done[active] = arrived | (nxt.steps[active] >= self.params.time_limit_ticks)
        for k in active[nxt.done[active]].tolist():
            # A finished robot is frozen: take it out of the physics.
            self._robots[k].base.space.remove(*self._robots[k].parts)
        return nxt, self.observe(nxt)

    def observe(self, state: RobotState) -> Observation:
        """Proximity by box-by-box segment queries, range and bearing by the shared formula."""
        n_rays = self.sensors.n_rays
        proximity = np.zeros((state.n, n_rays), dtype=np.float64)
        origin_r = float(self.sensors.ray_origin_radius_m)
        length = float(self.sensors.ray_length_m)
        for k in range(state.n):
            space, bounds = self.ray_space(int(state.world[k]))
            x, y, yaw = float(state.x[k]), float(state.y[k]), float(state.yaw[k])
            # No box within the rays' reach: every ray reads 0 (one query instead of 12).
            if n_rays == 0 or space.point_query_nearest((x, y), origin_r + length, WALL_QUERY) is None:
                continue
            for r, angle in enumerate(self.sensors.ray_angles):
                proximity[k, r] = ray_reading(space, bounds, x, y, yaw + angle, origin_r, length)
        range_cm, bearing = goal_range_bearing(state.x, state.y, state.yaw, self.worlds.goal[state.world])
        return Observation(
            proximity=proximity,
            range_cm=range_cm if self.sensors.range else np.zeros(state.n),
            bearing=bearing if self.sensors.bearing else np.zeros(state.n),
            x=state.x,
            y=state.y,
            yaw=state.yaw,
            collided=state.collided,
            done=state.done,
        )


def ray_reading(
    space: pymunk.Space,
    bounds: dict[int, tuple[float, float, float, float]],
    x: float,
    y: float,
    angle: float,
    origin_r: float,
    length: float,
) -> float:
    """Metres from the ray start (on the body surface) to the nearest box entered from outside; 0 if none."""
    dx, dy = math.cos(angle), math.sin(angle)
    ox, oy = x + origin_r * dx, y + origin_r * dy
    nearest = math.inf
    for hit in space.segment_query((ox, oy), (ox + length * dx, oy + length * dy), 0.0, WALL_QUERY):
        x0, y0, x1, y1 = bounds[id(hit.shape)]
        if x0 < ox < x1 and y0 < oy < y1:
            continue  # Chipmunk 6 ignores a box that contains the start
        nearest = min(nearest, hit.alpha * length)
    return nearest if math.isfinite(nearest) else 0.0
