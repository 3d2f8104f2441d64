"""The procedural generator: deterministic per seed, valid, the same family as the original training set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from footbot_sim.astar import astar_m, astar_original_m
from footbot_sim.environment import Environment, load_environment
from footbot_sim.generator import (
    GeneratorParams,
    component_boxes,
    contour_boxes,
    contour_walls,
    corridor_cells,
    generate_environment,
)

N_GENERATED = 300


def _ks(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sample Kolmogorov-Smirnov statistic."""
    a, b = np.sort(a), np.sort(b)
    x = np.concatenate([a, b])
    cdf_a = np.searchsorted(a, x, side="right") / a.size
    cdf_b = np.searchsorted(b, x, side="right") / b.size
    return float(np.max(np.abs(cdf_a - cdf_b)))


def _z(a: np.ndarray, b: np.ndarray) -> float:
    """Difference of means in standard errors."""
    return float((a.mean() - b.mean()) / np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size))


STAT_NAMES = (
    "wall_fraction",
    "astar_original_m",
    "astar_m",
    "free_components",
    "double_wall_2x2",
    "wall_ends",
)


def _stats(env: Environment) -> tuple[float, ...]:
    walls = env.pixels.astype(bool)
    free_components = len(component_boxes(~walls, eight=True))
    inner = walls[3:-3, 3:-3]
    # 2x2 wall blocks: where a room line runs next to a contour wall (2 px thick walls).
    blocks = (inner[:-1, :-1] & inner[1:, :-1] & inner[:-1, 1:] & inner[1:, 1:]).sum()
    padded = np.pad(inner, 1).astype(np.int8)
    neighbours = sum(
        np.roll(np.roll(padded, dr, 0), dc, 1) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)
    )[1:-1, 1:-1]
    ends = (inner & (neighbours == 1)).sum()  # wall ends, mostly cut by doors
    lengths = astar_original_m(env), astar_m(env)
    return walls.mean(), *lengths, float(free_components), float(blocks), float(ends)


@pytest.fixture(scope="module")
def generated() -> list[Environment]:
    return [generate_environment(seed) for seed in range(N_GENERATED)]


def test_same_seed_same_grid_different_seeds_differ() -> None:
    a, b, c = generate_environment(7), generate_environment(7), generate_environment(8)
    assert np.array_equal(a.pixels, b.pixels) and a.meta == b.meta
    assert not np.array_equal(a.pixels, c.pixels)
    assert a.meta["generator"]["seed"] == 7


def test_generated_environment_layout(generated: list[Environment]) -> None:
    for env in generated[:30]:
        assert env.shape == (140, 140) and env.wall_box_px == 2
        assert env.start == pytest.approx((-5.5, -5.5, 0.0)) and env.goal == pytest.approx((4.0, 4.0))
        assert env.astar_start_px == (20, 20) and env.astar_goal_px == (110, 110)
        p = env.pixels
        assert p[:3].all() and p[-3:].all() and p[:, :3].all() and p[:, -3:].all()
        assert not p[10:28, 10:28].any() and not p[95:125, 95:125].any()  # the filled start/goal squares


def test_walk_marks_about_forty_percent_and_connects() -> None:
    params = GeneratorParams()
    rng = np.random.default_rng(3)
    for _ in range(20):
        cells, attempts = corridor_cells(rng, params)
        assert attempts >= 1 and cells[0, 0] and cells[5, 5]
        assert 20 <= cells.sum() <= 21  # stops once more than 40 % of the 49 cells are corridor


def test_contour_walls_close_diagonal_steps() -> None:
    mask = np.zeros((40, 40), dtype=bool)
    mask[5:30, 5:30] = True
    mask[5:15, 5:15] = False  # an L-shaped corridor: one concave corner at (15, 15)
    walls = contour_walls(mask)
    assert walls[15, 5] and walls[5, 15] and walls[29, 29] and not walls[20, 20]
    assert walls[15, 14] and walls[14, 15] and walls[15, 15]  # LINE_4 fills (row of left point, right col)
    assert not walls[14, 14]
    # The outermost corridor pixels, no leak: free space inside is 4-connected-enclosed by walls.
    assert not walls[6:14, 6:14].any()


def test_contour_boxes_outer_and_holes() -> None:
    obstacle = np.ones((40, 40), dtype=bool)
    obstacle[5:35, 5:35] = False  # a corridor ring around an obstacle island
    obstacle[10:20, 12:30] = True
    boxes = contour_boxes(obstacle)
    # boundingRect (x, y, w, h): the island; the outer component (OpenCV >= 3.2 pads the image, so it
    # reaches the edge); the hole border ring around the corridor (one pixel outside it).
    assert sorted(boxes) == sorted([(12, 10, 18, 10), (0, 0, 40, 40), (4, 4, 32, 32)])


def test_size_scales_the_cell_grid() -> None:
    env = generate_environment(1, size_m=10.0)
    assert env.shape == (100, 100)
    assert env.goal == pytest.approx((-5.0 + 7.0, -5.0 + 7.0))
    assert env.astar_goal_px == (70, 70)
    with pytest.raises(ValueError, match="size_m must be a multiple of 2"):
        generate_environment(1, size_m=9.0)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        generate_environment(-1)


def test_statistics_match_the_training_set(generated: list[Environment], training_set_dir: Path) -> None:
    training = [load_environment(path) for path in sorted(training_set_dir.glob("ts_*.png"))]
    assert len(training) == 100
    ours = np.array([_stats(env) for env in generated])
    theirs = np.array([_stats(env) for env in training])
    report = []
    for column, name in enumerate(STAT_NAMES):
        a, b = ours[:, column], theirs[:, column]
        z, ks = _z(a, b), _ks(a, b)
        report.append(
            f"{name}: ours {a.mean():.4f}+-{a.std():.4f} train {b.mean():.4f}+-{b.std():.4f} "
            f"z={z:.2f} KS={ks:.3f}"
        )
        # The 1 % two-sample KS critical value (0.188 for 300 vs 100); train vs kim209 gives 0.139 on A*.
        ks_critical = 1.628 * np.sqrt((a.size + b.size) / (a.size * b.size))
        assert abs(z) < 3.0 and ks < ks_critical, "\n".join(report)
    print("\n".join(report))


def test_generated_environment_round_trips_json_and_png(tmp_path: Path) -> None:
    from footbot_sim.environment import environment_to_dict, save_environment

    env = generate_environment(42)
    back = load_environment(save_environment(env, tmp_path / "g.json"))
    assert environment_to_dict(back) == environment_to_dict(env)
    assert back.meta["generator"]["door_half_px"] == 13
    png = load_environment(save_environment(env, tmp_path / "g.png"))  # the original format
    assert np.array_equal(png.pixels, env.pixels)
    with pytest.raises(ValueError, match="small.png: the original PNG format holds only 140x140"):
        save_environment(generate_environment(1, size_m=10.0), tmp_path / "small.png")
