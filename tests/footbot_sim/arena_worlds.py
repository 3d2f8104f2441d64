"""The walled test arena that the engine, ARGoS-dynamics and pymunk tests share."""

from __future__ import annotations

import numpy as np
from footbot_sim.environment import Environment
from footbot_sim.world import WorldBatch


def arena(extra_walls: tuple = (), goal: tuple[float, float] = (3.0, 3.0)) -> WorldBatch:
    """A walled 8 m square (3 px border, 0.2 m squares), origin (−4, −4): inner faces at ±3.7.

    `extra_walls` are more wall pixels (row, column); the start is the centre, facing +X.
    """
    pixels = np.zeros((81, 81), dtype=np.uint8)
    pixels[:3] = pixels[-3:] = 1
    pixels[:, :3] = pixels[:, -3:] = 1
    for r, c in extra_walls:
        pixels[r, c] = 1
    env = Environment(
        pixels=pixels,
        resolution_m=0.1,
        origin_m=(-4.0, -4.0),
        wall_box_px=2,
        start=(0.0, 0.0, 0.0),
        goal=goal,
        name="arena",
    )
    return WorldBatch.from_environments([env])
