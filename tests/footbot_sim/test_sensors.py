"""WorldBatch geometry (exact union of wall squares) and the sensor model of the batched engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M
from footbot_sim.engine import reset
from footbot_sim.environment import Environment, load_environment
from footbot_sim.sensors import EVOLVED_12, IBUG_24, RANGE_ONLY, SensorConfig
from footbot_sim.world import WorldBatch


def box_env(wall_box_px: int = 2, size_px: int = 41, extra_walls: tuple = ()) -> Environment:
    """A walled square (3 px border), origin (−2, −2), plus optional wall pixels."""
    pixels = np.zeros((size_px, size_px), dtype=np.uint8)
    pixels[:3] = pixels[-3:] = 1
    pixels[:, :3] = pixels[:, -3:] = 1
    for r, c in extra_walls:
        pixels[r, c] = 1
    return Environment(
        pixels=pixels,
        resolution_m=0.1,
        origin_m=(-2.0, -2.0),
        wall_box_px=wall_box_px,
        start=(0.0, 0.0, 0.0),
        goal=(1.0, 1.0),
        name=f"box{wall_box_px}",
    )


def in_wall_squares(env: Environment, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Direct definition: inside some wall pixel's square, or outside the pixel grid."""
    half = env.wall_box_px * env.resolution_m / 2
    rows, cols = np.nonzero(env.pixels)
    cx = env.origin_m[0] + rows * env.resolution_m
    cy = env.origin_m[1] + cols * env.resolution_m
    inside = (np.abs(x[:, None] - cx[None]) < half) & (np.abs(y[:, None] - cy[None]) < half)
    return inside.any(axis=1)


@pytest.mark.parametrize("wall_box_px", [1, 2, 3])
def test_cell_grid_is_the_union_of_wall_squares(wall_box_px: int) -> None:
    rng = np.random.default_rng(3)
    pixels = (rng.random((23, 19)) < 0.15).astype(np.uint8)
    env = Environment(
        pixels=pixels,
        resolution_m=0.1,
        origin_m=(1.0, -3.0),
        wall_box_px=wall_box_px,
        start=(0.0, 0.0, 0.0),
        goal=(0.0, 0.0),
        name="random",
    )
    worlds = WorldBatch.from_environments([env])
    half = wall_box_px * 0.05
    # Sample inside the region the squares can reach (the cell grid's extent).
    x = rng.uniform(1.0 - half, 1.0 + 2.2 + half, 4000)
    y = rng.uniform(-3.0 - half, -3.0 + 1.8 + half, 4000)
    # Stay clear of lattice lines, where "inside" is a matter of open/closed boundaries.
    lattice_x = (x - worlds.lower_left[0, 0]) / 0.1
    lattice_y = (y - worlds.lower_left[0, 1]) / 0.1
    clear = (np.abs(lattice_x - np.round(lattice_x)) > 1e-6) & (
        np.abs(lattice_y - np.round(lattice_y)) > 1e-6
    )
    x, y = x[clear], y[clear]
    expected = in_wall_squares(env, x, y)
    got = np.array([worlds.is_solid(0, a, b) for a, b in zip(x, y, strict=True)])
    assert expected.any() and (~expected).any()
    np.testing.assert_array_equal(got, expected)
    assert worlds.solid.shape == (1, 23 + wall_box_px - 1, 19 + wall_box_px - 1)


def test_batch_pads_smaller_grids_with_solid_cells() -> None:
    small = box_env(size_px=21)
    large = box_env(size_px=41)
    worlds = WorldBatch.from_environments([small, large])
    assert worlds.solid.shape == (2, 42, 42)
    assert worlds.solid[0, 22:, :].all() and worlds.solid[0, :, 22:].all()
    assert worlds.names == ["box2", "box2"]
    np.testing.assert_allclose(worlds.lower_left, [[-2.1, -2.1], [-2.1, -2.1]])


