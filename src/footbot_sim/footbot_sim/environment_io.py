"""Environment files: the original PNG format and neatnav's JSON format (reading, writing, field checks).

Original PNG (kim / training set): 140x140, 8-bit grey ("L"), exactly 0 = free and 255 = wall. Other grey
values are rejected (no silent thresholding). Origin (-7, -7), 0.1 m pixels, 0.2 m wall squares, robot at
(-5.5, -5.5) yaw 0, goal (4, 4), A* cells (20, 20) -> (110, 110).

neatnav JSON (``"format": "neatnav-environment", "version": 1``), keys::

    name            str
    size_px         [H, W]          pixel grid shape
    resolution_m    float > 0       pixel pitch
    origin_m        [x, y]          world (X, Y) of the centre of pixel (0, 0)
    wall_box_px     int >= 1        side of each wall square in pixels
    start           [x, y, yaw]     robot start pose (m, m, rad)
    goal            [x, y]          target position (m)
    astar_start_px  [r, c]          A* start cell
    astar_goal_px   [r, c]          A* goal cell
    grid            {"encoding": "rle-rows", "rows": [[n0, n1, ...], ...]}
    meta            object          free-form; the generator stores "generator": {"seed": .., params..}

``rle-rows``: one list per pixel row, run lengths that alternate free, wall, free, ... and always start with
a free run (which is 0 when the row starts with a wall); each list sums to W. It keeps files small and
readable in a diff, unlike a base64 PNG.

Limits: a PNG over `MAX_PNG_BYTES`, or whose header declares a size other than 140x140, is refused before
any pixel is decoded; a JSON file over `MAX_JSON_BYTES`, or one whose `size_px` exceeds the grid limits of
`footbot_sim.environment_model` (4096 px a side, 2048 x 2048 px in all), is refused before the grid is
allocated.

Import these names from `footbot_sim.environment`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from footbot_sim.environment_model import (
    KIM_ORIGIN_M,
    KIM_RESOLUTION_M,
    KIM_SIZE_PX,
    KIM_WALL_BOX_PX,
    Environment,
    EnvironmentFormatError,
    check_geometry,
    check_grid_size,
    validate_environment,
)

FORMAT_NAME = "neatnav-environment"
FORMAT_VERSION = 1
MAX_PNG_BYTES = 1 << 20  # an original 140x140 PNG is a few kB
MAX_JSON_BYTES = 64 << 20  # a 2048 x 2048 grid of single-pixel runs is about 17 MB
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _existing_file(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such environment file")
    return path


# ----------------------------------------------------------------------------------------------------
# original PNG


def _check_file_size(path: Path, limit: int, what: str) -> None:
    size = path.stat().st_size
    if size > limit:
        raise EnvironmentFormatError(f"{path}: {size} bytes, larger than the {limit}-byte limit for {what}")


def _png_header_size(path: Path) -> tuple[int, int] | None:
    """(width, height) from the IHDR chunk of a PNG, or None when the file does not start like a PNG."""
    with path.open("rb") as handle:
        head = handle.read(24)
    if len(head) < 24 or not head.startswith(_PNG_SIGNATURE) or head[12:16] != b"IHDR":
        return None
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def load_png(path: str | Path, *, validate: bool = True) -> Environment:
    """Read an original 140x140 grey PNG (0 free / 255 wall) with the kim poses.

    The file size and the declared image size are checked before Pillow decodes anything.
    """
    from PIL import Image  # Pillow only when a PNG is read

    path = _existing_file(path)
    _check_file_size(path, MAX_PNG_BYTES, "an original PNG")
    declared = _png_header_size(path)
    if declared is not None and declared != (KIM_SIZE_PX, KIM_SIZE_PX):
        raise EnvironmentFormatError(
            f"{path}: image is {declared[0]}x{declared[1]} px, the original format is "
            f"{KIM_SIZE_PX}x{KIM_SIZE_PX}"
        )
    try:
        with Image.open(path) as image:
            mode, size = image.mode, image.size
            if size != (KIM_SIZE_PX, KIM_SIZE_PX):
                raise EnvironmentFormatError(
                    f"{path}: image is {size[0]}x{size[1]} px, the original format is "
                    f"{KIM_SIZE_PX}x{KIM_SIZE_PX}"
                )
            data = np.array(image)
    except EnvironmentFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 - a damaged file makes Pillow raise many types; name it
        problem = " ".join(str(exc).split()) or type(exc).__name__
        raise EnvironmentFormatError(f"{path}: not a readable image ({problem})") from None
    if mode != "L":
        raise EnvironmentFormatError(f"{path}: image mode {mode!r}, expected 8-bit grey ('L')")
    if data.shape != (KIM_SIZE_PX, KIM_SIZE_PX):
        raise EnvironmentFormatError(f"{path}: decoded pixel array has shape {data.shape}, expected 2-D grey")
    bad = (data != 0) & (data != 255)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        raise EnvironmentFormatError(
            f"{path}: {int(bad.sum())} pixels are neither 0 (free) nor 255 (wall), first at row {r}, "
            f"column {c} (value {int(data[r, c])})"
        )
    env = Environment(pixels=(data == 255).astype(np.uint8), name=path.stem, meta={"source": str(path)})
    return validate_environment(env, str(path)) if validate else env


# ----------------------------------------------------------------------------------------------------
# neatnav JSON


def encode_rle_rows(pixels: np.ndarray) -> list[list[int]]:
    """The `rle-rows` encoding of a wall grid: per row, alternating free / wall run lengths, free first."""
    return [_rle_row(row) for row in pixels]


def _rle_row(row: np.ndarray) -> list[int]:
    change = np.flatnonzero(np.diff(row.astype(np.int8)) != 0) + 1
    bounds = np.concatenate(([0], change, [row.size]))
    runs = np.diff(bounds).tolist()
    if row.size and row[0]:
        runs.insert(0, 0)  # rows always start with a (possibly empty) free run
    return runs


def decode_rle_rows(rows: Any, width: int, source: str, height: int | None = None) -> np.ndarray:
    """The uint8 [H, width] grid of `rle-rows` lists; `height` (when given) is checked before allocating."""
    if not isinstance(rows, list):
        raise EnvironmentFormatError(f"{source}: field 'grid.rows' must be a list of run-length lists")
    if height is not None and len(rows) != height:
        raise EnvironmentFormatError(
            f"{source}: field 'grid.rows' has {len(rows)} rows, 'size_px' says {height}"
        )
    check_grid_size(max(len(rows), 3), width, source)
    out = np.zeros((len(rows), width), dtype=np.uint8)
    for i, runs in enumerate(rows):
        if not isinstance(runs, list) or not all(_integer(n) for n in runs):
            raise EnvironmentFormatError(f"{source}: field 'grid.rows[{i}]' must be a list of integers")
        if len(runs) > width + 1:
            raise EnvironmentFormatError(
                f"{source}: field 'grid.rows[{i}]' has {len(runs)} runs, more than a {width}-pixel row holds"
            )
        if any(n < 0 for n in runs):
            raise EnvironmentFormatError(f"{source}: field 'grid.rows[{i}]' has a negative run length")
        if sum(runs) != width:
            raise EnvironmentFormatError(
                f"{source}: field 'grid.rows[{i}]' runs sum to {sum(runs)}, expected {width} (size_px)"
            )
        pos = 0
        for k, n in enumerate(runs):
            if k % 2 == 1:
                out[i, pos : pos + n] = 1
            pos += n
    return out


def environment_to_dict(env: Environment) -> dict[str, Any]:
    """The neatnav JSON document of `env` (format name and version, geometry, poses, RLE grid, meta)."""
    h, w = env.shape
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "name": env.name,
        "size_px": [h, w],
        "resolution_m": float(env.resolution_m),
        "origin_m": [float(v) for v in env.origin_m],
        "wall_box_px": int(env.wall_box_px),
        "start": [float(v) for v in env.start],
        "goal": [float(v) for v in env.goal],
        "astar_start_px": [int(v) for v in env.astar_start_px],
        "astar_goal_px": [int(v) for v in env.astar_goal_px],
        "grid": {"encoding": "rle-rows", "rows": encode_rle_rows(env.pixels)},
        "meta": env.meta,
    }


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _number(value: Any) -> TypeGuard[int | float]:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer beyond the float range
        return False


def _list_field(
    data: dict[str, Any], key: str, count: int, source: str, is_item: Callable[[Any], bool], items: str
) -> list[Any]:
    value = data.get(key)
    if not isinstance(value, list) or len(value) != count or not all(is_item(v) for v in value):
        raise EnvironmentFormatError(
            f"{source}: field '{key}' must be a list of {count} {items}, got {_short(value)}"
        )
    return value


def _short(value: Any, limit: int = 60) -> str:
    """repr() cut to one short line, for error messages about arbitrary JSON values."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _numbers(data: dict[str, Any], key: str, count: int, source: str) -> list[float]:
    return [float(v) for v in _list_field(data, key, count, source, _number, "finite numbers")]


