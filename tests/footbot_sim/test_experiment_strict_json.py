"""Issue 15 item 9: summary.json is strict JSON (null, never bare NaN) when nothing succeeded; item 5:
trajectories are written atomically (no half-written file, no temporary left behind)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.engine import EpisodeParams
from footbot_sim.environment import empty_arena
from footbot_sim.experiment_io import write_experiment_files
from footbot_sim.trajectory import read_trajectory_csv, write_trajectory_csv


def _strict(text: str) -> dict[str, object]:
    def refuse(name: str) -> None:
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_summary_without_successes_is_strict_json(tmp_path: Path) -> None:
    envs = [empty_arena(10.0)]
    outcomes = [
        {"success": False, "steps": 60, "path_m": 3.0, "astar_m": 9.0, "ratio": 4.0 / 9.0, "collided": True}
    ]
    written = write_experiment_files(
        tmp_path, envs, outcomes, [np.zeros((61, 2))], label="none", params=EpisodeParams(), render=False
    )
    summary = _strict((tmp_path / "summary.json").read_text())
    assert summary["traj_astar_mean_success"] is None and summary["steps_median_success"] is None
    assert summary["success_rate"] == 0.0
    assert np.isnan(written["traj_astar_mean_success"])  # the in-memory summary keeps NaN


def test_trajectory_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "t.csv"
    write_trajectory_csv(path, np.zeros((3, 2)))

    def fail(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", fail)
    with pytest.raises(OSError, match=r"t.csv: cannot write the trajectory \(No space left on device\)"):
        write_trajectory_csv(path, np.ones((5, 2)))
    assert np.array_equal(read_trajectory_csv(path), np.zeros((3, 2)))  # the old file, whole
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]
