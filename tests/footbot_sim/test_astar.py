"""A*: the original C++ convention reproduces the shipped lengths; the optimal one never exceeds it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.astar import astar_lengths, astar_m, astar_original_m, astar_path_px
from footbot_sim.environment import Environment, empty_arena, load_environment


@pytest.fixture(scope="module")
def kim_envs(kim209_dir: Path) -> list[Environment]:
    return [load_environment(kim209_dir / f"rand_env_{i}.png") for i in range(1, 210)]


def test_original_astar_reproduces_all_209_lengths(
    kim_envs: list[Environment], kim209_astar: list[float]
) -> None:
    assert len(kim209_astar) == 209
    ours = np.array([astar_original_m(env) for env in kim_envs])
    diff = np.abs(ours - np.array(kim209_astar))
    worst = int(np.argmax(diff))
    assert diff.max() < 1e-3, f"rand_env_{worst + 1}: ours {ours[worst]} vs file {kim209_astar[worst]}"


def test_optimal_never_longer_and_manhattan_sometimes_suboptimal(kim_envs: list[Environment]) -> None:
    lengths = [astar_lengths(env) for env in kim_envs]
    optimal = np.array([d["astar_m"] for d in lengths])
    original = np.array([d["astar_original_m"] for d in lengths])
    assert np.all(optimal <= original + 1e-9)
    # facts §6: the inadmissible heuristic overshoots on 10 of the 209, by up to 12.6 %.
    above = original > optimal + 1e-9
    assert above.sum() == 10
    assert (original / optimal).max() == pytest.approx(1.126, abs=1e-3)


def test_open_arena_lengths_are_the_octile_distance() -> None:
    env = empty_arena(10.0)
    (sr, sc), (gr, gc) = env.astar_start_px, env.astar_goal_px
    dr, dc = abs(gr - sr), abs(gc - sc)
    octile = (math.sqrt(2.0) * min(dr, dc) + abs(dr - dc)) * env.resolution_m
    assert astar_m(env) == pytest.approx(octile)
    assert astar_original_m(env) == pytest.approx(octile)


def test_path_avoids_walls_and_matches_length(kim_envs: list[Environment]) -> None:
    env = kim_envs[4]
    path = astar_path_px(env)
    assert tuple(path[0]) == env.astar_start_px and tuple(path[-1]) == env.astar_goal_px
    assert not env.pixels[path[:, 0], path[:, 1]].any()
    steps = np.abs(np.diff(path, axis=0))
    assert steps.max() == 1 and steps.sum(axis=1).min() >= 1
    length = np.where(steps.sum(axis=1) == 2, math.sqrt(2.0), 1.0).sum() * env.resolution_m
    assert length == pytest.approx(astar_original_m(env))


def test_wall_detour_and_unreachable() -> None:
    pixels = np.zeros((30, 30), dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
    pixels[15, 1:25] = 1  # a wall between the cells, open at columns 25..28
    env = Environment(
        pixels=pixels,
        origin_m=(0.0, 0.0),
        wall_box_px=1,
        start=(0.5, 0.5, 0.0),
        goal=(2.5, 0.5),
        astar_start_px=(5, 5),
        astar_goal_px=(25, 5),
    )
    straight = 2.0
    assert astar_m(env) > straight + 1.0
    pixels[15, 25:29] = 1
    closed = Environment(
        pixels=pixels,
        origin_m=(0.0, 0.0),
        wall_box_px=1,
        start=(0.5, 0.5, 0.0),
        goal=(2.5, 0.5),
        astar_start_px=(5, 5),
        astar_goal_px=(25, 5),
        name="closed",
    )
    with pytest.raises(ValueError, match="closed: goal unreachable"):
        astar_original_m(closed)
