"""The run loop on toy components: outputs, exact resume (also after SIGKILL), bad run directories."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
from evolution_manager.run.config import RunConfig
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS, RunDirError, resume_run, start_run
from evolution_manager.run.reporters import Reporter
from evolution_manager.run.runlog import read_topic
from toy_components import toy_config, toy_hooks

HERE = Path(__file__).resolve().parent
QUIET = io.StringIO()


def _fitness_rows(run_dir: Path) -> list[list[str]]:
    return [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]


def test_fresh_run_writes_every_output(tmp_path: Path) -> None:
    run_dir = start_run(toy_config(), tmp_path / "run", hooks=toy_hooks(), progress=io.StringIO())
    rows = read_rows(run_dir / "generations.csv")
    assert [int(r["generation"]) for r in rows] == list(range(1, 13))
    assert all(float(r["best"]) >= float(r["mean"]) for r in rows)
    assert RunConfig.load(run_dir / "config.toml").population == 8
    assert (run_dir / "genomes" / "best.json").exists() and (run_dir / "genomes" / "best.genome").exists()
    assert (run_dir / "DONE").exists()
    logged = read_topic(run_dir / "runlog.mcap", "/neatnav/generation")
    assert [m["generation"] for m in logged] == list(range(1, 13))
    assert [float(r["best"]) for r in rows] == [m["best"] for m in logged]


def test_resume_after_stop_is_identical(tmp_path: Path) -> None:
    full = start_run(toy_config(), tmp_path / "full", hooks=toy_hooks(), progress=io.StringIO())
    part = start_run(toy_config(), tmp_path / "part", hooks=toy_hooks(), progress=io.StringIO(), stop_after=6)
    assert len(read_rows(part / "generations.csv")) == 6
    resume_run(part, hooks=toy_hooks(), progress=io.StringIO())
    assert _fitness_rows(part) == _fitness_rows(full)
    assert (part / "genomes" / "best.json").read_text() == (full / "genomes" / "best.json").read_text()


def test_start_refuses_non_empty_dir(tmp_path: Path) -> None:
    (tmp_path / "x").write_text("keep")
    with pytest.raises(RunDirError, match="not empty"):
        start_run(toy_config(), tmp_path, hooks=toy_hooks(), progress=io.StringIO())


def _snapshot(directory: Path) -> dict[str, bytes]:
    files = [p for p in sorted(directory.rglob("*")) if p.is_file()]
    return {str(p.relative_to(directory)): p.read_bytes() for p in files}


def test_corrupt_run_dir_is_refused_untouched(tmp_path: Path) -> None:
    run_dir = start_run(toy_config(), tmp_path / "run", hooks=toy_hooks(), progress=QUIET, stop_after=5)
    checkpoint = sorted((run_dir / "checkpoints").glob("gen_*.json"))[-1]
    intact = checkpoint.read_text()
    checkpoint.write_text(intact[:50])
    before = _snapshot(run_dir)
    with pytest.raises(ValueError, match="gen_000004.json: unreadable"):
        resume_run(run_dir, hooks=toy_hooks(), progress=io.StringIO())
    assert _snapshot(run_dir) == before
    checkpoint.write_text(intact)
    config_text = (run_dir / "config.toml").read_text()
    (run_dir / "config.toml").write_text(config_text.replace("seed = 3", "seed = 4"))
    with pytest.raises(ValueError, match="config_digest"):
        resume_run(run_dir, hooks=toy_hooks(), progress=io.StringIO())
    (run_dir / "config.toml").write_text("[run]\nexperiment = 'bearing'\n")
    with pytest.raises(ValueError, match="config.toml: \\[run\\] field 'method' is missing"):
        resume_run(run_dir, hooks=toy_hooks(), progress=io.StringIO())


def test_missing_generations_rows_are_refused(tmp_path: Path) -> None:
    run_dir = start_run(toy_config(), tmp_path / "run", hooks=toy_hooks(), progress=QUIET, stop_after=5)
    lines = (run_dir / "generations.csv").read_text().splitlines(keepends=True)
    (run_dir / "generations.csv").write_text("".join(lines[:3]))
    with pytest.raises(ValueError, match="generations 1..4"):
        resume_run(run_dir, hooks=toy_hooks(), progress=io.StringIO())


_CHILD = """
import sys
sys.path.insert(0, {here!r})
from toy_components import toy_config, toy_hooks
from evolution_manager.run.loop import resume_run, start_run
if sys.argv[1] == "start":
    start_run(toy_config(generations=40, checkpoint_every=3), sys.argv[2], hooks=toy_hooks(0.02))
