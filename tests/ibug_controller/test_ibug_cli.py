"""`neatnav ibug`: argument handling, environment discovery, generated environments, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
import time

from footbot_sim.envset import environment_files
from footbot_sim.experiment_io import read_per_env_csv
from neatnav.cli import main


def test_directories_expand_in_natural_order(kim209_dir) -> None:
    names = [p.stem for p in environment_files([str(kim209_dir)])]
    assert len(names) == 209
    assert names[:3] == ["rand_env_1", "rand_env_2", "rand_env_3"] and names[-1] == "rand_env_209"


def test_generated_environments_run_and_are_deterministic(tmp_path) -> None:
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name
        args = [
            "ibug",
            "--generate",
            "2",
            "--seed",
            "5",
            "--time-limit-s",
            "20",
            "--out",
            str(out),
            "--quiet",
            "--no-render",
        ]
        assert main(args) == 0
        runs.append(read_per_env_csv(out / "per_env.csv"))
        summary = json.loads((out / "summary.json").read_text())
        assert summary["n"] == 2 and summary["params"]["time_limit_ticks"] == 200
    assert runs[0] == runs[1]
    assert all(row["steps"] <= 200 for row in runs[0])


def test_bad_input_is_one_line_error(tmp_path, capsys) -> None:
    assert main(["ibug", "--envs", str(tmp_path / "missing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "missing" in err and "no such environment" in err and "Traceback" not in err
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"\x89PNG not really")
    assert main(["ibug", "--envs", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "bad.png" in capsys.readouterr().err
    assert main(["ibug", "--generate", "1", "--time-limit-s", "-1", "--out", str(tmp_path / "o")]) == 2
    assert "argument --time-limit-s: must be a finite number > 0" in capsys.readouterr().err


def test_help_answers_fast_without_importing_numba() -> None:
    probe = (
        "import argparse, sys\n"
        "import neatnav.commands.ibug as cli\n"
        "cli.add_arguments(argparse.ArgumentParser())\n"
        "print(sorted(m for m in ('numba', 'matplotlib', 'rclpy') if m in sys.modules))"
    )
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    helped = subprocess.run(
        [sys.executable, "-m", "neatnav.cli", "ibug", "--help"], capture_output=True, text=True, check=True
    )
    assert "--envs" in helped.stdout and "--generate" in helped.stdout
    assert time.perf_counter() - started < 10.0  # two interpreter starts; about 0.2 s when idle
