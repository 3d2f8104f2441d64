"""footbot_sim.experiment_io: `write_experiment_files` (one result set), `write_experiment_run`; and what the
pure footbot_sim.experiment.run_experiment returns (an ExperimentRun, nothing written)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.engine import EpisodeParams
from footbot_sim.environment import empty_arena
from footbot_sim.experiment import ASTAR_GIVEN, EnvOutcome, ExperimentRun, run_experiment
from footbot_sim.experiment_io import read_per_env_csv, write_experiment_files, write_experiment_run
from footbot_sim.policy import ConstantPolicy
from footbot_sim.sensors import RANGE_ONLY
from footbot_sim.trajectory import read_trajectory_csv


def _outcome(success: bool, steps: int, path_m: float, astar_m: float) -> dict[str, object]:
    ratio = (path_m + 1.0) / astar_m
    return {
        "success": success,
        "steps": steps,
        "path_m": path_m,
        "astar_m": astar_m,
        "ratio": ratio,
        "collided": not success,
    }


def test_one_result_set_is_written_with_names_from_its_environments(tmp_path: Path) -> None:
    arena = empty_arena(10.0)
    envs = [dataclasses.replace(arena, name="a/b"), dataclasses.replace(arena, name="a/b")]
    # A slice of a larger batch: its rows carry the batch's names, which the writer replaces.
    outcomes = [{**_outcome(True, 40, 8.0, 9.0), "env": "batch_name_7"}, _outcome(False, 60, 3.0, 9.0)]
    xy = [np.column_stack([np.arange(41.0), np.zeros(41)]), np.column_stack([np.zeros(61), np.arange(61.0)])]
    written = write_experiment_files(
        tmp_path,
        envs,
        outcomes,
        xy,
        label="slice",
        params=EpisodeParams(),
        extra_summary={"genome": "g1"},
        render=False,
    )
    rows = read_per_env_csv(tmp_path / "per_env.csv")
    assert [r["env"] for r in rows] == ["a_b", "a_b_1"] == [r["env"] for r in written["per_env"]]
    assert [r["steps"] for r in rows] == [40, 60] and [r["success"] for r in rows] == [True, False]
    assert np.array_equal(read_trajectory_csv(tmp_path / "trajectories" / "a_b_1.csv"), xy[1])
    assert not (tmp_path / "grid.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary)[0] == "label" and list(summary)[-1] == "genome"
    assert "wall_s" not in summary and summary["astar_convention"] == "given by the caller"
    assert summary["n"] == 2 and summary["success_rate"] == 0.5 and summary["n_collided"] == 1
    assert summary["traj_astar_mean"] == pytest.approx((9.0 / 9.0 + 4.0 / 9.0) / 2)
    assert summary["params"]["time_limit_ticks"] == EpisodeParams().time_limit_ticks
    assert {k: v for k, v in written.items() if k not in ("per_env", "trajectories")} == summary


def test_nothing_is_written_without_a_directory_and_lengths_must_match(tmp_path: Path) -> None:
    envs = [empty_arena(10.0)]
    written = write_experiment_files(
        None, envs, [_outcome(True, 5, 1.0, 2.0)], label="x", params=None, wall_s=1.5
    )
    assert written["wall_s"] == 1.5 and written["trajectories"] is None
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="x: 2 results for 1 environments"):
        write_experiment_files(None, envs, [_outcome(True, 5, 1.0, 2.0)] * 2, label="x", params=None)


def test_run_experiment_returns_typed_outcomes_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    arena = empty_arena(10.0)
    params = EpisodeParams(time_limit_ticks=20)
    bare = run_experiment(
        [arena],
        ConstantPolicy(0.0, 0.0),
        RANGE_ONLY,
        params,
        label="still",
        record_trajectories=False,
        astar_lengths_m=[9.0],
    )
    assert isinstance(bare, ExperimentRun) and list(tmp_path.iterdir()) == []
    assert bare.trajectories is None and bare.astar_convention == ASTAR_GIVEN and bare.label == "still"
    # A robot that never moves ends where it started, and its ratio is (0 m + 1 m) / A*.
    start_to_goal = np.hypot(arena.goal[0] - arena.start[0], arena.goal[1] - arena.start[1])
    assert bare.final_distance_m == pytest.approx([start_to_goal], abs=1e-9)
    assert bare.outcomes == [EnvOutcome(False, 20, 0.0, 9.0, 1.0 / 9.0, False)]
    with pytest.raises(ValueError, match="still: 2 A\\* lengths for 1 environments"):
        run_experiment(
            [arena], ConstantPolicy(0.0, 0.0), RANGE_ONLY, params, label="still", astar_lengths_m=[9.0, 9.0]
        )


def test_final_distances_are_returned_without_trajectories(tmp_path: Path) -> None:
    arena = empty_arena(10.0)
    params = EpisodeParams(time_limit_ticks=20)
    kwargs = {"label": "still", "astar_lengths_m": [9.0]}
    still = run_experiment(
        [arena], ConstantPolicy(0.0, 0.0), RANGE_ONLY, params, record_trajectories=False, **kwargs
    )
    bare = write_experiment_run(tmp_path / "bare", still, write_trajectories=False, render=False)
    assert bare["trajectories"] is None and not (tmp_path / "bare" / "trajectories").exists()
    assert bare["final_distance_m"] == still.final_distance_m
    on_disk = read_per_env_csv(tmp_path / "bare" / "per_env.csv")
    assert on_disk[0]["ratio"] == pytest.approx(bare["per_env"][0]["ratio"], abs=1e-6)  # 6 decimals
    start_to_goal = np.hypot(arena.goal[0] - arena.start[0], arena.goal[1] - arena.start[1])
    moving = run_experiment([arena], ConstantPolicy(10.0, 10.0), RANGE_ONLY, params, **kwargs)
    full = write_experiment_run(None, moving, render=False)
    end = full["trajectories"][0][-1]
    assert full["final_distance_m"] == pytest.approx([np.hypot(*(np.array(arena.goal) - end))], abs=1e-12)
    assert full["final_distance_m"][0] < start_to_goal
