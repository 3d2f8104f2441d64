"""Indoor environments: the `Environment` dataclass, the original PNG loader and neatnav's JSON format.

Geometry (facts §5): pixel (row r, column c) is the square of side `wall_box_px * resolution_m` centred on
world X = origin_x + r * resolution_m, Y = origin_y + c * resolution_m. Rows map to X (a transpose, no flip).
Everything outside the pixel grid counts as solid.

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
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from footbot_sim.constants import BODY_RADIUS_M

FORMAT_NAME = "neatnav-environment"
FORMAT_VERSION = 1

KIM_SIZE_PX = 140
KIM_RESOLUTION_M = 0.1
KIM_ORIGIN_M = (-7.0, -7.0)
KIM_WALL_BOX_PX = 2
KIM_START = (-5.5, -5.5, 0.0)
KIM_GOAL = (4.0, 4.0)
KIM_ASTAR_START_PX = (20, 20)
KIM_ASTAR_GOAL_PX = (110, 110)


class EnvironmentFormatError(ValueError):
    """Malformed or invalid environment file / parameters (a ValueError, so the CLI prints one line)."""


@dataclass(frozen=True, eq=False)
class Environment:
    """One static indoor environment: a wall-pixel grid plus start pose, goal and A* cells."""

    pixels: np.ndarray  # uint8 [H, W], 1 = wall, 0 = free; read-only
    resolution_m: float = KIM_RESOLUTION_M
    origin_m: tuple[float, float] = KIM_ORIGIN_M
    wall_box_px: int = KIM_WALL_BOX_PX
    start: tuple[float, float, float] = KIM_START
    goal: tuple[float, float] = KIM_GOAL
    name: str = ""
    meta: dict[str, Any] = field(default_factory=dict)
    astar_start_px: tuple[int, int] = KIM_ASTAR_START_PX
    astar_goal_px: tuple[int, int] = KIM_ASTAR_GOAL_PX

    def __post_init__(self) -> None:
        pixels = np.asarray(self.pixels)
        if pixels.flags.writeable or pixels.dtype != np.uint8 or not pixels.flags.c_contiguous:
            # A private read-only copy: frozen means frozen (engines cache geometry derived from it).
            pixels = np.array(pixels, dtype=np.uint8, order="C")
            pixels.setflags(write=False)
        object.__setattr__(self, "pixels", pixels)

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.pixels.shape[0]), int(self.pixels.shape[1])

    @property
    def wall_half_m(self) -> float:
        """Half side of one wall square."""
        return 0.5 * self.wall_box_px * self.resolution_m

    def pixel_to_world(self, row: float, col: float) -> tuple[float, float]:
        return (self.origin_m[0] + row * self.resolution_m, self.origin_m[1] + col * self.resolution_m)

    def world_to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """The pixel whose centre is nearest to world (x, y) (may lie outside the grid)."""
        return (
            int(math.floor((x - self.origin_m[0]) / self.resolution_m + 0.5)),
            int(math.floor((y - self.origin_m[1]) / self.resolution_m + 0.5)),
        )

    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the pixel grid's area (pixel squares of side resolution)."""
        h, w = self.shape
        half = 0.5 * self.resolution_m
        return (
            self.origin_m[0] - half,
            self.origin_m[0] + (h - 1) * self.resolution_m + half,
            self.origin_m[1] - half,
            self.origin_m[1] + (w - 1) * self.resolution_m + half,
        )

    def disc_hits_wall(self, x: float, y: float, radius: float = BODY_RADIUS_M) -> bool:
        """True when a disc at (x, y) overlaps a wall square or leaves the grid (outside is solid)."""
        x_min, x_max, y_min, y_max = self.extent_m()
        if x - radius < x_min or x + radius > x_max or y - radius < y_min or y + radius > y_max:
            return True
        reach = radius + self.wall_half_m
        r0, c0 = self.world_to_pixel(x - reach, y - reach)
        r1, c1 = self.world_to_pixel(x + reach, y + reach)
        h, w = self.shape
        r0, c0, r1, c1 = max(r0 - 1, 0), max(c0 - 1, 0), min(r1 + 1, h - 1), min(c1 + 1, w - 1)
        rows, cols = np.nonzero(self.pixels[r0 : r1 + 1, c0 : c1 + 1])
        if rows.size == 0:
            return False
        cx = self.origin_m[0] + (rows + r0) * self.resolution_m
        cy = self.origin_m[1] + (cols + c0) * self.resolution_m
        # Distance from the disc centre to each square (0 inside it).
        dx = np.maximum(np.abs(x - cx) - self.wall_half_m, 0.0)
        dy = np.maximum(np.abs(y - cy) - self.wall_half_m, 0.0)
        return bool(np.any(dx * dx + dy * dy < radius * radius))


# ----------------------------------------------------------------------------------------------------
# validation


