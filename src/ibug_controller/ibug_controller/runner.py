"""I-Bug 2 on a list of environments, written as the shared experiment files (footbot_sim.experiment_io).

Used by `neatnav ibug` and by the demo and reports (evolution_manager.evaluation.showcase), so every
I-Bug result in the project comes from the same call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

# The wall squares of the original build whose I-Bug 2 runs the paper reports. ibug-facts §9 Q4 leaves
# their side open (0.1, 0.2 or 0.4 m; the NEAT builds, and our kim maps, use 0.2 m) and says to calibrate it
# on the wall-following standoff of the stored trajectories: robot centre to the nearest wall-pixel centre
# peaks at 0.58-0.60 m (§8). Measured on kim mazes 1-40 (I-Bug here, moving ticks): the peak lies at
# 0.48-0.50 m with 0.2 m squares, 0.53-0.55 m with 0.3 m and 0.58-0.60 m with 0.4 m. 0.4 m is also the wall
# of the branch (AB literature_testing_improvements_2) that §9 Q1 infers for those runs.
IBUG_BUILD_WALL_M = 0.4
# The wall squares those builds replace: the kim maps' 0.2 m (2 pixels of 0.1 m).
_NEAT_BUILD_WALL_M = 0.2

Walls = Literal["ibug-build", "file"] | int
"""How `run_ibug` builds the walls: "ibug-build" (the default: the I-Bug build's 0.4 m squares wherever an
environment has the NEAT builds' 0.2 m ones, other environments unchanged), "file" (each environment's own
wall squares), or a wall square side in pixels for every environment."""


def with_walls(envs: Sequence[Any], walls: Walls) -> list[Any]:
    """The environments with the wall squares that `walls` names (see `Walls`)."""
    if walls == "file":
        return list(envs)
    if walls == "ibug-build":
        return [_ibug_build(env) for env in envs]
    if isinstance(walls, bool) or not isinstance(walls, int) or walls < 1:
        raise ValueError(f"walls: 'ibug-build', 'file' or a wall square side >= 1 pixel, got {walls!r}")
    return [dataclasses.replace(env, wall_box_px=walls) for env in envs]


def _ibug_build(env: Any) -> Any:
    if abs(env.wall_box_px * env.resolution_m - _NEAT_BUILD_WALL_M) > 1e-9:
        return env
    return dataclasses.replace(env, wall_box_px=int(round(IBUG_BUILD_WALL_M / env.resolution_m)))


def run_ibug(
    envs: Sequence[Any],
    out_dir: Path | None,
    *,
    success_radius_m: float,
    time_limit_ticks: int,
    label: str = "ibug2",
    walls: Walls = "ibug-build",
    progress: bool = False,
    write_trajectories: bool = True,
    astar_lengths_m: Sequence[float] | None = None,
    render: bool = True,
) -> dict[str, Any]:
    """One I-Bug robot per environment (IBUG_24 sensors) as one batch, its files written into out_dir
    (None: nothing); the summary of `write_experiment_run`.

    `walls`: the wall squares the robots meet (`Walls`; default the I-Bug build's 0.4 m on the kim maps).
    """
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment
    from footbot_sim.experiment_io import write_experiment_run
    from footbot_sim.progress import ProgressBar
    from footbot_sim.sensors import IBUG_24

    from ibug_controller.ibug import IBugPolicy

    params = EpisodeParams(
        success_radius_m=success_radius_m,
        time_limit_ticks=int(time_limit_ticks),
        max_wheel_cm_s=None,  # the I-Bug bridge does not saturate the wheels (ibug-facts §5)
    )
    envs = with_walls(envs, walls)
    bar = ProgressBar(len(envs), label) if progress else None
    run = run_experiment(
        envs,
        IBugPolicy(IBUG_24),
        IBUG_24,
        params,
        label=label,
        progress=bar,
        record_trajectories=write_trajectories or render,
        astar_lengths_m=astar_lengths_m,
    )
    if bar is not None:
        bar.close()
    return write_experiment_run(out_dir, run, write_trajectories=write_trajectories, render=render)
