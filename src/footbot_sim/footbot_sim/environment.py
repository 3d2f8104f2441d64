"""Indoor environments: the public face of `Environment`, its file formats and the built-in environments.

The dataclass and its checks live in `footbot_sim.environment_model`, the PNG and JSON formats in
`footbot_sim.environment_io`; both are re-exported here, so `footbot_sim.environment` stays the one
import for callers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from footbot_sim.environment_io import (
    FORMAT_NAME,
    FORMAT_VERSION,
    decode_rle_rows,
    encode_rle_rows,
    environment_from_dict,
    environment_to_dict,
    load_environment,
    load_environments,
    load_json,
    load_png,
    save_environment,
    save_png,
)
from footbot_sim.environment_model import (
    KIM_ASTAR_GOAL_PX,
    KIM_ASTAR_START_PX,
    KIM_GOAL,
    KIM_ORIGIN_M,
    KIM_RESOLUTION_M,
    KIM_SIZE_PX,
    KIM_START,
    KIM_WALL_BOX_PX,
    Environment,
    EnvironmentFormatError,
    dilate_3x3,
    reachable,
    validate_environment,
)

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "KIM_ASTAR_GOAL_PX",
    "KIM_ASTAR_START_PX",
    "KIM_GOAL",
    "KIM_ORIGIN_M",
    "KIM_RESOLUTION_M",
    "KIM_SIZE_PX",
    "KIM_START",
    "KIM_WALL_BOX_PX",
    "Environment",
    "EnvironmentFormatError",
    "decode_rle_rows",
    "dilate_3x3",
    "empty_arena",
    "encode_rle_rows",
    "environment_from_dict",
    "environment_to_dict",
    "generate_environment",
    "load_environment",
    "load_environments",
    "load_json",
    "load_png",
    "reachable",
    "save_environment",
    "save_png",
    "validate_environment",
]


# ----------------------------------------------------------------------------------------------------
# built-in environments


def empty_arena(size_m: float = 10.0) -> Environment:
    """The no-bearing arena (facts §4): square of side size_m, 0.1 m walls centred at ±size/2, no inner walls.

    Start (-2.5, -2.5) yaw 0 and target (4, 4) as in `no_walls_10.argos` (for size 10).
    """
    resolution = 0.1
    n = int(round(size_m / resolution)) + 1  # pixel centres on both walls at ±size/2
    if n < 3 or abs((n - 1) * resolution - size_m) > 1e-9:
        raise EnvironmentFormatError(
            f"empty_arena: size_m must be a positive multiple of 0.1 m, got {size_m!r}"
        )
    pixels = np.zeros((n, n), dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
    half = size_m / 2.0
    start = (-2.5 * size_m / 10.0, -2.5 * size_m / 10.0, 0.0)
    goal = (4.0 * size_m / 10.0, 4.0 * size_m / 10.0)
    env = Environment(
        pixels=pixels,
        resolution_m=resolution,
        origin_m=(-half, -half),
        wall_box_px=1,
        start=start,
        goal=goal,
        name=f"arena_{size_m:g}m",
        meta={"kind": "empty_arena", "size_m": float(size_m)},
        astar_start_px=_nearest_px(start[:2], -half, resolution),
        astar_goal_px=_nearest_px(goal, -half, resolution),
    )
    return validate_environment(env, env.name)


def _nearest_px(xy: Sequence[float], origin: float, resolution: float) -> tuple[int, int]:
    return (int(round((xy[0] - origin) / resolution)), int(round((xy[1] - origin) / resolution)))


def generate_environment(seed: int, size_m: float = 14.0) -> Environment:
    """A procedurally generated environment (see `footbot_sim.generator`)."""
    from footbot_sim.generator import generate_environment as _generate

    return _generate(seed, size_m=size_m)