def reachable(pixels: np.ndarray, start_px: tuple[int, int], goal_px: tuple[int, int]) -> bool:
    """Whether free pixels connect start and goal 8-connectedly (the A* move set)."""
    free = pixels == 0
    if not (free[start_px] and free[goal_px]):
        return False
    reach = np.zeros_like(free)
    reach[start_px] = True
    # Constrained dilation until the front stops growing: ~ path-length iterations of cheap array ops.
    while not reach[goal_px]:
        grown = reach.copy()
        grown[1:, :] |= reach[:-1, :]
        grown[:-1, :] |= reach[1:, :]
        g2 = grown.copy()
        g2[:, 1:] |= grown[:, :-1]
        g2[:, :-1] |= grown[:, 1:]
        g2 &= free
        if np.array_equal(g2, reach):
            return False
        reach = g2
    return True


def validate_environment(env: Environment, source: str = "<environment>") -> Environment:
    """Check the poses and the goal's reachability; raises EnvironmentFormatError naming `source`."""
    h, w = env.shape
    if env.pixels.ndim != 2 or h < 3 or w < 3:
        raise EnvironmentFormatError(
            f"{source}: pixel grid must be 2-D and at least 3x3, got {env.pixels.shape}"
        )
    if not np.all((env.pixels == 0) | (env.pixels == 1)):
        raise EnvironmentFormatError(f"{source}: pixel grid must hold only 0 (free) and 1 (wall)")
    sx, sy, _ = env.start
    if env.disc_hits_wall(sx, sy):
        raise EnvironmentFormatError(
            f"{source}: start ({sx:g}, {sy:g}) is inside a wall (robot disc radius {BODY_RADIUS_M} m "
            "overlaps a wall square or the grid edge)"
        )
    gx, gy = env.goal
    if env.disc_hits_wall(gx, gy):
        raise EnvironmentFormatError(
            f"{source}: goal ({gx:g}, {gy:g}) is inside a wall (robot disc radius {BODY_RADIUS_M} m "
            "overlaps a wall square or the grid edge)"
        )
    for label, cell in (("astar_start_px", env.astar_start_px), ("astar_goal_px", env.astar_goal_px)):
        r, c = cell
        if not (0 <= r < h and 0 <= c < w):
            raise EnvironmentFormatError(f"{source}: {label} {list(cell)} is outside the {h}x{w} grid")
        if env.pixels[r, c]:
            raise EnvironmentFormatError(f"{source}: {label} {list(cell)} is a wall pixel")
    if not reachable(env.pixels, env.astar_start_px, env.astar_goal_px):
        raise EnvironmentFormatError(
            f"{source}: goal unreachable: no 8-connected free pixel path from A* start "
            f"{list(env.astar_start_px)} to A* goal {list(env.astar_goal_px)}"
        )
    return env


# ----------------------------------------------------------------------------------------------------
# original PNG


def load_png(path: str | Path, *, validate: bool = True) -> Environment:
    """Read an original 140x140 grey PNG (0 free / 255 wall) with the kim poses."""
    from PIL import Image, UnidentifiedImageError  # Pillow only when a PNG is read

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such environment file")
    try:
        with Image.open(path) as image:
            mode, size = image.mode, image.size
            data = np.array(image)
    except (UnidentifiedImageError, OSError) as exc:
        raise EnvironmentFormatError(f"{path}: not a readable image ({exc})") from None
    if mode != "L":
        raise EnvironmentFormatError(f"{path}: image mode {mode!r}, expected 8-bit grey ('L')")
    if size != (KIM_SIZE_PX, KIM_SIZE_PX):
        raise EnvironmentFormatError(
            f"{path}: image is {size[0]}x{size[1]} px, the original format is {KIM_SIZE_PX}x{KIM_SIZE_PX}"
        )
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
    return [_rle_row(row) for row in pixels]


def _rle_row(row: np.ndarray) -> list[int]:
    change = np.flatnonzero(np.diff(row.astype(np.int8)) != 0) + 1
    bounds = np.concatenate(([0], change, [row.size]))
    runs = np.diff(bounds).tolist()
    if row.size and row[0]:
        runs.insert(0, 0)  # rows always start with a (possibly empty) free run
    return runs


def decode_rle_rows(rows: Any, width: int, source: str) -> np.ndarray:
    if not isinstance(rows, list):
        raise EnvironmentFormatError(f"{source}: field 'grid.rows' must be a list of run-length lists")
    out = np.zeros((len(rows), width), dtype=np.uint8)
    for i, runs in enumerate(rows):
        if not isinstance(runs, list) or not all(_integer(n) for n in runs):
            raise EnvironmentFormatError(f"{source}: field 'grid.rows[{i}]' must be a list of integers")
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


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _numbers(data: dict[str, Any], key: str, count: int, source: str) -> list[float]:
    value = data.get(key)
    if not isinstance(value, list) or len(value) != count or not all(_number(v) for v in value):
        raise EnvironmentFormatError(
            f"{source}: field '{key}' must be a list of {count} finite numbers, got {value!r}"
        )
    return [float(v) for v in value]


