"""`render_mode="rgb_array"` of the neatnav environments: top-down frames drawn with numpy (no matplotlib).

A frame is uint8 [FRAME_PX, FRAME_PX, 3], world X to the right and Y up: the maze's walls (the real
solid geometry, `footbot_sim.render.wall_raster`), the goal with its success radius, the path driven
so far and the robot's body disc with a heading tick. Frames of a maze share one cached background, so a
frame costs a copy and a few small masks (`gymnasium.wrappers.RecordVideo` records them at 10 fps, one
frame per 0.1 s tick).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

FRAME_PX = 480  # a multiple of 16: video encoders take it unscaled
BACKGROUND = (255, 255, 255)
WALL = (58, 58, 58)
GOAL = (44, 160, 44)
TRAIL = (127, 178, 221)
ROBOT = (31, 119, 180)
HEADING = (255, 255, 255)


class FrameRenderer:
    """Frames of one environment's robot in the mazes of `environments` (footbot_sim Environments)."""

    def __init__(
        self, environments: tuple[Any, ...] | list[Any], success_radius_m: float, size: int = FRAME_PX
    ):
        self.environments = list(environments)
        self.success_radius_m = float(success_radius_m)
        self.size = int(size)
        self._backgrounds: dict[int, tuple[np.ndarray, tuple[float, float, float]]] = {}
        self.trail = np.zeros((self.size, self.size), dtype=bool)

    def _background(self, world: int) -> tuple[np.ndarray, tuple[float, float, float]]:
        """(walls and goal on white, (x0, y1, metres per pixel)) of maze `world`, cached."""
        if world not in self._backgrounds:
            from footbot_sim.render import wall_raster

            env = self.environments[world]
            canvas, (x0, x1, y0, y1) = wall_raster(env)
            span = max(x1 - x0, y1 - y0)
            per_px = span / self.size
            centres = (np.arange(self.size) + 0.5) * per_px
            xs, ys = x0 + centres, y1 - centres  # column -> x, row -> y (top row = largest y)
            i = np.floor((xs - x0) / (x1 - x0) * canvas.shape[0]).astype(np.int64)
            j = np.floor((ys - y0) / (y1 - y0) * canvas.shape[1]).astype(np.int64)
            inside_i, inside_j = (i >= 0) & (i < canvas.shape[0]), (j >= 0) & (j < canvas.shape[1])
            walls = np.zeros((self.size, self.size), dtype=bool)
            rows, cols = np.nonzero(inside_j[:, None] & inside_i[None, :])
            walls[rows, cols] = canvas[i[cols], j[rows]]
            image = np.empty((self.size, self.size, 3), dtype=np.uint8)
            image[:] = BACKGROUND
            image[walls] = WALL
            frame = (x0, y1, per_px)
            gx, gy = env.goal
            self._paint(image, self._disc(frame, gx, gy, self.success_radius_m, ring=True), GOAL)
            self._paint(image, self._disc(frame, gx, gy, 0.12), GOAL)
            self._backgrounds[world] = (image, frame)
        return self._backgrounds[world]

    def _disc(
        self, frame: tuple[float, float, float], x: float, y: float, radius_m: float, ring: bool = False
    ) -> tuple[slice, slice, np.ndarray]:
        """(rows, cols, mask) of a disc (or a 2-pixel ring) of `radius_m` around world (x, y)."""
        x0, y1, per_px = frame
        col, row, r = (x - x0) / per_px, (y1 - y) / per_px, max(radius_m / per_px, 1.0)
        rows = slice(max(0, int(row - r - 2)), min(self.size, int(row + r + 3)))
        cols = slice(max(0, int(col - r - 2)), min(self.size, int(col + r + 3)))
        rr = np.arange(rows.start, rows.stop)[:, None] + 0.5 - row
        cc = np.arange(cols.start, cols.stop)[None, :] + 0.5 - col
        distance = np.hypot(rr, cc)
        mask = (np.abs(distance - r) <= 1.0) if ring else (distance <= r)
        return rows, cols, mask

    @staticmethod
    def _paint(
        image: np.ndarray, disc: tuple[slice, slice, np.ndarray], colour: tuple[int, int, int]
    ) -> None:
        rows, cols, mask = disc
        image[rows, cols][mask] = colour

    def reset(self) -> None:
        """A new episode: forget the path driven."""
        self.trail[:] = False

    def add(self, world: int, x: float, y: float) -> None:
        """The robot's centre after a tick: extend the path drawn."""
        _, (x0, y1, per_px) = self._background(world)
        col, row = int((x - x0) / per_px), int((y1 - y) / per_px)
        if 0 <= row < self.size and 0 <= col < self.size:
            self.trail[row, col] = True

    def frame(self, world: int, x: float, y: float, yaw: float) -> np.ndarray:
        """The frame of the robot at (x, y, yaw) in maze `world` (with the path added so far)."""
        from footbot_sim.constants import BODY_RADIUS_M

        background, frame = self._background(world)
        image = background.copy()
        image[self.trail] = TRAIL
        self._paint(image, self._disc(frame, x, y, BODY_RADIUS_M), ROBOT)
        tip = 0.7 * BODY_RADIUS_M
        self._paint(
            image, self._disc(frame, x + tip * math.cos(yaw), y + tip * math.sin(yaw), 0.025), HEADING
        )
        return image
