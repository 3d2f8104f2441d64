"""The I-Bug build's walls (ibug-facts §9 Q4): 0.4 m squares on the kim maps, calibrated on the original
runs' wall-following standoff (§8: robot centre to the nearest wall-pixel centre peaks at 0.58-0.60 m)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.environment import load_environment
from ibug_controller.runner import IBUG_BUILD_WALL_M, run_ibug, with_walls


def test_the_ibug_build_thickens_only_the_kim_maps_own_squares(kim209_dir: Path) -> None:
    kim = load_environment(kim209_dir / "rand_env_1.png")
    fine = dataclasses.replace(kim, resolution_m=0.05, wall_box_px=4)  # 0.2 m squares of 0.05 m pixels
    thin = dataclasses.replace(kim, wall_box_px=1)  # 0.1 m squares: not the NEAT builds' walls
    built = with_walls([kim, fine, thin], "ibug-build")
    assert [env.wall_box_px for env in built] == [4, 8, 1]
    assert built[0].wall_box_px * built[0].resolution_m == pytest.approx(IBUG_BUILD_WALL_M)
    assert with_walls([kim], "file")[0] is kim
    assert with_walls([kim], 3)[0].wall_box_px == 3
    for bad in (0, -2, True, "thick"):
        with pytest.raises(ValueError, match="ibug-build"):
            with_walls([kim], bad)  # type: ignore[arg-type]


def _standoff_peak_m(kim209_dir: Path, out: Path, walls: str) -> float:
    """Mode (1 cm bins) of robot centre -> nearest wall-pixel centre, moving ticks of mazes 1-12."""
    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in range(1, 13)]
    run_ibug(envs, out, success_radius_m=1.0, time_limit_ticks=3000, render=False, walls=walls)
    distances = []
    for env in envs:
        rows, cols = np.nonzero(env.pixels)
        walls_xy = np.c_[env.origin_m[0] + rows * env.resolution_m, env.origin_m[1] + cols * env.resolution_m]
        xy = np.loadtxt(out / "trajectories" / f"{env.name}.csv", delimiter=",", skiprows=1)[:, 1:3]
        xy = xy[1:][np.hypot(*np.diff(xy, axis=0).T) > 1e-4]  # moving ticks (not the turns in place)
        gaps = np.hypot(xy[:, None, 0] - walls_xy[None, :, 0], xy[:, None, 1] - walls_xy[None, :, 1])
        distances.append(gaps.min(axis=1))
    counts, edges = np.histogram(np.concatenate(distances), bins=np.arange(0.3, 1.0, 0.01))
    return float(edges[np.argmax(counts)])


def test_ibug_follows_walls_at_the_original_standoff(kim209_dir: Path, tmp_path: Path) -> None:
    assert 0.575 <= _standoff_peak_m(kim209_dir, tmp_path / "ibug", "ibug-build") <= 0.605
    # The kim maps' own 0.2 m squares put the follower some 0.1 m closer to the pixel centres.
    assert _standoff_peak_m(kim209_dir, tmp_path / "file", "file") < 0.52
