"""`neatnav evolve` for real (Population + simulator): SIGKILL + resume == uninterrupted, CLI errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS
from neatnav.cli import main

TINY = [
    "--experiment",
    "bearing",
    "--method",
    "neat-gru",
    "--seed",
    "4",
    "--generations",
    "8",
    "--population",
    "12",
    "--trials",
    "2",
    "--time-limit-s",
    "20",
    "--checkpoint-every",
    "2",
    "--test-envs",
    "none",
    "--quiet",
]


def _neatnav(*args: str) -> list[str]:
    return [
        sys.executable,
        "-c",
        "import sys; from neatnav.cli import main; sys.exit(main())",
        *args,
    ]


def _fitness(run_dir: Path) -> list[list[str]]:
    return [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]


def test_killed_run_resumes_identically_on_another_backend(tmp_path: Path) -> None:
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    subprocess.run(_neatnav("evolve", *TINY, "--out", str(reference)), check=True, capture_output=True)
    child = subprocess.Popen(_neatnav("evolve", *TINY, "--out", str(killed)), stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (killed / "checkpoints" / "gen_000004.json").exists():
        time.sleep(0.01)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert not (killed / "DONE").exists(), "the run finished before it could be killed"
    # Resumed on the multi-process backend: results must not depend on it.
    subprocess.run(
        _neatnav("evolve", "--resume", str(killed), "--backend", "processes", "--workers", "2", "--quiet"),
        check=True,
        capture_output=True,
    )
    assert len(_fitness(killed)) == 8
    assert _fitness(killed) == _fitness(reference)
    for name in ("best.json", "best.genome"):
        assert (killed / "genomes" / name).read_bytes() == (reference / "genomes" / name).read_bytes()


def test_cli_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evolve", "--experiment", "bearing", "--method", "neat"]) == 2
    assert "missing option(s): --out" in capsys.readouterr().err
    assert main(["evolve", "--resume", str(tmp_path / "nothing")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "config.toml").write_text("this is = = not toml")
    assert main(["evolve", "--resume", str(tmp_path / "bad")]) == 2
    assert "config.toml: malformed TOML" in capsys.readouterr().err
    assert (
        main(["evolve", *TINY[:-1], "--config", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "c")])
        == 2
    )
    assert "missing.toml" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
    assert (
        main(["evolve", *TINY[:-3], "--test-envs", str(tmp_path / "no_envs"), "--out", str(tmp_path / "d")])
        == 2
    )
    assert "no_envs does not exist" in capsys.readouterr().err
    assert not (tmp_path / "d").exists()
