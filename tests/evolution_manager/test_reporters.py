"""The run's reporters: each writes its own output from the rows the loop hands it."""

from __future__ import annotations

import io
from pathlib import Path

from evolution_manager.run.checkpoint import list_checkpoints, load_checkpoint
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.reporters import (
    CheckpointReporter,
    CsvReporter,
    Reporter,
    RunLogReporter,
    StdoutReporter,
    duration,
)
from evolution_manager.run.runlog import RunLog, read_topic

ROW = {
    "generation": 1,
    "best": 0.5,
    "mean": 0.25,
    "species": 3,
    "mean_nodes": 18.0,
    "mean_gru_nodes": 0.0,
    "eval_s": 0.1,
    "robot_steps_per_s": 1.5e6,
    "generation_s": 0.2,
}
TEST_ROW = {
    "generation": 1,
    "label": "g1_r1",
    "n_envs": 4,
    "success_rate": 0.75,
    "traj_astar_mean": 2.0,
    "traj_astar_median": 1.5,
}


def test_the_protocol_defaults_do_nothing() -> None:
    reporter = Reporter()
    reporter.generation(ROW)
    reporter.tested(1, [TEST_ROW], 1.0)
    reporter.event(1, "start")
    reporter.checkpoint(1)
    reporter.close()


def test_each_reporter_writes_its_file(tmp_path: Path) -> None:
    csv = CsvReporter(tmp_path, list(ROW), list(TEST_ROW))
    runlog = RunLog(tmp_path / "runlog.mcap")
    states: list[int] = []
    checkpoints = CheckpointReporter(tmp_path, "digest", lambda: {"calls": len(states)})
    stream = io.StringIO()
    reporters = [csv, checkpoints, RunLogReporter(runlog), StdoutReporter(stream, tmp_path, 10)]
    for reporter in reporters:
        reporter.event(0, "start")
        reporter.tested(1, [TEST_ROW], 2.5)
        reporter.generation(ROW)
        reporter.checkpoint(1)
    for reporter in reporters:
        reporter.close()
    assert read_rows(tmp_path / "generations.csv")[0]["best"] == "0.5"
    assert read_rows(tmp_path / "test_evals.csv")[0]["label"] == "g1_r1"
    assert [g for g, _ in list_checkpoints(tmp_path)] == [1]
    assert load_checkpoint(list_checkpoints(tmp_path)[0][1], "digest") == {"calls": 0}
    assert [m["event"] for m in read_topic(tmp_path / "runlog.mcap", "/neatnav/event")] == ["start"]
    assert read_topic(tmp_path / "runlog.mcap", "/neatnav/generation")[0]["species"] == 3
    assert read_topic(tmp_path / "runlog.mcap", "/neatnav/test_eval")[0]["traj_astar_median"] == 1.5
    lines = stream.getvalue().splitlines()
    assert lines[0] == "  test @ gen 1: 1 genomes x 4 envs in 2.5 s; best success 75.0 %"
    assert lines[1].startswith("gen 1/10  best 0.5  mean 0.25  species 3") and "ETA " in lines[1]


def test_resume_is_said_and_durations_read_well(tmp_path: Path) -> None:
    stream = io.StringIO()
    StdoutReporter(stream, tmp_path, 10).event(4, "resume")
    assert stream.getvalue() == f"neatnav evolve: resuming {tmp_path} after generation 4\n"
    assert (duration(185.0), duration(3725.0), duration(float("inf"))) == ("3m05s", "1h02m", "?")
