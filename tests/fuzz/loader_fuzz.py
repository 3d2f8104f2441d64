"""The fuzz campaign of neatnav's file loaders (issue 15): cases, seeds, input strategies and the contract.

Each `LoaderCase` names a loader, its own error type and where its seed inputs come from (the real files
in ../shared, read at run time, or files our writers produce from them). Inputs are hypothesis
strategies: mutated seeds (byte and token edits, splices, truncations), structured variants (JSON
fields replaced by arbitrary JSON, TOML tables with arbitrary values, re-encoded PNG images and PNGs with
damaged but checksummed image data) and random bytes.

The contract (`check`): a loader returns a value or raises its own error type with a one-line message;
never another exception, never more than `TIME_LIMIT_S` CPU seconds (and `WALL_LIMIT_S` wall seconds),
never more than `MEMORY_LIMIT_BYTES` of extra resident memory. Used by tests/fuzz/test_fuzz_loaders.py
(a few hundred inputs per loader) and benchmarks/fuzz_loaders.py (10,000 or more).
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import resource
import struct
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import strategies as st

TIME_LIMIT_S = 1.0  # CPU seconds: the machine's load cannot make a loader look slow
WALL_LIMIT_S = 5.0  # and a generous wall-clock bound, for anything that waits instead of computing
MEMORY_LIMIT_BYTES = 1 << 30

# Tokens that break parsers: huge and special numbers, brackets, quotes, separators, NUL, non-ASCII.
INTERESTING = [
    b"0",
    b"-1",
    b"1",
    b"2147483648",
    b"9223372036854775808",
    b"18446744073709551616",
    b"1e309",
    b"-1e309",
    b"nan",
    b"inf",
    b"-inf",
    b"1e-320",
    b"0.0",
    b"-0",
    b"9" * 400,
    b"[",
    b"]",
    b"{",
    b"}",
    b'"',
    b",",
    b":",
    b"=",
    b"\x00",
    b"\xff\xfe",
    "\u00e9".encode(),
    b"\n",
    b"\r\n",
    b" ",
    b"#",
    b"[[",
    b"true",
    b"null",
]


class ContractViolation(AssertionError):
    """A loader broke the contract: another exception type, a multi-line message, too slow or too big."""


@dataclass(frozen=True)
class LoaderCase:
    """One loader under fuzz: `load(path)` must return or raise `error` (see the module docstring)."""

    name: str
    suffix: str
    load: Callable[[Path], Any]
    error: type[Exception]
    seeds: Callable[[Path, Path], list[bytes]]  # (shared dir, scratch dir) -> seed file contents
    structured: Callable[[list[bytes]], st.SearchStrategy[bytes]] | None = None


# ------------------------------------------------------------------------------------------- contract


def _rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux reports kB


def check(case: LoaderCase, path: Path, data: bytes, baseline_rss: int) -> str:
    """Write `data` to `path`, load it; 'ok' or 'refused', else raise ContractViolation."""
    path.write_bytes(data)
    began, began_cpu = time.perf_counter(), time.process_time()
    try:
        case.load(path)
        result = "ok"
    except case.error as exc:
        message = str(exc)
        if not message or "\n" in message or "\r" in message:
            raise ContractViolation(
                f"{case.name}: {type(exc).__name__} message is not one line: {message!r}"
            ) from exc
        result = "refused"
    except Exception as exc:  # noqa: BLE001 - the point: any other type breaks the contract
        raise ContractViolation(f"{case.name}: {type(exc).__name__}: {exc}") from exc
    cpu, elapsed = time.process_time() - began_cpu, time.perf_counter() - began
    if cpu > TIME_LIMIT_S or elapsed > WALL_LIMIT_S:
        raise ContractViolation(
            f"{case.name}: took {cpu:.2f} CPU s, {elapsed:.2f} s (limits {TIME_LIMIT_S}, {WALL_LIMIT_S})"
        )
    grown = _rss_bytes() - baseline_rss
    if grown > MEMORY_LIMIT_BYTES:
        raise ContractViolation(f"{case.name}: peak memory grew by {grown >> 20} MiB")
    return result


def baseline_rss() -> int:
    return _rss_bytes()


def warm_up(case: LoaderCase, path: Path, seeds: list[bytes]) -> None:
    """Load every seed once untimed (numba caches, lazy imports), then once more under the contract."""
    for data in seeds:
        path.write_bytes(data)
        with contextlib.suppress(case.error):
            case.load(path)
    for data in seeds:
        check(case, path, data, baseline_rss())


# ----------------------------------------------------------------------------------------- strategies


@st.composite
def mutated(draw: st.DrawFn, seeds: list[bytes]) -> bytes:
    """A seed with 1-6 random edits (bit flips, byte sets, inserts, deletes, repeats, splices, tokens)."""
    data = bytearray(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 6))):
        op = draw(
            st.sampled_from(("flip", "set", "insert", "delete", "repeat", "truncate", "splice", "token"))
        )
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "set" and data:
            data[at] = draw(st.integers(0, 255))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[at : at + draw(st.integers(1, 64))]
        elif op == "repeat":
            piece = data[at : at + draw(st.integers(1, 64))]
            data[at:at] = piece * draw(st.integers(1, 8))
        elif op == "truncate":
            del data[at:]
        elif op == "splice":
            other = draw(st.sampled_from(seeds))
            cut = draw(st.integers(0, len(other)))
            data[at:] = other[cut:]
        elif op == "token":
            data[at : at + draw(st.integers(0, 8))] = draw(st.sampled_from(INTERESTING))
    return bytes(data)


_SEPARATORS = re.compile(rb"([\s,]+)")


@st.composite
def token_edits(draw: st.DrawFn, seeds: list[bytes]) -> bytes:
    """A text seed with 1-4 tokens (between blanks and commas) replaced by interesting ones, or removed."""
    parts = _SEPARATORS.split(draw(st.sampled_from(seeds)))  # tokens at even indices, separators between
    for _ in range(draw(st.integers(1, 4))):
        at = 2 * draw(st.integers(0, (len(parts) - 1) // 2))
        parts[at] = draw(st.sampled_from([*INTERESTING, b""]))
    return b"".join(parts)


_JSON_SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.sampled_from([0, 1, -1, 3, 140, 2**31, 2**63, 10**10, 10**18])
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=12)
)
JSON_VALUES = st.recursive(
    _JSON_SCALARS,
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5),
    max_leaves=20,
)


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key/index path into a JSON value (lists longer than 8 contribute their first 8 items)."""
    out = [prefix]
    if isinstance(obj, dict):
        for key, value in obj.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(obj, list):
        for index, value in enumerate(obj[:8]):
            out += _paths(value, (*prefix, index))
    return out


