"""A real bearing run gives the same files on either episode path, and resumes across paths unchanged."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from evolution_manager.run.config import RunConfig
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS, resume_run, start_run
from neatgru_controller.episodes import EPISODE_PATH_ENV


def _config(kim209_dir: Path) -> RunConfig:
    return RunConfig(
        "bearing",
        "neat-gru",
        3,
        generations=5,
        population=12,
        trials=2,
        time_limit_s=20.0,
        checkpoint_every=1,
        test_every=5,
        test_envs=str(kim209_dir),
        test_limit=3,
    )


def _results(run_dir: Path) -> tuple[list[list[str]], list[dict[str, str]], str]:
    generations = [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]
    tests = [dict(row) for row in read_rows(run_dir / "test_evals.csv")]  # no timing columns
    return generations, tests, (run_dir / "genomes" / "best.json").read_text()


def test_five_generations_and_a_resume_across_paths_are_identical(
    tmp_path: Path, kim209_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runs = {}
    for path in ("per-tick", "episode"):
        monkeypatch.setenv(EPISODE_PATH_ENV, path)
        runs[path] = start_run(_config(kim209_dir), tmp_path / path, progress=io.StringIO())
    monkeypatch.setenv(EPISODE_PATH_ENV, "per-tick")
    mixed = start_run(_config(kim209_dir), tmp_path / "mixed", progress=io.StringIO(), stop_after=2)
    assert len(read_rows(mixed / "generations.csv")) == 2
    monkeypatch.setenv(EPISODE_PATH_ENV, "episode")
    resume_run(mixed, progress=io.StringIO())
    expected = _results(runs["per-tick"])
    assert len(expected[0]) == 5 and expected[1], "the run made no generation or test rows"
    assert _results(runs["episode"]) == expected
    assert _results(mixed) == expected
