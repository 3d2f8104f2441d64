"""A campaign run in pieces (issue 20): `--status` says where it stands, `--publish` copies each finished
run's small outputs (never checkpoints), and the report reads the published copy as it reads the runs."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pytest
from evolution_manager.run.campaign import campaign_status, make_spec, run_campaign
from evolution_manager.run.campaign_state import (
    PUBLISHED_FILES,
    RunState,
    projected_seconds_left,
    publish_run,
)
from evolution_manager.run.rundir import lock_run_dir
from neatnav.cli import main


def _spec(runs: int = 2, generations: int = 2):
    return make_spec(
        "no-bearing",
        ["neat", "neat-gru"],
        runs,
        1,
        generations=generations,
        population=8,
        time_limit_s=10.0,
        checkpoint_every=1,
    )


def test_publish_copies_finished_runs_without_checkpoints_and_status_counts_them(tmp_path: Path) -> None:
    runs, published = tmp_path / "runs", tmp_path / "published"
    status = run_campaign(_spec(), runs, jobs=2, progress=io.StringIO(), publish=published)
    assert set(status.values()) == {"finished"}
    for relative in ("neat/seed_001", "neat/seed_002", "neat-gru/seed_001", "neat-gru/seed_002"):
        copy = published / relative
        names = {p.name for p in copy.iterdir()}
        assert names == {n for n in PUBLISHED_FILES if (runs / relative / n).exists()} | {"genomes"}
        assert "checkpoints" not in names and ".lock" not in names
        assert (copy / "generations.csv").read_bytes() == (runs / relative / "generations.csv").read_bytes()
        assert (copy / "genomes" / "best.json").read_bytes() == (
            runs / relative / "genomes" / "best.json"
        ).read_bytes()
    assert (published / "campaign.toml").read_bytes() == (runs / "campaign.toml").read_bytes()

    # Extend the campaign by one seed: the status shows one run waiting before, none after.
    (runs / "campaign.toml").write_text((runs / "campaign.toml").read_text().replace("runs = 2", "runs = 3"))
    states = {s.run_dir.relative_to(runs).as_posix(): s for s in campaign_status(runs)}
    assert [states[k].state for k in sorted(states)] == ["done", "done", "waiting", "done", "done", "waiting"]
    assert states["neat/seed_001"].generations == 2 and states["neat/seed_003"].generations == 0
    assert all(s.target == 2 for s in states.values())
    # a run whose lock a live writer holds is running; one started and left is stopped
    run_dir = runs / "neat" / "seed_001"
    (run_dir / "DONE").rename(run_dir / "DONE.kept")
    with lock_run_dir(run_dir):
        assert _state(runs, "neat/seed_001") == "running"
    assert _state(runs, "neat/seed_001") == "stopped"
    (run_dir / "DONE.kept").rename(run_dir / "DONE")

    # the report reads the published copy as it reads the runs themselves
    for root, out in ((runs, tmp_path / "report_runs"), (published, tmp_path / "report_published")):
        if root is runs:
            (runs / "campaign.toml").write_text(
                (runs / "campaign.toml").read_text().replace("runs = 3", "runs = 2")
            )
        report = ["report", str(root), "--out", str(out), "--test-envs", "none", "--render-envs", "1"]
        assert main(report) == 0
    assert (tmp_path / "report_runs" / "runs.csv").read_text() == (
        tmp_path / "report_published" / "runs.csv"
    ).read_text().replace(str(published), str(runs))


def _state(root: Path, relative: str) -> str:
    return next(s.state for s in campaign_status(root) if s.run_dir == root / relative)


def test_projected_time_left_from_the_logged_generation_times(tmp_path: Path) -> None:
    states = [
        RunState(tmp_path / "a", "done", 10, 10, 20.0),
        RunState(tmp_path / "b", "stopped", 5, 10, 10.0),
        RunState(tmp_path / "c", "waiting", 0, 10, 0.0),
    ]
    # 30 s over 15 generations = 2 s each; 5 + 10 generations left, on 2 jobs
    assert projected_seconds_left(states, 2) == pytest.approx(15 * 2.0 / 2)
    assert math.isnan(projected_seconds_left([RunState(tmp_path / "c", "waiting", 0, 10, 0.0)], 1))


def test_status_cli_and_bad_directories(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    runs = tmp_path / "runs"
    run_campaign(_spec(runs=1, generations=1), runs, jobs=1, progress=io.StringIO())
    assert main(["campaign", "--status", str(runs), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "neat/seed_001" in out and "2 runs: 2 done, 0 running, 0 stopped, 0 waiting" in out
    assert "projected time left 0s" in out or "projected time left 0" in out
    assert main(["campaign", "--status", str(tmp_path / "nothing")]) == 2
    assert "not a campaign directory" in capsys.readouterr().err
    assert main(["campaign", "--out", str(tmp_path / "x")]) == 2
    assert "--experiment: required" in capsys.readouterr().err
    # an unfinished run is not published; a symbolic link in a finished one is refused, not followed
    assert publish_run(tmp_path / "nothing", tmp_path / "dest") is False
    run_dir = runs / "neat" / "seed_001"
    (run_dir / "test_evals.csv").unlink(missing_ok=True)
    (run_dir / "test_evals.csv").symlink_to("/etc/hostname")
    with pytest.raises(ValueError, match="symbolic link"):
        publish_run(run_dir, tmp_path / "dest")
    assert not (tmp_path / "dest").exists()


def test_report_says_each_long_step_as_it_starts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`neatnav report` prints one progress line per step on stderr, on a terminal as in a log."""
    runs = tmp_path / "runs"
    run_campaign(_spec(runs=1, generations=1), runs, jobs=1, progress=io.StringIO())
    capsys.readouterr()
    out = tmp_path / "rep"
    report = ["report", str(runs), "--out", str(out), "--test-envs", "none", "--render-envs", "1"]
    assert main(report) == 0
    captured = capsys.readouterr()
    steps = [line for line in captured.err.splitlines() if line.startswith("[report ")]
    assert [line.split("] ", 1)[1] for line in steps] == [
        "no-bearing: figures of 2 runs",
        "no-bearing: trajectory grids of the best genomes",
        "tables, the best genomes and the pages",
    ]
    assert all(line.split(" ")[1].isdigit() for line in steps)  # seconds since the report started
    assert "index.html" in captured.out