def _ints(data: dict[str, Any], key: str, count: int, source: str) -> list[int]:
    value = data.get(key)
    if not isinstance(value, list) or len(value) != count or not all(_integer(v) for v in value):
        raise EnvironmentFormatError(
            f"{source}: field '{key}' must be a list of {count} integers, got {value!r}"
        )
    return [int(v) for v in value]


def environment_from_dict(data: Any, source: str = "<json>", *, validate: bool = True) -> Environment:
    """Build an Environment from the JSON object, checking each field (hand-written schema)."""
    if not isinstance(data, dict):
        raise EnvironmentFormatError(f"{source}: top level must be a JSON object")
    if data.get("format") != FORMAT_NAME:
        raise EnvironmentFormatError(
            f"{source}: field 'format' must be {FORMAT_NAME!r}, got {data.get('format')!r}"
        )
    if data.get("version") != FORMAT_VERSION:
        raise EnvironmentFormatError(
            f"{source}: field 'version' is {data.get('version')!r}, this reader supports {FORMAT_VERSION}"
        )
    name = data.get("name", "")
    if not isinstance(name, str):
        raise EnvironmentFormatError(f"{source}: field 'name' must be a string")
    h, w = _ints(data, "size_px", 2, source)
    if h < 3 or w < 3:
        raise EnvironmentFormatError(f"{source}: field 'size_px' must be at least [3, 3], got {[h, w]}")
    resolution = data.get("resolution_m")
    if not _number(resolution) or resolution <= 0:
        raise EnvironmentFormatError(
            f"{source}: field 'resolution_m' must be a positive number, got {resolution!r}"
        )
    origin = _numbers(data, "origin_m", 2, source)
    box = data.get("wall_box_px")
    if not isinstance(box, int) or isinstance(box, bool) or box < 1:
        raise EnvironmentFormatError(f"{source}: field 'wall_box_px' must be an integer >= 1, got {box!r}")
    start = _numbers(data, "start", 3, source)
    goal = _numbers(data, "goal", 2, source)
    astar_start = _ints(data, "astar_start_px", 2, source)
    astar_goal = _ints(data, "astar_goal_px", 2, source)
    grid = data.get("grid")
    if not isinstance(grid, dict) or grid.get("encoding") != "rle-rows":
        raise EnvironmentFormatError(
            f"{source}: field 'grid' must be an object with \"encoding\": \"rle-rows\""
        )
    pixels = decode_rle_rows(grid.get("rows"), w, source)
    if pixels.shape[0] != h:
        raise EnvironmentFormatError(
            f"{source}: field 'grid.rows' has {pixels.shape[0]} rows, 'size_px' says {h}"
        )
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
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such environment file")
    try:
        data = json.loads(path.read_text())
    except UnicodeDecodeError:
        raise EnvironmentFormatError(f"{path}: not a text JSON file") from None
    except json.JSONDecodeError as exc:
        raise EnvironmentFormatError(
            f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    return environment_from_dict(data, str(path), validate=validate)


def load_environment(path: str | Path, *, validate: bool = True) -> Environment:
    """Read our JSON format or an original PNG (sniffed by content, not by extension)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such environment file")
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
    return [load_environment(p) for p in paths]


# ----------------------------------------------------------------------------------------------------
# built-in environments


def empty_arena(size_m: float = 10.0) -> Environment:
    """The no-bearing arena (facts §4): square of side size_m, 0.1 m walls centred at ±size/2, no inner walls.

    Start (-2.5, -2.5) yaw 0 and target (4, 4) as in `no_walls_10.argos` (for size 10).
    """
    resolution = 0.1
    n = int(round(size_m / resolution)) + 1  # pixel centres on both walls at ±size/2
    if n < 3 or abs((n - 1) * resolution - size_m) > 1e-9:
        raise EnvironmentFormatError(
            f"empty_arena: size_m must be a positive multiple of 0.1 m, got {size_m!r}"
        )
    pixels = np.zeros((n, n), dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
    half = size_m / 2.0
    start = (-2.5 * size_m / 10.0, -2.5 * size_m / 10.0, 0.0)
    goal = (4.0 * size_m / 10.0, 4.0 * size_m / 10.0)
    env = Environment(
        pixels=pixels,
        resolution_m=resolution,
        origin_m=(-half, -half),
        wall_box_px=1,
        start=start,
        goal=goal,
        name=f"arena_{size_m:g}m",
        meta={"kind": "empty_arena", "size_m": float(size_m)},
        astar_start_px=_nearest_px(start[:2], -half, resolution),
        astar_goal_px=_nearest_px(goal, -half, resolution),
    )
    return validate_environment(env, env.name)


def _nearest_px(xy: Sequence[float], origin: float, resolution: float) -> tuple[int, int]:
    return (int(round((xy[0] - origin) / resolution)), int(round((xy[1] - origin) / resolution)))


def generate_environment(seed: int, size_m: float = 14.0) -> Environment:
    """A procedurally generated environment (see `footbot_sim.generator`)."""
    from footbot_sim.generator import generate_environment as _generate

    return _generate(seed, size_m=size_m)