@st.composite
def json_field_edits(draw: st.DrawFn, seeds: list[bytes]) -> bytes:
    """A JSON seed with 1-3 values (at any depth) replaced by arbitrary JSON, or deleted."""
    obj = json.loads(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(_paths(obj)))
        if not path:
            obj = draw(JSON_VALUES) if draw(st.integers(0, 9)) == 0 else obj
            continue
        parent = obj
        for key in path[:-1]:
            parent = parent[key]
        if draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(JSON_VALUES)
    return json.dumps(obj).encode()


def _png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    chunks, at = [], 8
    while at + 8 <= len(data):
        length = struct.unpack(">I", data[at : at + 4])[0]
        chunks.append((data[at + 4 : at + 8], data[at + 8 : at + 8 + length]))
        at += 12 + length
    return chunks


def png_bytes(chunks: list[tuple[bytes, bytes]]) -> bytes:
    """A PNG file of the given (type, payload) chunks, with correct lengths and CRCs."""
    body = b"".join(
        struct.pack(">I", len(p)) + kind + p + struct.pack(">I", zlib.crc32(kind + p)) for kind, p in chunks
    )
    return b"\x89PNG\r\n\x1a\n" + body


@st.composite
def png_variants(draw: st.DrawFn, seeds: list[bytes]) -> bytes:
    """Valid PNG encodings of random images, or a seed whose chunks are edited with CRCs kept valid."""
    if draw(st.booleans()):
        from PIL import Image

        height = draw(st.sampled_from([140, 140, 1, 2, 139, 141, 300]))
        width = draw(st.sampled_from([140, 140, 1, 3, 141, 256]))
        mode = draw(st.sampled_from(["L", "L", "L", "1", "P", "RGB", "LA", "I;16"]))
        fill = draw(st.sampled_from(["binary", "noise", "border"]))
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        if fill == "noise":
            image = rng.integers(0, 256, (height, width), dtype=np.uint8)
        else:
            image = np.where(rng.random((height, width)) < 0.1, 255, 0).astype(np.uint8)
            if fill == "border":
                image[:3, :] = image[-3:, :] = image[:, :3] = image[:, -3:] = 255
        buffer = io.BytesIO()
        Image.fromarray(image).convert(mode).save(buffer, format="PNG")
        return buffer.getvalue()
    chunks = _png_chunks(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(chunks) - 1))
        kind, payload = chunks[at]
        edit = draw(st.sampled_from(("bytes", "drop", "duplicate", "ihdr", "text")))
        if edit == "bytes" and payload:
            payload = bytearray(payload)
            payload[draw(st.integers(0, len(payload) - 1))] = draw(st.integers(0, 255))
            chunks[at] = (kind, bytes(payload))
        elif edit == "drop":
            del chunks[at]
            if not chunks:
                break
        elif edit == "duplicate":
            chunks.insert(at, chunks[at])
        elif edit == "ihdr":
            side_w = draw(st.sampled_from([0, 1, 140, 20000, 2**31 - 1]))
            side_h = draw(st.sampled_from([0, 1, 140, 20000, 2**31 - 1]))
            depth, colour = draw(st.sampled_from([(8, 0), (1, 0), (16, 0), (8, 2), (8, 3), (8, 6), (7, 9)]))
            chunks = [(b"IHDR", struct.pack(">IIBBBBB", side_w, side_h, depth, colour, 0, 0, 0))] + [
                c for c in chunks if c[0] != b"IHDR"
            ]
        elif edit == "text":
            chunks.insert(1, (b"tEXt", b"Comment\x00" + draw(st.binary(max_size=64))))
    return png_bytes(chunks)


