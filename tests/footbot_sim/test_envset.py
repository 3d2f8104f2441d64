"""footbot_sim.envset: `--envs` / `--generate` resolution and A* length files, shared by the CLIs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.envset import environment_files, load_environment_set, read_astar_file


def test_directories_expand_in_natural_order_files_stay_as_given(kim209_dir: Path, tmp_path: Path) -> None:
    for number in (10, 2, 1):
        shutil.copy(kim209_dir / f"rand_env_{number}.png", tmp_path / f"rand_env_{number}.png")
    (tmp_path / "notes.txt").write_text("not an environment\n")
    single = kim209_dir / "rand_env_5.png"
    files = environment_files([single, str(tmp_path)])
    assert [p.stem for p in files] == ["rand_env_5", "rand_env_1", "rand_env_2", "rand_env_10"]


def test_missing_paths_and_empty_directories_name_the_path(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="missing: no such environment"):
        environment_files([tmp_path / "missing"])
    with pytest.raises(FileNotFoundError, match="no .png or .json environment files"):
        environment_files([tmp_path])
    with pytest.raises(ValueError, match="--envs"):
        load_environment_set([])


def test_astar_file_reads_n_values_and_reports_the_bad_line(tmp_path: Path) -> None:
    path = tmp_path / "astar.txt"
    path.write_text("13.5\n\n14.25\n9.0\n")
    assert read_astar_file(path, 2) == [13.5, 14.25]
    with pytest.raises(ValueError, match="3 A\\* lengths for 4 environments"):
        read_astar_file(path, 4)
    path.write_text("13.5\nabc\n")
    with pytest.raises(ValueError, match="astar.txt: line 2: not a number"):
        read_astar_file(path, 2)
    path.write_text("-1\n")
    with pytest.raises(ValueError, match="line 1: A\\* length must be > 0"):
        read_astar_file(path, 1)
    with pytest.raises(FileNotFoundError, match="no such A\\* lengths file"):
        read_astar_file(tmp_path / "none.txt", 1)


def test_generated_sets_follow_the_seed_and_take_precedence(kim209_dir: Path) -> None:
    first = load_environment_set(None, generate=2, seed=7)
    again = load_environment_set([kim209_dir], generate=2, seed=7)
    assert len(first) == 2
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a.pixels, b.pixels) and a.start == b.start and a.goal == b.goal
    assert not np.array_equal(first[0].pixels, first[1].pixels)  # env i uses seed + i
    with pytest.raises(ValueError, match="--generate: need at least 1"):
        load_environment_set(None, generate=0)
