"""The MCAP run log is a complete file that the standard mcap reader opens."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from evolution_manager.run.runlog import RunLog, read_topic
from mcap.reader import make_reader


def test_runlog_roundtrip_with_standard_reader(tmp_path: Path) -> None:
    log = RunLog(tmp_path / "runlog.mcap")
    log.add("/neatnav/event", {"generation": 0, "event": "start"})
    for gen in range(1, 4):
        record = {"generation": gen, "best": gen * 0.5, "mean": gen * 0.1, "species": 3}
        log.add("/neatnav/generation", record)
    log.flush()
    with open(tmp_path / "runlog.mcap", "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == 4
        topics = {c.topic: c.message_encoding for c in summary.channels.values()}
        assert topics["/neatnav/generation"] == "json"
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        assert schemas["neatnav.Generation"] == "jsonschema"
        messages = [(c.topic, json.loads(m.data)) for _, c, m in reader.iter_messages()]
    bests = [msg["best"] for topic, msg in messages if topic == "/neatnav/generation"]
    assert bests == [0.5, 1.0, 1.5]


def test_runlog_reload_and_truncate(tmp_path: Path) -> None:
    path = tmp_path / "runlog.mcap"
    log = RunLog(path)
    for gen in range(1, 6):
        log.add("/neatnav/generation", {"generation": gen, "best": float(gen), "mean": 0.0})
    log.flush()
    again = RunLog.load(path)
    again.truncate_after(3)
    again.add("/neatnav/event", {"generation": 3, "event": "resume"})
    again.flush()
    assert [m["generation"] for m in read_topic(path, "/neatnav/generation")] == [1, 2, 3]
    assert read_topic(path, "/neatnav/event") == [{"generation": 3, "event": "resume"}]


def test_runlog_corrupt_file_is_a_value_error(tmp_path: Path) -> None:
    path = tmp_path / "runlog.mcap"
    path.write_bytes(b"definitely not mcap")
    with pytest.raises(ValueError, match="runlog.mcap"):
        RunLog.load(path)
