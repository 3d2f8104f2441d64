"""`PymunkEngine`: the reference physics on pymunk (Chipmunk, the engine under ARGoS dynamics2d).

Same `reset` / `step` API and tick order as `footbot_sim.engine.Engine`, written as a plain per-robot
Python loop over pymunk objects; slow, and used to hold the batched engine to account.

Geometry. One `pymunk.Space` per world used; its walls are static radius-0 boxes
(`pymunk.Poly.create_box_bb`) built from the same `WorldBatch` cells, with runs of solid cells merged
into larger rectangles, plus a frame of boxes around the grid (outside the grid is solid). Robots are
dynamic circles of radius 0.085036758 m and 1.6 kg that collide with walls only (shape filters), so
several robots can share one space without meeting. Proximity rays are `space.segment_query_first`
against the walls, from the body surface.

Drive. We set the body velocity at the start of each tick, (v cos ψ, v sin ψ) and ω from the wheel speeds
(same clamp and NaN rule as the batched engine), then advance the space in `substeps` Chipmunk steps of
dt/substeps. The velocity is not re-imposed between substeps: in free space it stays constant (no gravity,
no damping), so the position moves with the velocity held over the tick and the heading by ω·dt, exactly
the batched engine's update. The body has infinite moment, so contacts never change the heading (the
wheels own the rotation, like the dynamics2d gear joint).

Contact. Chipmunk's solver handles it: walls and robot have zero elasticity and zero friction, so an
impact removes the normal velocity and keeps the tangential one (the robot stops at a wall, or slides
along it); the overlap left by the substep that hit is removed by Chipmunk's positional bias, tuned to
correct `BIAS_PER_SUBSTEP` of the overlap per substep with no slop. So a robot driving into a wall sits at
most one substep's advance inside it (1.7 mm at full speed with 20 substeps) right after the impact, and
within ~1e-8 m a tick later (the batched engine: never inside). The crash flag is set whenever Chipmunk
reports a robot-wall contact (pre-solve callback) during the tick.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk

from footbot_sim.constants import BODY_RADIUS_M, DT_S, WHEEL_BASE_M
from footbot_sim.engine import (
    EpisodeParams,
    Observation,
    RobotState,
    check_wheels,
    new_state,
)
from footbot_sim.sensors import SensorConfig, goal_range_bearing
from footbot_sim.world import WorldBatch

ROBOT_MASS_KG = 1.6
WALL_CATEGORY = 0b01
ROBOT_CATEGORY = 0b10
ROBOT_COLLISION_TYPE = 1
WALL_COLLISION_TYPE = 2
BIAS_PER_SUBSTEP = 0.8  # fraction of an overlap Chipmunk removes per substep
FRAME_CELLS = 20  # thickness of the solid frame around the grid
WALL_QUERY = pymunk.ShapeFilter(mask=WALL_CATEGORY)


def merged_boxes(solid: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Cover the solid cells with rectangles (i0, j0, i1, j1) (half-open), merging runs row by row."""
    rows, cols = solid.shape
    open_runs: dict[tuple[int, int], int] = {}  # (j0, j1) -> first row of a rectangle still growing
    boxes: list[tuple[int, int, int, int]] = []
    for i in range(rows + 1):
        runs: set[tuple[int, int]] = set()
        if i < rows:
            row = solid[i]
            j = 0
            while j < cols:
                if row[j]:
                    start = j
                    while j < cols and row[j]:
                        j += 1
                    runs.add((start, j))
                else:
                    j += 1
        for run in list(open_runs):
            if run not in runs:
                boxes.append((open_runs.pop(run), run[0], i, run[1]))
        for run in runs:
            open_runs.setdefault(run, i)
    return boxes


def wheel_twist(wheels: np.ndarray, clamp: float) -> tuple[np.ndarray, np.ndarray]:
    """(v m/s, ω rad/s) from (left, right) cm/s: non-finite -> 0, each wheel clamped to ±clamp."""
    safe = np.where(np.isfinite(wheels), wheels, 0.0)
    safe = np.minimum(np.maximum(safe, -clamp), clamp)
    return (safe[:, 0] + safe[:, 1]) / 2.0 / 100.0, (safe[:, 1] - safe[:, 0]) / (100.0 * WHEEL_BASE_M)


def _wrap(angle: float) -> float:
    return angle - 2 * math.pi * math.floor((angle + math.pi) / (2 * math.pi))