def test_bad_environments_raise_value_error_naming_the_field() -> None:
    with pytest.raises(ValueError, match="empty"):
        WorldBatch.from_environments([])
    env = box_env()
    odd = Environment(
        pixels=env.pixels,
        resolution_m=0.05,
        origin_m=env.origin_m,
        wall_box_px=2,
        start=env.start,
        goal=env.goal,
        name="fine",
    )
    with pytest.raises(ValueError, match="resolution_m"):
        WorldBatch.from_environments([env, odd])
    bad_box = Environment(
        pixels=env.pixels,
        resolution_m=0.1,
        origin_m=env.origin_m,
        wall_box_px=0,
        start=env.start,
        goal=env.goal,
        name="zero",
    )
    with pytest.raises(ValueError, match="wall_box_px"):
        WorldBatch.from_environments([bad_box])


def test_presets_match_the_facts() -> None:
    assert EVOLVED_12.n_rays == 12 and EVOLVED_12.ray_length_m == 0.1
    np.testing.assert_allclose(EVOLVED_12.angles_array(), math.pi / 24 + np.arange(12) * math.pi / 6)
    assert IBUG_24.n_rays == 24 and IBUG_24.ray_length_m == 2.0
    np.testing.assert_allclose(IBUG_24.angles_array()[:4], [0, math.pi / 2, math.pi, -math.pi / 2])
    np.testing.assert_allclose(IBUG_24.angles_array()[4:], -0.52 + 0.0525 * np.arange(20))
    assert RANGE_ONLY.n_rays == 0 and RANGE_ONLY.range and not RANGE_ONLY.bearing
    for preset in (EVOLVED_12, IBUG_24):
        assert preset.ray_origin_radius_m == BODY_RADIUS_M
    with pytest.raises(ValueError, match="ray_length_m"):
        SensorConfig(ray_angles=(0.0,), ray_length_m=-1.0)


def test_ray_reads_distance_from_the_body_surface() -> None:
    # Inner faces of the border (0.2 m squares on pixels 0..2 and 38..40) lie at ±1.7.
    worlds = WorldBatch.from_environments([box_env()])
    rays = SensorConfig(ray_angles=(0.0, math.pi / 2, math.pi, 0.3), ray_length_m=2.0)
    start = np.array([[1.2, 0.0, 0.0], [1.2, 0.0, math.pi / 2], [0.0, 0.0, 0.0]])
    _, obs = reset(worlds, rays, np.zeros(3, dtype=np.int32), start)
    r = BODY_RADIUS_M
    np.testing.assert_allclose(obs.proximity[0, :3], [0.5 - r, 1.7 - r, 0.0], atol=1e-12)  # 2.9 − r > 2 m
    np.testing.assert_allclose(obs.proximity[1, :3], [1.7 - r, 0.0, 1.7 - r], atol=1e-12)
    # A slanted ray reaches the +X face further along: (1.7 − x₀) / cos(0.3) from the ray start x₀.
    x0 = r * math.cos(0.3)
    assert obs.proximity[2, 3] == pytest.approx((1.7 - x0) / math.cos(0.3), abs=1e-12)


def test_nothing_within_range_reads_zero() -> None:
    worlds = WorldBatch.from_environments([box_env()])
    _, obs = reset(worlds, EVOLVED_12, np.zeros(1, dtype=np.int32), np.array([[0.0, 0.0, 0.4]]))
    np.testing.assert_array_equal(obs.proximity, np.zeros((1, 12)))
    # 5 cm from the face, ray 0 (π/24 off forward) sees it at 0.05/cos(π/24) from the surface.
    x = 1.7 - BODY_RADIUS_M - 0.05  # surface 5 cm from the +X face
    _, obs = reset(worlds, EVOLVED_12, np.zeros(1, dtype=np.int32), np.array([[x, 0.0, 0.0]]))
    ray0_start = x + BODY_RADIUS_M * math.cos(math.pi / 24)
    assert obs.proximity[0, 0] == pytest.approx((1.7 - ray0_start) / math.cos(math.pi / 24), abs=1e-12)
    assert obs.proximity[0, 3] == 0.0  # π/24 + π/2 points at +Y, 1.7 m away