@st.composite
def toml_tables(draw: st.DrawFn, keys: list[str]) -> bytes:
    """A TOML document: a [neat] table of known and unknown keys with arbitrary TOML values."""
    import tomli_w

    value = st.recursive(
        st.booleans() | st.integers(-(2**63), 2**63 - 1) | st.floats(allow_nan=True) | st.text(max_size=8),
        lambda inner: (
            st.lists(inner, max_size=3) | st.dictionaries(st.text(min_size=1, max_size=5), inner, max_size=3)
        ),
        max_leaves=6,
    )
    table = draw(st.dictionaries(st.sampled_from(keys) | st.text(min_size=1, max_size=8), value, max_size=6))
    document = {"neat": table} if draw(st.integers(0, 9)) else {draw(st.text(min_size=1, max_size=5)): table}
    try:
        return tomli_w.dumps(document).encode()
    except (TypeError, ValueError):  # a value TOML cannot spell (e.g. NaN in some positions)
        return b"[neat]\n"


def strategy(case: LoaderCase, seeds: list[bytes]) -> st.SearchStrategy[bytes]:
    """All inputs of one loader: mostly mutated seeds, plus structured variants and random bytes."""
    parts = [mutated(seeds), mutated(seeds), st.binary(max_size=512)]
    if case.structured is not None:
        parts += [case.structured(seeds), case.structured(seeds)]
    return st.one_of(*parts)


# --------------------------------------------------------------------------------------------- cases


def _environment_seeds(shared: Path, scratch: Path) -> list[bytes]:
    envs = shared / "datasets" / "kim209" / "envs"
    pngs = [envs / f"rand_env_{i}.png" for i in (1, 2, 3, 50, 209)]
    pngs += [shared / "datasets" / "training_set" / f"ts_{i}.png" for i in (1, 2, 100)]
    missing = [p for p in pngs if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"fuzz seeds missing from ../shared: {missing[0]}")
    return [p.read_bytes() for p in pngs]


def _environment_json_seeds(shared: Path, scratch: Path) -> list[bytes]:
    from footbot_sim.environment import empty_arena, load_environment, save_environment
    from footbot_sim.generator import generate_environment

    envs = [load_environment(shared / "datasets" / "kim209" / "envs" / f"rand_env_{i}.png") for i in (1, 7)]
    envs += [empty_arena(4.0), generate_environment(3, size_m=8.0)]
    out = []
    for env in envs:
        path = save_environment(env, scratch / f"seed_{env.name}.json")
        out.append(path.read_bytes())
    return out


def _genome_text_seeds(shared: Path, scratch: Path) -> list[bytes]:
    genomes = shared / "genomes"
    paths = [genomes / "bearing_neat_gru" / f"g{i}" for i in range(1, 6)]
    paths += [genomes / "no_bearing" / "g4", genomes / "start_genome_bearing"]
    return [p.read_bytes() for p in paths]


