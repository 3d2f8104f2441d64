"""MCAP episode bags (ros2 profile): recording, and reading back what standard readers see.

A bag holds CDR-encoded messages whose schemas are the ROS 2 `.msg` texts in the `ros2msg` concatenated
format (the main definition, then each nested type after a line of 80 `=` and `MSG: pkg/Type`), so that
mcap-ros2-support, Foxglove or `ros2 bag` decode it without our code. The environment travels inside the
bag: metadata record `neatnav.episode` (environment path, name, sensors, robot…) and an attachment holding
the environment file's bytes (`environment.json` or `environment.png`).

Writes go straight to an unbuffered file in small chunks, so a recording process killed mid-episode leaves a
file that `read_bag` (and any linear MCAP reader) decodes up to the last complete chunk.

Time: log (and publish) times are sim time, as `ros2 bag record --use-sim-time` writes them, so a viewer's
timeline spans the episode's true length: a message's own header stamp, else the latest `/clock`
(`SimTimeLog`). Each channel carries the `offered_qos_profiles` metadata that rosbag2 writes (the
publishers' QoS as rosbag2's version-9 YAML, `qos_profiles_yaml`), which rosbag2-aware readers (rosbags,
`ros2 bag`) use to replay latched topics such as /tf_static and /map correctly.
"""

from __future__ import annotations

import io
import os
import struct
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, BinaryIO, cast

from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2 import __version__ as mcap_ros2_version
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import Nodetype
from rosbags.typesys.msg import get_types_from_msg

if TYPE_CHECKING:
    from footbot_sim.environment import Environment

EPISODE_METADATA = "neatnav.episode"
DEFAULT_CHUNK_BYTES = 8 * 1024  # about 10 ticks of one robot: a kill loses at most ~1 s of episode
_SEPARATOR = "=" * 80


class BagError(ValueError):
    """A bag that cannot be read or written (names the file and the problem)."""


# ---------------------------------------------------------------------------------------------- schemas
def _split_datatype(datatype: str) -> tuple[str, str]:
    """'sensor_msgs/msg/LaserScan' or 'sensor_msgs/LaserScan' -> ('sensor_msgs', 'LaserScan')."""
    parts = datatype.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise BagError(f"message type {datatype!r}: expected 'pkg/msg/Type' or 'pkg/Type'")


def _share_dirs() -> list[Path]:
    """Where ROS packages keep share/<pkg>/msg: the ament prefixes, then this interpreter's prefix."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [sys.prefix, "/opt/ros/jazzy"]
    return [Path(p) / "share" for p in prefixes]


def msg_file(package: str, name: str) -> Path:
    """The installed `<package>/msg/<name>.msg` definition file (FileNotFoundError naming it if none)."""
    for share in _share_dirs():
        candidate = share / package / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{package}/msg/{name}.msg not found under {[str(s) for s in _share_dirs()]}")


FieldNode = tuple[Nodetype, Any]  # rosbags' parsed field type: (node kind, detail)


@lru_cache(maxsize=256)
def _parsed(package: str, name: str) -> tuple[str, tuple[FieldNode, ...]]:
    """(.msg text, its fields' parsed types in order) of an installed type (rosbags' .msg parser)."""
    text = msg_file(package, name).read_text()
    typename = f"{package}/msg/{name}"
    _constants, fields = get_types_from_msg(text, typename)[typename]
    return text, tuple(node for _, node in fields)


def _named_type(node: FieldNode) -> str | None:
    """The message type a field holds ('pkg/msg/Type'), through arrays and sequences; None for a base."""
    kind, detail = node
    if kind == Nodetype.NAME:
        return str(detail)
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return _named_type(detail[0])
    return None


def _field_types(package: str, name: str) -> list[tuple[str, str]]:
    """The message types of a type's fields (nested, not primitive), in field order, as (package, Type)."""
    named = (_named_type(node) for node in _parsed(package, name)[1])
    return [_split_datatype(t) for t in named if t is not None]


def message_definition(datatype: str) -> str:
    """The ros2msg schema text of a type: its .msg text plus every nested definition, depth first."""
    package, name = _split_datatype(datatype)
    main = _parsed(package, name)[0]
    seen: set[tuple[str, str]] = {(package, name)}
    sections: list[str] = []
    pending = _field_types(package, name)
    while pending:
        dep = pending.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        sections.append(f"{_SEPARATOR}\nMSG: {dep[0]}/{dep[1]}\n{_parsed(*dep)[0]}")
        pending.extend(_field_types(*dep))
    return "\n".join([main.rstrip("\n")] + [s.rstrip("\n") for s in sections]) + "\n"