else:
    resume_run(sys.argv[2], hooks=toy_hooks(0.02))
"""


def test_sigkill_then_resume_matches_uninterrupted(tmp_path: Path) -> None:
    script = _CHILD.format(here=str(HERE))
    reference = tmp_path / "reference"
    subprocess.run([sys.executable, "-c", script, "start", str(reference)], check=True, capture_output=True)
    killed = tmp_path / "killed"
    child = subprocess.Popen([sys.executable, "-c", script, "start", str(killed)], stderr=subprocess.PIPE)
    # Kill at an arbitrary point after the first checkpoint (gen 3), in the middle of a generation.
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not list((killed / "checkpoints").glob("gen_00000[6-9].json")):
        time.sleep(0.01)
    time.sleep(0.037)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert child.returncode == -signal.SIGKILL
    assert not (killed / "DONE").exists()
    done_rows = len(read_rows(killed / "generations.csv"))
    assert 6 <= done_rows < 40
    subprocess.run([sys.executable, "-c", script, "resume", str(killed)], check=True, capture_output=True)
    assert _fitness_rows(killed) == _fitness_rows(reference)
    for name in ("best.json", "best.genome"):
        assert (killed / "genomes" / name).read_bytes() == (reference / "genomes" / name).read_bytes()
    events = [m["event"] for m in read_topic(killed / "runlog.mcap", "/neatnav/event")]
    assert events == ["start", "resume", "finish"]


def test_test_picks_follow_the_paper(tmp_path: Path) -> None:
    from evolution_manager.run.loop import Evolution, LoopState, best_pick

    evolution = Evolution(toy_config(), tmp_path, toy_hooks(), QUIET)
    tops = [[[gen, rank, 1.0 / rank, {"g": gen, "r": rank}] for rank in (1, 2, 3)] for gen in (23, 24, 25)]
    # The checkpoint form (positional lists), read into typed picks; written back the same.
    state = {"generation": 25, "recent_tops": tops, "best": [10, 9.0, {"old": 1}]}
    evolution.state = LoopState.from_state(state)
    assert evolution.state.to_state() == {**state, "tested_best_generation": None, "elapsed_s": 0.0}
    labels = [p.label for p in evolution._test_picks(25)]
    assert labels == ["g25_r1", "g25_r2", "g25_r3", "g24_r1", "g24_r2", "g23_r1", "best_g10"]
    # Unchanged all-time best since the last test: not tested again.
    assert [p.label for p in evolution._test_picks(50)][-1] == "g23_r1"
    # A new all-time best that is this generation's champion is not duplicated.
    evolution.state.best = best_pick(25, 1.0, {"g": 25, "r": 1})
    assert len(evolution._test_picks(75)) == 6


class _Recording(Reporter):
    """A user's reporter: what the loop tells it, in order."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir, self.calls, self.rows = run_dir, [], []

    def generation(self, row: Mapping[str, Any]) -> None:
        # The run's own files come first: this generation is already in generations.csv.
        written = [int(r["generation"]) for r in read_rows(self.run_dir / "generations.csv")]
        assert written[-1] == row["generation"]
        self.rows.append(dict(row))
        self.calls.append(f"generation {row['generation']}")

    def event(self, generation: int, name: str) -> None:
        self.calls.append(f"{name} {generation}")

    def checkpoint(self, generation: int) -> None:
        self.calls.append(f"checkpoint {generation}")

    def close(self) -> None:
        self.calls.append("close")


def test_start_and_resume_take_the_users_reporters(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    first = _Recording(run_dir)
    start_run(toy_config(), run_dir, hooks=toy_hooks(), progress=QUIET, stop_after=5, reporters=[first])
    assert first.calls[0] == "start 0" and first.calls[-1] == "close"
    assert [c for c in first.calls if c.startswith("checkpoint")] == ["checkpoint 4"]
    assert [r["generation"] for r in first.rows] == [1, 2, 3, 4, 5]
    second = _Recording(run_dir)
    resume_run(run_dir, hooks=toy_hooks(), progress=QUIET, reporters=[second])
    assert second.calls[0] == "resume 4"  # the newest checkpoint: generation 5 is computed again
    assert second.calls[-3:] == ["finish 12", "checkpoint 12", "close"]
    assert [r["generation"] for r in second.rows] == list(range(5, 13))
    rows = read_rows(run_dir / "generations.csv")
    assert [float(r["best"]) for r in rows[4:]] == [r["best"] for r in second.rows]
