"""I-Bug 2 in the real batched simulator: an empty arena (reach the goal), a closed room (time out cleanly),
several robots at once (batched = one by one), and the shared experiment files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from footbot_sim.engine import EpisodeParams
from footbot_sim.environment import Environment, empty_arena
from footbot_sim.episode import run_episodes
from footbot_sim.experiment import run_experiment
from footbot_sim.experiment_io import read_per_env_csv, write_experiment_run
from footbot_sim.progress import ProgressBar
from footbot_sim.sensors import IBUG_24
from footbot_sim.world import WorldBatch
from ibug_controller.ibug import IBugPolicy

IBUG_PARAMS = EpisodeParams(max_wheel_cm_s=None)


def closed_room() -> Environment:
    """A 3 m x 3 m room around the kim start, closed on all sides; the goal (4, 4) is outside it."""
    pixels = np.zeros((140, 140), dtype=np.uint8)
    pixels[[0, -1], :] = pixels[:, [0, -1]] = 1
    lo, hi = 5, 35  # pixel rows/columns -> world -6.5 .. -3.5
    pixels[lo, lo : hi + 1] = pixels[hi, lo : hi + 1] = 1
    pixels[lo : hi + 1, lo] = pixels[lo : hi + 1, hi] = 1
    return Environment(pixels=pixels, name="closed_room")


def test_empty_arena_goes_straight_to_the_goal() -> None:
    arena = empty_arena(10.0)
    res = run_episodes(
        WorldBatch.from_environments([arena]),
        IBUG_24,
        IBUG_PARAMS,
        IBugPolicy(IBUG_24),
        np.array([0]),
        record_trajectories=True,
    )
    assert res.success[0] and not res.collided[0]
    straight = math.dist(arena.start[:2], arena.goal) - 1.0  # stops 1 m before the goal
    assert res.path_length_m[0] == pytest.approx(straight, rel=0.02)
    # a 315° clockwise turn in place (the original runs: 64–65 stationary ticks) then ~0.0344 m per tick
    turn_ticks = int(np.argmax(np.any(res.trajectories[0][1:] != res.trajectories[0][0], axis=1)))
    assert 64 <= turn_ticks <= 66
    assert res.steps[0] == pytest.approx(turn_ticks + straight / 0.03435, abs=4)
    assert res.final_distance_m[0] < 1.0


def test_closed_room_times_out_cleanly_following_the_walls() -> None:
    room = closed_room()
    params = EpisodeParams(time_limit_ticks=900, max_wheel_cm_s=None)
    res = run_episodes(
        WorldBatch.from_environments([room]),
        IBUG_24,
        params,
        IBugPolicy(IBUG_24),
        np.array([0]),
        record_trajectories=True,
    )
    xy = res.trajectories[0]
    assert not res.success[0]
    assert res.steps[0] == 900 and xy.shape == (901, 2)
    assert np.all(np.isfinite(xy))
    inside = (xy > -6.5) & (xy < -3.5)
    assert inside.all()  # never left the room
    assert res.path_length_m[0] > 10.0  # kept moving (wall following), not stuck


def test_batch_of_robots_equals_robots_run_alone(kim209_dir) -> None:
    from footbot_sim.environment import load_environment

    envs = [load_environment(kim209_dir / f"rand_env_{i}.png") for i in (3, 6, 9)]
    params = EpisodeParams(time_limit_ticks=400, max_wheel_cm_s=None)
    batch = run_episodes(
        WorldBatch.from_environments(envs), IBUG_24, params, IBugPolicy(IBUG_24), np.arange(3)
    )
    for k, env in enumerate(envs):
        alone = run_episodes(
            WorldBatch.from_environments([env]), IBUG_24, params, IBugPolicy(IBUG_24), np.array([0])
        )
        assert alone.steps[0] == batch.steps[k]
        assert alone.path_length_m[0] == batch.path_length_m[k]
        assert alone.success[0] == batch.success[k]


def test_experiment_writes_summary_per_env_trajectories_and_grid(tmp_path, capsys) -> None:
    from footbot_sim.trajectory import read_trajectory_csv

    envs = [empty_arena(10.0), closed_room()]
    params = EpisodeParams(time_limit_ticks=600, max_wheel_cm_s=None)
    bar = ProgressBar(len(envs), "ibug2")
    run = run_experiment(
        envs, IBugPolicy(IBUG_24), IBUG_24, params, label="ibug2", progress=bar, astar_lengths_m=[9.0, 10.0]
    )
    bar.close()
    summary = write_experiment_run(tmp_path, run)
    assert "2/2 robots done" in capsys.readouterr().err  # the progress line (no terminal: plain lines)
    assert (tmp_path / "grid.png").stat().st_size > 1000
    room_xy = read_trajectory_csv(tmp_path / "trajectories" / "closed_room.csv")
    assert room_xy.shape == (601, 2)
    assert np.array_equal(room_xy, summary["trajectories"][1])
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["n"] == 2 and on_disk["success_rate"] == 0.5
    rows = read_per_env_csv(tmp_path / "per_env.csv")
    assert [r["env"] for r in rows] == ["arena_10m", "closed_room"]
    assert [r["success"] for r in rows] == [True, False]
    assert rows[1]["steps"] == 600
    ratios = [(r["path_m"] + 1.0) / r["astar_m"] for r in rows]
    assert [r["ratio"] for r in rows] == pytest.approx(ratios, abs=1e-5)
    assert on_disk["traj_astar_mean"] == pytest.approx(np.mean(ratios), abs=1e-5)
    assert on_disk["traj_astar_median"] == pytest.approx(np.median(ratios), abs=1e-5)
    assert summary["per_env"][0]["env"] == "arena_10m"