def _ints(data: dict[str, Any], key: str, count: int, source: str) -> list[int]:
    return [int(v) for v in _list_field(data, key, count, source, _integer, "integers")]


def environment_from_dict(data: Any, source: str = "<json>", *, validate: bool = True) -> Environment:
    """Build an Environment from the JSON object, checking each field (hand-written schema)."""
    if not isinstance(data, dict):
        raise EnvironmentFormatError(f"{source}: top level must be a JSON object")
    if data.get("format") != FORMAT_NAME:
        raise EnvironmentFormatError(
            f"{source}: field 'format' must be {FORMAT_NAME!r}, got {_short(data.get('format'))}"
        )
    if data.get("version") != FORMAT_VERSION:
        raise EnvironmentFormatError(
            f"{source}: field 'version' is {_short(data.get('version'))}, this reader supports "
            f"{FORMAT_VERSION}"
        )
    name = data.get("name", "")
    if not isinstance(name, str):
        raise EnvironmentFormatError(f"{source}: field 'name' must be a string")
    h, w = _ints(data, "size_px", 2, source)
    check_grid_size(h, w, f"{source}: field 'size_px'")
    resolution = data.get("resolution_m")
    if not _number(resolution) or resolution <= 0:
        raise EnvironmentFormatError(
            f"{source}: field 'resolution_m' must be a positive number, got {_short(resolution)}"
        )
    origin = _numbers(data, "origin_m", 2, source)
    box = data.get("wall_box_px")
    if not isinstance(box, int) or isinstance(box, bool) or box < 1:
        raise EnvironmentFormatError(
            f"{source}: field 'wall_box_px' must be an integer >= 1, got {_short(box)}"
        )
    check_geometry(float(resolution), origin, box, source)
    start = _numbers(data, "start", 3, source)
    goal = _numbers(data, "goal", 2, source)
    astar_start = _ints(data, "astar_start_px", 2, source)
    astar_goal = _ints(data, "astar_goal_px", 2, source)
    grid = data.get("grid")
    if not isinstance(grid, dict) or grid.get("encoding") != "rle-rows":
        raise EnvironmentFormatError(
            f'{source}: field \'grid\' must be an object with "encoding": "rle-rows"'
        )
    pixels = decode_rle_rows(grid.get("rows"), w, source, height=h)
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise EnvironmentFormatError(f"{source}: field 'meta' must be an object")
    env = Environment(
        pixels=pixels,
        resolution_m=float(resolution),
        origin_m=(origin[0], origin[1]),
        wall_box_px=box,
        start=(start[0], start[1], start[2]),
        goal=(goal[0], goal[1]),
        name=name,
        meta=dict(meta),
        astar_start_px=(astar_start[0], astar_start[1]),
        astar_goal_px=(astar_goal[0], astar_goal[1]),
    )
    return validate_environment(env, source) if validate else env


