"""The engine's broad phase is exact: skipping contact and ray work away from walls changes no bit.

A WorldBatch whose clearance grid is all zero makes every robot look next to a wall, so the kernels do
the full contact search and cast every ray; the real clearance lets them skip. Robots are placed at
random poses far from walls, near them, touching them and inside the contact slop (the overlap a robot
pressing into a wall keeps), with random drive states and wheel commands.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M, MAX_WHEEL_CM_S
from footbot_sim.engine import EpisodeParams, RobotState, new_state, observe, step
from footbot_sim.environment import load_environment
from footbot_sim.envset import environment_files
from footbot_sim.sensors import EVOLVED_12, IBUG_24
from footbot_sim.world import WorldBatch

SLOP_M = 0.0034  # the deepest overlap the ARGoS contact keeps (|V| x 0.01 s at full speed)


@pytest.fixture(scope="module")
def worlds(kim209_dir: Path) -> WorldBatch:
    return WorldBatch.from_environments([load_environment(p) for p in environment_files([kim209_dir])[:6]])


def without_broad_phase(worlds: WorldBatch) -> WorldBatch:
    return dataclasses.replace(worlds, clearance=np.zeros_like(worlds.clearance))


def _band(worlds: WorldBatch, rng: np.random.Generator, low: float, high: float, n: int) -> list[tuple]:
    rows: list[tuple[int, float, float]] = []
    while len(rows) < n:
        w = int(rng.integers(worlds.n))
        x, y = rng.uniform(-6.8, 6.8, size=(2, 512))
        distance = worlds.wall_distance(w, x, y, reach_m=high + 0.05)
        keep = np.flatnonzero((distance >= low) & (distance <= high))[: n - len(rows)]
        rows += [(w, float(x[k]), float(y[k])) for k in keep]
    return rows


def _onto_walls(worlds: WorldBatch, rows: list[tuple], target: np.ndarray) -> list[tuple]:
    """Each robot moved along the distance gradient to `target` from its nearest wall."""
    moved = []
    h = 1e-6
    for (w, x, y), goal in zip(rows, target, strict=True):
        for _ in range(3):
            d = worlds.wall_distance(w, np.array([x, x + h, x]), np.array([y, y, y + h]), reach_m=0.2)
            gx, gy = (d[1] - d[0]) / h, (d[2] - d[0]) / h
            norm = float(np.hypot(gx, gy)) or 1.0
            x -= (d[0] - goal) * gx / norm
            y -= (d[0] - goal) * gy / norm
        moved.append((w, x, y))
    return moved


def sample_robots(worlds: WorldBatch, n: int, seed: int) -> RobotState:
    """n robots per band: far from walls, near them, touching them (within 1e-9 m of the radius) and
    inside the contact slop; random headings, velocities and angular speeds."""
    rng = np.random.default_rng(seed)
    rows = _band(worlds, rng, 0.3, 0.6, n) + _band(worlds, rng, BODY_RADIUS_M + 0.002, 0.3, n)
    near = _band(worlds, rng, BODY_RADIUS_M - SLOP_M, BODY_RADIUS_M + 0.02, 2 * n)
    touching = BODY_RADIUS_M + rng.uniform(-1e-9, 1e-9, n)
    inside = BODY_RADIUS_M - rng.uniform(0.0, SLOP_M, n)
    rows += _onto_walls(worlds, near, np.concatenate([touching, inside]))
    world = np.array([r[0] for r in rows], dtype=np.int32)
    yaw = rng.uniform(-np.pi, np.pi, len(rows))
    start = np.column_stack([[r[1] for r in rows], [r[2] for r in rows], yaw])
    state = new_state(worlds, world, start)
    speed = rng.uniform(0.0, 0.35, len(rows))
    heading = rng.uniform(-np.pi, np.pi, len(rows))
    state.vx, state.vy = speed * np.cos(heading), speed * np.sin(heading)
    state.omega = rng.uniform(-5.0, 5.0, len(rows))
    return state


@pytest.fixture(scope="module")
def robots(worlds: WorldBatch) -> RobotState:
    return sample_robots(worlds, 48, seed=11)


def assert_same_bits(a: object, b: object, fields: tuple[str, ...]) -> None:
    for name in fields:
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


@pytest.mark.parametrize("physics", ["argos", "kinematic"])
@pytest.mark.parametrize("sensors", [EVOLVED_12, IBUG_24], ids=["evolved_12", "ibug_24"])
def test_contact_and_rays_are_bit_identical_with_and_without_the_broad_phase(
    worlds: WorldBatch, robots: RobotState, physics: str, sensors: object
) -> None:
    full = without_broad_phase(worlds)
    state = robots.copy()
    rng = np.random.default_rng(12)
    params = EpisodeParams(success_radius_m=0.0 + 1e-9, time_limit_ticks=100, physics=physics)
    assert_same_bits(observe(worlds, sensors, state), observe(full, sensors, state), ("proximity",))
    fast, slow = state, state
    touched = 0
    for _ in range(20):
        wheels = rng.uniform(-MAX_WHEEL_CM_S, MAX_WHEEL_CM_S, size=(state.n, 2))
        fast, fast_obs = step(worlds, sensors, params, fast, wheels)
        slow, slow_obs = step(full, sensors, params, slow, wheels)
        assert_same_bits(fast, slow, ("x", "y", "yaw", "vx", "vy", "omega", "collided", "path_length"))
        assert_same_bits(fast_obs, slow_obs, ("proximity", "range_cm", "bearing"))
        touched = int(fast.collided.sum())
    # Not vacuous: robots touched walls and rays saw them.
    assert touched > 0 and np.count_nonzero(fast_obs.proximity) > 0