def test_outside_the_grid_is_solid() -> None:
    # wall_box_px = 1 grid with no walls: the grid edge itself must stop the rays.
    env = Environment(
        pixels=np.zeros((20, 20), dtype=np.uint8),
        resolution_m=0.1,
        origin_m=(0.0, 0.0),
        wall_box_px=1,
        start=(1.0, 1.0, 0.0),
        goal=(1.5, 1.5),
        name="open",
    )
    worlds = WorldBatch.from_environments([env])
    ray = SensorConfig(ray_angles=(0.0, math.pi), ray_length_m=3.0)
    _, obs = reset(worlds, ray, [0])
    assert obs.proximity[0, 0] == pytest.approx(1.95 - 1.0 - BODY_RADIUS_M, abs=1e-12)
    assert obs.proximity[0, 1] == pytest.approx(1.0 + 0.05 - BODY_RADIUS_M, abs=1e-12)


def brute_force_rays(env: Environment, start: np.ndarray, sensors: SensorConfig) -> np.ndarray:
    """Every ray against every wall square (and the grid's outside), skipping squares containing its start."""
    half = env.wall_box_px * env.resolution_m / 2
    rows, cols = np.nonzero(env.pixels)
    cx = env.origin_m[0] + rows * env.resolution_m
    cy = env.origin_m[1] + cols * env.resolution_m
    x0, x1, y0, y1 = cx - half, cx + half, cy - half, cy + half
    readings = np.zeros((len(start), sensors.n_rays))
    for k, (x, y, yaw) in enumerate(start):
        for r, angle in enumerate(sensors.ray_angles):
            dx, dy = math.cos(yaw + angle), math.sin(yaw + angle)
            ox, oy = x + sensors.ray_origin_radius_m * dx, y + sensors.ray_origin_radius_m * dy
            with np.errstate(divide="ignore", invalid="ignore"):
                tx = np.sort(np.stack([(x0 - ox) / dx, (x1 - ox) / dx]), axis=0)
                ty = np.sort(np.stack([(y0 - oy) / dy, (y1 - oy) / dy]), axis=0)
            near, far = np.maximum(tx[0], ty[0]), np.minimum(tx[1], ty[1])
            contains = (x0 < ox) & (ox < x1) & (y0 < oy) & (oy < y1)
            hit = ~contains & (near <= far) & (near >= 0) & (near <= sensors.ray_length_m)
            readings[k, r] = near[hit].min() if hit.any() else 0.0
    return readings


def test_rays_starting_inside_a_wall_read_the_next_face_entered_from_outside() -> None:
    # A 3 px border (squares on pixels 38..40: X faces at 1.7, 1.8, 1.9) and a 1 px wall, robots overlapping
    # them by up to 3.4 mm as the ARGoS contact leaves a robot pressing into a wall.
    env = box_env(extra_walls=tuple((25, c) for c in range(10, 30)) + ((20, 20), (21, 21)))
    worlds = WorldBatch.from_environments([env])
    rng = np.random.default_rng(4)
    x, y = rng.uniform(-1.9, 1.9, 60000), rng.uniform(-1.9, 1.9, 60000)
    distance = worlds.wall_distance(0, x, y)
    keep = np.flatnonzero((distance > BODY_RADIUS_M - 0.0034) & (distance < BODY_RADIUS_M))[:300]
    start = np.column_stack([x[keep], y[keep], rng.uniform(-math.pi, math.pi, keep.size)])
    rays = SensorConfig(
        ray_angles=tuple(np.linspace(-math.pi, math.pi, 24, endpoint=False)), ray_length_m=0.1
    )
    _, obs = reset(worlds, rays, np.zeros(keep.size, dtype=np.int32), start)
    expected = brute_force_rays(env, start, rays)
    np.testing.assert_allclose(obs.proximity, expected, rtol=0, atol=1e-12)
    # The case that matters happened: rays starting inside a square that see a face behind it.
    ox = start[:, :1] + BODY_RADIUS_M * np.cos(start[:, 2:] + rays.angles_array())
    oy = start[:, 1:2] + BODY_RADIUS_M * np.sin(start[:, 2:] + rays.angles_array())
    inside = np.array(
        [[worlds.is_solid(0, a, b) for a, b in zip(p, q, strict=True)] for p, q in zip(ox, oy, strict=True)]
    )
    assert (
        inside.sum() > 100 and (obs.proximity[inside] > 0).sum() > 30 and (obs.proximity[inside] == 0).any()
    )