def _genome_json_seeds(shared: Path, scratch: Path) -> list[bytes]:
    from neatgru_controller.formats import genome_to_dict, parse_original

    return [
        json.dumps(genome_to_dict(parse_original(text.decode(), "seed")), indent=1).encode()
        for text in _genome_text_seeds(shared, scratch)
    ]


def _config_seeds(shared: Path, scratch: Path) -> list[bytes]:
    from neatgru_controller.config import DEFAULT_CONFIG_PATH, PRESETS

    return [DEFAULT_CONFIG_PATH.read_bytes()] + [c.to_toml().encode() for c in PRESETS.values()]


def _ne_seeds(shared: Path, scratch: Path) -> list[bytes]:
    from neatgru_controller.config import PRESETS, format_ne

    return [format_ne(c).encode() for c in PRESETS.values()]


def _trajectory_seeds(shared: Path, scratch: Path) -> list[bytes]:
    """Trajectories along the A* paths of real mazes (world metres), written by our writer."""
    from footbot_sim.astar import astar_path_px
    from footbot_sim.environment import load_environment
    from footbot_sim.trajectory import write_trajectory_csv

    out = []
    for i in (1, 2):
        env = load_environment(shared / "datasets" / "kim209" / "envs" / f"rand_env_{i}.png")
        cells = astar_path_px(env)[:60]
        xy = np.array([env.pixel_to_world(int(r), int(c)) for r, c in cells])
        out.append(write_trajectory_csv(scratch / f"seed_{i}.csv", xy).read_bytes())
    out.append(write_trajectory_csv(scratch / "seed_empty.csv", np.zeros((0, 2))).read_bytes())
    return out


def _bag_seeds(shared: Path, scratch: Path) -> list[bytes]:
    """Episode bags written by our recorder (odometry, strings, the kim maze attached), one cut short."""
    from evolution_manager.ros.bag import EpisodeRecorder
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    out = []
    for name, ticks, chunk in (("a", 30, 1024), ("b", 5, 1 << 20)):
        path = scratch / f"seed_{name}.mcap"
        env = shared / "datasets" / "kim209" / "envs" / "rand_env_1.png"
        with EpisodeRecorder(
            path, metadata={"env_name": "rand_env_1"}, environment_file=env, chunk_bytes=chunk
        ) as bag:
            for tick in range(ticks):
                odom = Odometry()
                odom.pose.pose.position.x = tick * 0.1
                bag.write("/bot0/odom", "nav_msgs/msg/Odometry", serialize_message(odom), tick)
                status = serialize_message(String(data=str(tick)))
                bag.write("/bot0/status", "std_msgs/msg/String", status, tick)
        out.append(path.read_bytes())
    out.append(out[0][: len(out[0]) * 2 // 3])  # a recording killed mid-episode
    return out


def _config_keys() -> list[str]:
    from neatgru_controller.config import Config

    return [*Config().to_dict(), "preset"]


def cases() -> list[LoaderCase]:
    """Every file loader: mazes, genomes, NEAT configs, trajectories and episode bags."""
    from evolution_manager.ros.bag import BagError, read_bag
    from footbot_sim.environment import EnvironmentFormatError, load_environment, load_json
    from footbot_sim.trajectory import TrajectoryFormatError, read_trajectory_csv
    from neatgru_controller.config import ConfigError, config_from_ne, load_config
    from neatgru_controller.formats import load_genome, read_json
    from neatgru_controller.genome import GenomeError

    return [
        LoaderCase(
            "maze_png", ".png", load_environment, EnvironmentFormatError, _environment_seeds, png_variants
        ),
        LoaderCase(
            "maze_json", ".json", load_json, EnvironmentFormatError, _environment_json_seeds, json_field_edits
        ),
        LoaderCase("genome_text", "", load_genome, GenomeError, _genome_text_seeds, token_edits),
        LoaderCase("genome_json", ".json", read_json, GenomeError, _genome_json_seeds, json_field_edits),
        LoaderCase(
            "config_toml",
            ".toml",
            load_config,
            ConfigError,
            _config_seeds,
            lambda seeds: toml_tables(_config_keys()),
        ),
        LoaderCase("config_ne", ".ne", config_from_ne, ConfigError, _ne_seeds, token_edits),
        LoaderCase(
            "trajectory_csv",
            ".csv",
            read_trajectory_csv,
            TrajectoryFormatError,
            _trajectory_seeds,
            token_edits,
        ),
        LoaderCase("mcap_bag", ".mcap", read_bag, BagError, _bag_seeds),
    ]