def save_png(env: Environment, path: str | Path) -> Path:
    """Write the original PNG format (only for the kim geometry: 140x140, 0.1 m, origin -7, 0.2 m boxes)."""
    from PIL import Image

    path = Path(path)
    kim = (
        env.shape == (KIM_SIZE_PX, KIM_SIZE_PX)
        and env.resolution_m == KIM_RESOLUTION_M
        and tuple(env.origin_m) == KIM_ORIGIN_M
        and env.wall_box_px == KIM_WALL_BOX_PX
    )
    if not kim:
        raise EnvironmentFormatError(
            f"{path}: the original PNG format holds only 140x140 environments with origin (-7, -7), "
            f"0.1 m pixels and 0.2 m wall squares; {env.name!r} is {env.shape[0]}x{env.shape[1]}: "
            "save it as .json"
        )
    Image.fromarray((env.pixels * 255).astype(np.uint8)).save(path)  # 2-D uint8 -> mode "L"
    return path


def save_environment(env: Environment, path: str | Path) -> Path:
    """Write our JSON format (one top-level key per line, one line per pixel row), or the PNG for *.png."""
    path = Path(path)
    if path.suffix.lower() == ".png":
        return save_png(env, path)
    data = environment_to_dict(env)
    rows = data["grid"]["rows"]
    lines = []
    for key, value in data.items():
        if key == "grid":
            rows_text = ",\n".join("  " + json.dumps(r, separators=(",", ":")) for r in rows)
            lines.append(f' "grid": {{"encoding": "rle-rows", "rows": [\n{rows_text}\n ]}}')
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    path.write_text("{\n" + ",\n".join(lines) + "\n}\n")
    return path


def load_json(path: str | Path, *, validate: bool = True) -> Environment:
    """Read a neatnav JSON environment (validated unless `validate=False`).

    EnvironmentFormatError, naming the file, when it is not UTF-8 JSON or not a valid environment.
    """
    path = _existing_file(path)
    _check_file_size(path, MAX_JSON_BYTES, "an environment JSON file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise EnvironmentFormatError(f"{path}: not a UTF-8 text JSON file") from None
    except json.JSONDecodeError as exc:
        raise EnvironmentFormatError(
            f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise EnvironmentFormatError(f"{path}: invalid JSON: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer literal longer than Python converts
        raise EnvironmentFormatError(f"{path}: invalid JSON: {exc}") from None
    return environment_from_dict(data, str(path), validate=validate)


def load_environment(path: str | Path, *, validate: bool = True) -> Environment:
    """Read our JSON format or an original PNG (sniffed by content, not by extension)."""
    path = _existing_file(path)
    with path.open("rb") as handle:
        head = handle.read(8)
    if head.startswith(b"\x89PNG"):
        return load_png(path, validate=validate)
    if head.lstrip()[:1] == b"{":
        return load_json(path, validate=validate)
    if path.suffix.lower() == ".json":
        return load_json(path, validate=validate)
    return load_png(path, validate=validate)  # lets Pillow say what the file is not


def load_environments(paths: Sequence[str | Path]) -> list[Environment]:
    """`load_environment` on each path, in order."""
    return [load_environment(p) for p in paths]