def test_range_and_bearing_ignore_walls_and_use_the_robot_frame() -> None:
    # A wall between robot and goal changes nothing: the RAB sits above the walls.
    worlds = WorldBatch.from_environments([box_env(extra_walls=tuple((25, c) for c in range(5, 36)))])
    yaws = np.array([0.0, math.pi / 4, math.pi / 2, -3.0])
    start = np.column_stack([np.zeros(4), np.zeros(4), yaws])
    _, obs = reset(worlds, EVOLVED_12, np.zeros(4, dtype=np.int32), start)
    np.testing.assert_allclose(obs.range_cm, 100 * math.sqrt(2))
    expected = (math.pi / 4 - yaws + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(obs.bearing, expected, atol=1e-12)
    assert np.all(np.abs(obs.bearing) <= math.pi)
    _, obs = reset(worlds, RANGE_ONLY, np.zeros(4, dtype=np.int32), start)
    assert obs.proximity.shape == (4, 0)
    np.testing.assert_allclose(obs.range_cm, 100 * math.sqrt(2))
    np.testing.assert_array_equal(obs.bearing, 0.0)


def test_kim_start_pose_range_and_bearing(kim209_dir) -> None:
    env = load_environment(kim209_dir / "rand_env_1.png")
    worlds = WorldBatch.from_environments([env])
    state, obs = reset(worlds, IBUG_24, [0])
    assert (state.x[0], state.y[0], state.yaw[0]) == (-5.5, -5.5, 0.0)
    assert obs.range_cm[0] == pytest.approx(100 * math.hypot(9.5, 9.5), abs=1e-9)
    assert obs.bearing[0] == pytest.approx(math.pi / 4, abs=1e-12)  # facts §3: goal at +45° at the start
    # The 3 px border: wall squares up to X = −6.7, seen by the back ray from a pose off the lattice lines.
    _, obs = reset(worlds, IBUG_24, [0], np.array([[-6.0, -5.47, 0.0]]))
    assert obs.proximity[0, 2] == pytest.approx(0.7 - BODY_RADIUS_M, abs=1e-12)


def test_clearance_is_a_lower_bound_on_the_wall_distance() -> None:
    rng = np.random.default_rng(8)
    pixels = (rng.random((30, 30)) < 0.03).astype(np.uint8)
    env = Environment(
        pixels=pixels,
        resolution_m=0.1,
        origin_m=(0.0, 0.0),
        wall_box_px=2,
        start=(1.0, 1.0, 0.0),
        goal=(2.0, 2.0),
        name="sparse",
    )
    worlds = WorldBatch.from_environments([env])
    solid = worlds.solid[0] != 0
    rows, cols = solid.shape
    # Brute force: Chebyshev distance (in cells) to the nearest solid cell or to outside the grid.
    si, sj = np.nonzero(solid)
    for i in range(rows):
        for j in range(cols):
            to_solid = np.max(np.abs(np.stack([si - i, sj - j])), axis=0).min() if si.size else 99
            to_outside = min(i + 1, j + 1, rows - i, cols - j)
            assert worlds.clearance[0, i, j] == min(to_solid, to_outside, 8)
    x, y = rng.uniform(-0.1, 3.0, 3000), rng.uniform(-0.1, 3.0, 3000)
    i = np.floor((x - worlds.lower_left[0, 0]) / 0.1).astype(int)
    j = np.floor((y - worlds.lower_left[0, 1]) / 0.1).astype(int)
    margin = (worlds.clearance[0, i, j].astype(float) - 1) * 0.1
    assert np.all(worlds.wall_distance(0, x, y, reach_m=1.0) >= margin - 1e-12)