def _schema_name(datatype: str) -> str:
    package, name = _split_datatype(datatype)
    return f"{package}/msg/{name}"


# ---------------------------------------------------------------------------------------------- sim time
_TIME_TYPES = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
_CLOCK = "rosgraph_msgs/msg/Clock"


def _first_field(package: str, name: str) -> FieldNode | None:
    fields = _parsed(package, name)[1]
    return fields[0] if fields else None


@lru_cache(maxsize=64)
def stamp_layout(datatype: str) -> str | None:
    """Where a type's time stamp sits: "first" (a Header or Time first field), "element" (an unbounded
    sequence whose elements start with one: tf2_msgs/TFMessage), or None (Float64, Twist... carry no
    time)."""
    first = _first_field(*_split_datatype(datatype))
    if first is None:
        return None
    kind, detail = first
    if kind == Nodetype.NAME:
        return "first" if detail in _TIME_TYPES else None
    if kind == Nodetype.SEQUENCE and detail[1] == 0 and detail[0][0] == Nodetype.NAME:
        inner = _first_field(*_split_datatype(str(detail[0][1])))
        stamped = inner is not None and inner[0] == Nodetype.NAME and inner[1] in _TIME_TYPES
        return "element" if stamped else None
    return None


def cdr_stamp_ns(datatype: str, cdr: bytes) -> int | None:
    """The stamp of a CDR-encoded message (nanoseconds), read in place; None when it has none."""
    layout = stamp_layout(datatype)
    # 4 bytes of encapsulation (byte 1: 1 = little endian), then sec (int32) and nanosec (uint32).
    offset = {"first": 4, "element": 8}.get(layout or "")
    if offset is None or len(cdr) < offset + 8:
        return None
    order = "<" if cdr[1] & 1 else ">"
    if layout == "element" and struct.unpack_from(order + "I", cdr, 4)[0] == 0:
        return None  # an empty array has no stamp
    sec, nanosec = struct.unpack_from(order + "iI", cdr, offset)
    return sec * 1_000_000_000 + nanosec


class SimTimeLog:
    """Log times in sim time: a message's own stamp, else the latest /clock (0 before the first)."""

    def __init__(self) -> None:
        self.now_ns = 0

    def log_time(self, datatype: str, cdr: bytes) -> int:
        """Log time (ns) of a message: its own header stamp, else the newest /clock seen."""
        stamp = cdr_stamp_ns(datatype, cdr)
        if stamp is None:
            return self.now_ns
        if datatype == _CLOCK:
            self.now_ns = stamp
        return stamp


# ---------------------------------------------------------------------------------------------- QoS
INFINITE_DURATION_NS = 2**63 - 1  # rmw's "infinite" deadline, lifespan and lease


