"""I-Bug 2 on a list of environments, written as the shared experiment files (footbot_sim.experiment).

Used by `neatnav ibug` and by the demo and reports (evolution_manager.evaluation.showcase), so every
I-Bug result in the project comes from the same call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def with_wall_box(envs: list[Any], wall_box_px: int | None) -> list[Any]:
    """The environments with their wall square side replaced (pixels; None keeps each file's own)."""
    if wall_box_px is None:
        return envs
    if wall_box_px < 1:
        raise ValueError(f"--wall-box-px: must be >= 1, got {wall_box_px}")
    return [dataclasses.replace(env, wall_box_px=wall_box_px) for env in envs]


def run_ibug(
    envs: Sequence[Any],
    out_dir: Path | None,
    *,
    success_radius_m: float,
    time_limit_ticks: int,
    label: str = "ibug2",
    progress: bool = False,
    write_trajectories: bool = True,
    astar_lengths_m: Sequence[float] | None = None,
    render: bool = True,
) -> dict[str, Any]:
    """One I-Bug robot per environment (IBUG_24 sensors) as one batch; the summary of run_experiment."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment
    from footbot_sim.sensors import IBUG_24

    from ibug_controller.ibug import IBugPolicy

    params = EpisodeParams(
        success_radius_m=success_radius_m,
        time_limit_ticks=int(time_limit_ticks),
        max_wheel_cm_s=None,  # the I-Bug bridge does not saturate the wheels (ibug-facts §5)
    )
    return run_experiment(
        list(envs),
        IBugPolicy(IBUG_24),
        IBUG_24,
        params,
        out_dir,
        label=label,
        progress=progress,
        write_trajectories=write_trajectories,
        astar_lengths_m=astar_lengths_m,
        render=render,
    )
