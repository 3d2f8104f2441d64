"""The run log: one MCAP file (JSON-schema channels) recording what every generation did.

An MCAP writer killed mid-run leaves a file without its summary, so the log is kept as a list of
records and rewritten atomically (at each checkpoint and at the end). `runlog.mcap` is therefore always
a complete file that any MCAP reader opens, and a resumed run reloads it, drops the records after the
checkpoint and carries on. Topics:
- `/neatnav/generation`: generation, best/mean fitness, species, nodes, evaluation time and rate;
- `/neatnav/test_eval`: one record per genome tested on the test set;
- `/neatnav/event`: start, resume, finish.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from evolution_manager.run.atomic import atomic_write_bytes
from evolution_manager.run.rows import GenerationRow, TestRow

PROFILE = ""  # plain MCAP profile: JSON messages described by JSON schemas
TOPICS: dict[str, dict[str, Any]] = {
    "/neatnav/generation": GenerationRow.log_schema(),
    "/neatnav/test_eval": TestRow.log_schema(),
    "/neatnav/event": {
        "title": "neatnav.Event",
        "type": "object",
        "properties": {"generation": {"type": "integer"}, "event": {"type": "string"}},
        "required": ["generation", "event"],
    },
}


@dataclass
class RunLog:
    """The MCAP run log, kept in memory and rewritten atomically at each flush."""

    path: Path
    records: list[tuple[str, int, dict[str, Any]]] = field(default_factory=list)  # (topic, log_time_ns, msg)

    def add(self, topic: str, message: dict[str, Any]) -> None:
        """Add one JSON message on `topic` (log time: now)."""
        if topic not in TOPICS:
            raise ValueError(f"run log: unknown topic {topic!r}")
        self.records.append((topic, time.time_ns(), message))

    def truncate_after(self, generation: int) -> None:
        """Drop what a killed run logged after the checkpoint it is resumed from."""
        self.records = [r for r in self.records if int(r[2].get("generation", 0)) <= generation]

    def flush(self) -> None:
        """Rewrite runlog.mcap with every message so far."""
        buffer = io.BytesIO()
        writer = Writer(buffer, compression=CompressionType.NONE)
        writer.start(profile=PROFILE, library="neatnav evolution_manager")
        channel_ids: dict[str, int] = {}
        for topic, schema in TOPICS.items():
            schema_id = writer.register_schema(
                name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode()
            )
            channel_ids[topic] = writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )
        # MCAP readers expect log times in non-decreasing order within a file.
        last = 0
        for sequence, (topic, log_time, message) in enumerate(self.records):
            last = max(last, log_time)
            writer.add_message(
                channel_ids[topic],
                log_time=last,
                data=json.dumps(message).encode(),
                publish_time=last,
                sequence=sequence,
            )
        writer.finish()
        atomic_write_bytes(self.path, buffer.getvalue())

    @classmethod
    def load(cls, path: Path) -> RunLog:
        """Read a run log back (a missing file gives an empty log)."""
        path = Path(path)
        log = cls(path)
        if not path.exists():
            return log
        try:
            with open(path, "rb") as handle:
                for _schema, channel, message in make_reader(handle).iter_messages(log_time_order=False):
                    log.records.append((channel.topic, message.log_time, json.loads(message.data)))
        except Exception as exc:  # the mcap reader raises its own types for truncated/corrupt files
            raise ValueError(f"{path}: not a readable MCAP run log ({type(exc).__name__}: {exc})") from None
        return log


def read_topic(path: Path, topic: str) -> list[dict[str, Any]]:
    """All messages of one topic, in order (used by reports and tests)."""
    return [msg for t, _, msg in RunLog.load(path).records if t == topic]