def qos_profiles_yaml(profiles: Sequence[Mapping[str, Any]]) -> str:
    """rosbag2's `offered_qos_profiles` text (metadata version 9): one YAML mapping per publisher.

    A profile has history, reliability, durability, liveliness (policy names, any case), depth, and
    deadline_ns, lifespan_ns, liveliness_lease_duration_ns (nanoseconds; missing = infinite).
    """

    def duration(profile: Mapping[str, Any], key: str) -> list[str]:
        sec, nsec = divmod(int(profile.get(f"{key}_ns", INFINITE_DURATION_NS)), 1_000_000_000)
        return [f"  {key}:", f"    sec: {sec}", f"    nsec: {nsec}"]

    lines: list[str] = []
    for qos in profiles:
        liveliness = str(qos.get("liveliness", "automatic")).lower()
        lines += [
            f"- history: {str(qos['history']).lower()}",
            f"  depth: {int(qos['depth'])}",
            f"  reliability: {str(qos['reliability']).lower()}",
            f"  durability: {str(qos['durability']).lower()}",
            *duration(qos, "deadline"),
            *duration(qos, "lifespan"),
            f"  liveliness: {liveliness}",
            *duration(qos, "liveliness_lease_duration"),
            "  avoid_ros_namespace_conventions: false",
        ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- writing
class _WriteThrough:
    """Unbuffered file for McapWriter: it would wrap a raw file in a BufferedWriter it never flushes."""

    def __init__(self, raw: io.FileIO) -> None:
        self._raw = raw

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view.nbytes:  # raw writes may be partial
            written = self._raw.write(view)
            view = view[written:]
        return len(data)

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        self._raw.flush()


class EpisodeRecorder:
    """Writes one bag from CDR bytes (`rclpy.serialization.serialize_message`, or a raw subscription).

    Messages are stored exactly as they travelled on the wire, like rosbag2 does; the schema records and
    profile are those that mcap_ros2.writer.Writer writes, so its reader (and every ros2 tool) decodes them.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        metadata: dict[str, str] | None = None,
        environment_file: str | Path | None = None,
        chunk_bytes: int = DEFAULT_CHUNK_BYTES,
    ) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # Unbuffered: every finished chunk reaches the OS at once, so SIGKILL loses only the open chunk.
            self._file = open(self.path, "wb", buffering=0)  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise BagError(f"{self.path}: cannot create bag ({exc.strerror})") from exc
        # mcap's Writer takes any object with write/tell/flush; its annotation names only real files.
        sink = cast(IO[bytes], _WriteThrough(self._file))
        self._writer = McapWriter(sink, chunk_size=chunk_bytes, compression=CompressionType.NONE)
        self._writer.start(profile=Profile.ROS2, library=f"neatnav mcap-ros2-support/{mcap_ros2_version}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.message_count = 0
        episode_meta = dict(metadata or {})
        if environment_file is not None:
            env_path = Path(environment_file)
            data = env_path.read_bytes()
            suffix = env_path.suffix.lower() or ".json"
            media = "image/png" if suffix == ".png" else "application/json"
            self._writer.add_attachment(time.time_ns(), time.time_ns(), f"environment{suffix}", media, data)
            episode_meta.setdefault("environment_path", str(env_path.resolve()))
        self._writer.add_metadata(EPISODE_METADATA, {k: str(v) for k, v in episode_meta.items()})

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP metadata record `name` (values as strings)."""
        self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})

    def write(
        self,
        topic: str,
        datatype: str,
        cdr: bytes,
        log_time_ns: int | None = None,
        offered_qos_profiles: str = "",
    ) -> None:
        """Append one CDR-encoded message of `datatype` (pkg/msg/Type) on `topic`.

        `offered_qos_profiles` (`qos_profiles_yaml`) is stored with the topic's channel, on its first message.
        """
        channel_id = self._channels.get(topic)
        if channel_id is None:
            name = _schema_name(datatype)
            schema_id = self._schemas.get(name)
            if schema_id is None:
                text = message_definition(datatype).encode()
                schema_id = self._writer.register_schema(name, SchemaEncoding.ROS2, text)
                self._schemas[name] = schema_id
            channel_id = self._writer.register_channel(
                topic, MessageEncoding.CDR, schema_id, {"offered_qos_profiles": offered_qos_profiles}
            )
            self._channels[topic] = channel_id
        stamp = time.time_ns() if log_time_ns is None else int(log_time_ns)
        self._writer.add_message(
            channel_id, log_time=stamp, data=bytes(cdr), publish_time=stamp, sequence=self.message_count
        )
        self.message_count += 1

    def close(self) -> None:
        """Finish the file (summary and footer) and close it; a second call does nothing."""
        if self._file.closed:
            return
        self._writer.finish()
        self._file.close()

    def __enter__(self) -> EpisodeRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ---------------------------------------------------------------------------------------------- reading
@dataclass
class BagMessage:
    """One recorded message: topic, type, log time, the decoded message and its raw CDR bytes."""

    topic: str
    datatype: str  # pkg/msg/Type
    log_time_ns: int
    message: Any  # decoded by mcap-ros2-support (attribute access like rclpy messages)
    cdr: bytes = b""  # the message as recorded (for playback)


@dataclass
class EpisodeBag:
    """An episode bag read back: metadata, attachments, messages in log-time order, truncation flag."""

    path: Path
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, bytes] = field(default_factory=dict)
    messages: list[BagMessage] = field(default_factory=list)
    truncated: bool = False  # the file ends without a footer (recording killed)
    channels: dict[str, dict[str, str]] = field(default_factory=dict)  # topic -> channel metadata

    def latched(self, topic: str) -> bool:
        """Whether the topic was published transient-local (/tf_static, /map): replay it latched."""
        return "durability: transient_local" in self.channels.get(topic, {}).get("offered_qos_profiles", "")

    @property
    def episode(self) -> dict[str, str]:
        """The episode's metadata record (environment, controller, ...; empty if none)."""
        return self.metadata.get(EPISODE_METADATA, {})

    def topic(self, name: str) -> list[BagMessage]:
        """Messages of a topic, by full name or by its last part (`pose` matches `/bot0/pose`)."""
        return [m for m in self.messages if m.topic == name or m.topic.endswith("/" + name.lstrip("/"))]


class _FileBounded:
    """A read-only file whose read(n) never asks for more than what is left (n comes from the file), and
    which counts what it handed out (`consumed`: the reader's byte offset). Not an io.RawIOBase: mcap
    would put a read-ahead BufferedReader in front of it, and the count would run ahead of the records."""

    def __init__(self, raw: BinaryIO, size: int) -> None:
        self._raw, self._size, self._left = raw, size, size

    @property
    def consumed(self) -> int:
        """Bytes read so far."""
        return self._size - self._left

    def read(self, n: int = -1) -> bytes:
        data = self._raw.read(self._left if n < 0 else min(n, self._left))
        self._left -= len(data)
        return data