class PymunkEngine:
    """Reference engine: pymunk spaces, one Python-level body and 12/24 segment queries per robot."""

    def __init__(
        self,
        worlds: WorldBatch,
        sensors: SensorConfig,
        params: EpisodeParams | None = None,
        substeps: int = 20,
    ) -> None:
        if substeps < 1:
            raise ValueError(f"PymunkEngine: substeps must be >= 1, got {substeps}")
        self.worlds = worlds
        self.sensors = sensors
        self.params = params if params is not None else EpisodeParams()
        self.substeps = int(substeps)
        self._spaces: dict[int, pymunk.Space] = {}
        self._bodies: list[pymunk.Body] = []
        self._touched: np.ndarray = np.zeros(0, dtype=bool)
        self._robot_of_shape: dict[int, int] = {}

    # -- geometry -------------------------------------------------------------------------------------

    def space(self, world: int) -> pymunk.Space:
        """The (cached) space holding the walls of one world."""
        if world not in self._spaces:
            self._spaces[world] = self._build_space(world)
        return self._spaces[world]

    def _build_space(self, world: int) -> pymunk.Space:
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        dt_sub = DT_S / self.substeps
        space.collision_slop = 0.0
        # Chipmunk corrects 1 − bias^dt of an overlap per step.
        space.collision_bias = (1.0 - BIAS_PER_SUBSTEP) ** (1.0 / dt_sub)
        rows, cols = (int(v) for v in self.worlds.shape[world])
        cell = self.worlds.cell_m
        left_x, low_y = (float(v) for v in self.worlds.lower_left[world])
        rects = merged_boxes(self.worlds.solid[world, :rows, :cols] != 0)
        f = FRAME_CELLS
        rects += [
            (-f, -f, 0, cols + f),
            (rows, -f, rows + f, cols + f),
            (0, -f, rows, 0),
            (0, cols, rows, cols + f),
        ]
        for i0, j0, i1, j1 in rects:
            bb = pymunk.BB(left_x + i0 * cell, low_y + j0 * cell, left_x + i1 * cell, low_y + j1 * cell)
            box = pymunk.Poly.create_box_bb(space.static_body, bb, radius=0.0)
            box.friction = 0.0
            box.elasticity = 0.0
            box.collision_type = WALL_COLLISION_TYPE
            box.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY)
            space.add(box)
        space.on_collision(ROBOT_COLLISION_TYPE, WALL_COLLISION_TYPE, pre_solve=self._on_contact)
        return space

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        for shape in arbiter.shapes:
            robot = self._robot_of_shape.get(id(shape))
            if robot is not None:
                self._touched[robot] = True

    # -- API ------------------------------------------------------------------------------------------

    def reset(self, world_index: Any, start: Any = None) -> tuple[RobotState, Observation]:
        for body in self._bodies:
            if body.space is not None:
                body.space.remove(body, *body.shapes)
        state = new_state(self.worlds, world_index, start)
        self._bodies = []
        self._robot_of_shape = {}
        self._touched = np.zeros(state.n, dtype=bool)
        for k in range(state.n):
            body = pymunk.Body(ROBOT_MASS_KG, math.inf)
            body.position = (float(state.x[k]), float(state.y[k]))
            body.angle = float(state.yaw[k])
            shape = pymunk.Circle(body, BODY_RADIUS_M)
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.collision_type = ROBOT_COLLISION_TYPE
            shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=WALL_CATEGORY)
            self.space(int(state.world[k])).add(body, shape)
            self._bodies.append(body)
            self._robot_of_shape[id(shape)] = k
        return state, self.observe(state)

    def step(self, state: RobotState, wheel_cm_s: Any) -> tuple[RobotState, Observation]:
        if state.n != len(self._bodies):
            raise ValueError(f"PymunkEngine.step: state has {state.n} robots, the engine {len(self._bodies)}")
        wheels = check_wheels(wheel_cm_s, state.n)
        nxt = state.copy()
        speed, omega = wheel_twist(wheels, self.params.wheel_clamp)
        active = np.flatnonzero(~nxt.done)
        for k in active:
            body = self._bodies[k]
            yaw = float(nxt.yaw[k])
            body.angle = yaw
            body.velocity = (float(speed[k]) * math.cos(yaw), float(speed[k]) * math.sin(yaw))
            body.angular_velocity = float(omega[k])
        self._touched[:] = False
        worlds_used = sorted({int(nxt.world[k]) for k in active})
        for world in worlds_used:
            space = self._spaces[world]
            for _ in range(self.substeps):
                space.step(DT_S / self.substeps)
        radius2 = float(self.params.success_radius_m)
        for k in active:
            body = self._bodies[k]
            px, py = float(body.position.x), float(body.position.y)
            nxt.path_length[k] += math.hypot(px - nxt.x[k], py - nxt.y[k])
            nxt.x[k], nxt.y[k], nxt.yaw[k] = px, py, _wrap(float(body.angle))
            nxt.collided[k] |= bool(self._touched[k])
            nxt.steps[k] += 1
            goal = self.worlds.goal[int(nxt.world[k])]
            if math.hypot(goal[0] - px, goal[1] - py) < radius2:
                nxt.success[k] = nxt.done[k] = True
            elif nxt.steps[k] >= self.params.time_limit_ticks:
                nxt.done[k] = True
            if nxt.done[k]:
                # A finished robot is frozen: take it out of the physics.
                body.space.remove(body, *body.shapes)
        return nxt, self.observe(nxt)

    def observe(self, state: RobotState) -> Observation:
        """Proximity by segment queries against the walls, range and bearing by the shared formula."""
        n_rays = self.sensors.n_rays
        proximity = np.zeros((state.n, n_rays), dtype=np.float64)
        angles = self.sensors.ray_angles
        origin_r = float(self.sensors.ray_origin_radius_m)
        length = float(self.sensors.ray_length_m)
        for k in range(state.n):
            space = self.space(int(state.world[k]))
            x, y, yaw = float(state.x[k]), float(state.y[k]), float(state.yaw[k])
            for r, angle in enumerate(angles):
                dx, dy = math.cos(yaw + angle), math.sin(yaw + angle)
                ox, oy = x + origin_r * dx, y + origin_r * dy
                hit = space.segment_query_first(
                    (ox, oy), (ox + length * dx, oy + length * dy), 0.0, WALL_QUERY
                )
                if hit is not None:
                    proximity[k, r] = hit.alpha * length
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