def _records(path: Path) -> Iterator[McapRecord]:
    """Records in file order, chunks opened; stops quietly where a killed recording ends.

    Every chunk's CRC (and the data section's, when the file is complete) is checked: a corrupt chunk
    raises BagError naming the file and the chunk's byte offset, instead of decoding garbage.
    """
    with open(path, "rb") as raw:
        # No record is longer than the file: a damaged length field must not allocate gigabytes.
        limit = max(os.fstat(raw.fileno()).st_size, 1)
        stream = _FileBounded(raw, limit)
        reader = StreamReader(  # mcap reads any object with read(); its annotation names files
            cast(IO[bytes], stream),
            skip_magic=False,
            emit_chunks=True,
            validate_crcs=True,
            record_size_limit=limit,
        )
        offset = 0
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except CRCValidationError as exc:
                raise BagError(f"{path}: corrupt data section ({exc}); the bag was damaged") from None
            if isinstance(record, Chunk):
                try:
                    yield from breakup_chunk(record, validate_crc=True)
                except CRCValidationError:
                    raise BagError(
                        f"{path}: chunk at byte {offset}: CRC mismatch, the chunk is corrupt "
                        "(refused rather than decoded)"
                    ) from None
            else:
                yield record
            offset = stream.consumed


def read_bag(path: str | Path, topics: Iterable[str] | None = None) -> EpisodeBag:
    """Read a bag linearly (works on finished and on truncated files) and decode every message."""
    bag_path = Path(path)
    if not bag_path.is_file():
        raise FileNotFoundError(f"{bag_path}: no such bag")
    wanted = set(topics) if topics is not None else None
    bag = EpisodeBag(path=bag_path, truncated=True)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    factory = DecoderFactory()
    decoders: dict[int, Callable[[bytes], Any]] = {}
    records = _records(bag_path)
    while True:
        try:
            record = next(records)
        except StopIteration:
            break
        except BagError:
            raise  # a corrupt chunk: never cut the bag short quietly
        except (McapError, EOFError, ValueError, OSError, struct.error, IndexError, KeyError) as exc:
            if not bag.messages and not schemas and not bag.metadata:
                raise BagError(f"{bag_path}: not a readable MCAP file ({exc})") from exc
            break  # a record cut by a kill: keep everything before it
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            bag.channels[record.topic] = dict(record.metadata)
        elif isinstance(record, Metadata):
            bag.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            bag.attachments[record.name] = bytes(record.data)
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise BagError(f"{bag_path}: message on unknown channel id {record.channel_id}")
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = schemas.get(channel.schema_id)
            if schema is None:
                raise BagError(
                    f"{bag_path}: channel {channel.topic} refers to unknown schema id {channel.schema_id}"
                )
            data = bytes(record.data)
            try:
                decoder = decoders.get(channel.schema_id)
                if decoder is None:
                    decoder = factory.decoder_for(channel.message_encoding, schema)
                    if decoder is None:
                        raise BagError(
                            f"{bag_path}: no decoder for {schema.name} ({channel.message_encoding})"
                        )
                    decoders[channel.schema_id] = decoder
                message = decoder(data)
            except BagError:
                raise
            except Exception as exc:  # noqa: BLE001 - the ros2 decoder raises many types on bad bytes
                raise BagError(
                    f"{bag_path}: message {len(bag.messages)} on {channel.topic} ({schema.name}) "
                    f"does not decode ({type(exc).__name__}: {exc})"
                ) from None
            bag.messages.append(BagMessage(channel.topic, schema.name, record.log_time, message, data))
        elif type(record).__name__ == "Footer":
            bag.truncated = False
    bag.messages.sort(key=lambda m: m.log_time_ns)
    return bag


def environment_from_bag(bag: EpisodeBag) -> Environment:
    """The recorded environment: from the attachment, else from the metadata path."""
    from footbot_sim.environment import load_environment

    for name, data in bag.attachments.items():
        if name.startswith("environment"):
            suffix = Path(name).suffix or ".json"
            with tempfile.TemporaryDirectory() as tmp:
                file = Path(tmp) / f"{bag.episode.get('env_name', 'environment')}{suffix}"
                file.write_bytes(data)
                return load_environment(file)
    recorded = bag.episode.get("environment_path")
    if recorded:
        return load_environment(recorded)
    raise BagError(f"{bag.path}: the bag carries no environment (no attachment, no environment_path)")
