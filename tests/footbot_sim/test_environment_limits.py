"""Issue 15 items 7, 10, 11, 12: honest maze validation, size limits and bounded generation.

Each test here failed before the fix: unsolvable mazes passed validation, A* crossed diagonal walls, a
20000^2 PNG raised DecompressionBombError, a huge `size_px` raised MemoryError, validation of large grids
grew cubically, and the generator accepted any size.
"""

from __future__ import annotations

import json
import struct
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.astar import astar_m, astar_original_m
from footbot_sim.environment import (
    Environment,
    EnvironmentFormatError,
    environment_to_dict,
    load_environment,
    save_environment,
    validate_environment,
)
from footbot_sim.environment_io import MAX_PNG_BYTES
from footbot_sim.environment_model import MAX_GRID_CELLS
from footbot_sim.generator import MAX_SIZE_M, GeneratorParams, generate_environment, generate_pixels
from test_environment import _bordered
from test_environment import _write_png as _png

# ------------------------------------------------------------------------------------- item 7: solvable


def test_solid_diagonal_wall_is_refused_and_astar_does_not_cross_it(tmp_path: Path) -> None:
    image = _bordered()
    for k in range(140):
        image[k, 139 - k] = 255  # one-pixel anti-diagonal: pixels touch only at their corners
    path = _png(tmp_path / "diagonal.png", image)
    with pytest.raises(EnvironmentFormatError, match=r"diagonal.png: goal unreachable"):
        load_environment(path)
    env = load_environment(path, validate=False)
    for length in (astar_original_m, astar_m):
        with pytest.raises(ValueError, match="goal unreachable"):
            length(env)


def test_one_pixel_gap_is_physically_closed(tmp_path: Path) -> None:
    # With 0.2 m wall squares on 0.1 m pixels, a one-pixel gap in a wall is no gap at all.
    image = _bordered()
    image[70, :] = 255
    image[70, 70] = 0
    path = _png(tmp_path / "gap1.png", image)
    env = load_environment(path, validate=False)
    assert astar_original_m(env) > 0  # the pixel path exists ...
    with pytest.raises(EnvironmentFormatError, match=r"gap1.png: goal unreachable: no path for the robot"):
        load_environment(path)  # ... the robot's disc does not fit through
    image[70, 66:75] = 0  # a 9-pixel gap: 0.7 m of free width between the wall squares
    load_environment(_png(tmp_path / "gap9.png", image))


def test_narrowest_open_gap_passes() -> None:
    # wall_box_px = 1: a gap of 2 free pixels is 0.2 m wide, enough for the 0.17 m disc; 1 pixel is not.
    pixels = np.zeros((41, 41), dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
    pixels[20, :] = 1
    pixels[20, 10:12] = 0
    kw = dict(
        origin_m=(0.0, 0.0),
        wall_box_px=1,
        start=(1.0, 1.0, 0.0),
        goal=(3.0, 3.0),
        astar_start_px=(10, 10),
        astar_goal_px=(30, 30),
    )
    validate_environment(Environment(pixels=pixels, **kw), "two")
    pixels[20, 11] = 1
    with pytest.raises(EnvironmentFormatError, match="one: goal unreachable: no path for the robot"):
        validate_environment(Environment(pixels=pixels, **kw), "one")


def test_goal_cut_off_from_the_world_start(tmp_path: Path) -> None:
    # A ring around the robot's start pixel (15, 15); the A* cells (20, 20) -> (110, 110) stay connected.
    image = _bordered()
    image[11, 11:20] = image[19, 11:20] = image[11:20, 11] = image[11:20, 19] = 255
    path = _png(tmp_path / "caged.png", image)
    assert astar_original_m(load_environment(path, validate=False)) > 0
    with pytest.raises(EnvironmentFormatError, match=r"caged.png: goal unreachable.*start \(-5.5, -5.5\)"):
        load_environment(path)


def test_all_shipped_and_generated_environments_still_pass(kim209_dir: Path, training_set_dir: Path) -> None:
    files = sorted(kim209_dir.glob("rand_env_*.png")) + sorted(training_set_dir.glob("ts_*.png"))
    assert len(files) == 309
    for path in files:
        load_environment(path)  # raises on any refusal
    for size in (6, 10, 14, 20, 30):
        for seed in range(25):
            generate_environment(seed, size_m=size)


# ------------------------------------------------------------------------------------ item 10: PNG bomb


def _chunk(kind: bytes, payload: bytes) -> bytes:
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def test_huge_png_is_refused_before_decoding(tmp_path: Path) -> None:
    # The probe: a 20000 x 20000 grey PNG of a few hundred kB (a decompression bomb).
    side = 20000
    compressor = zlib.compressobj(9)
    row = b"\x00" * (side + 1)
    idat = b"".join(compressor.compress(row) for _ in range(side)) + compressor.flush()
    header = struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0)
    data = b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + _chunk(b"IDAT", idat) + _chunk(b"IEND", b"")
    assert len(data) < MAX_PNG_BYTES
    path = tmp_path / "bomb.png"
    path.write_bytes(data)
    began = time.process_time()
    with pytest.raises(EnvironmentFormatError, match=r"bomb.png: image is 20000x20000 px"):
        load_environment(path)
    assert time.process_time() - began < 1.0


def test_png_over_the_byte_limit_is_refused(tmp_path: Path, kim209_dir: Path) -> None:
    path = tmp_path / "padded.png"
    path.write_bytes((kim209_dir / "rand_env_1.png").read_bytes() + b"\0" * MAX_PNG_BYTES)
    with pytest.raises(EnvironmentFormatError, match=r"padded.png: \d+ bytes, larger than"):
        load_environment(path)


# ----------------------------------------------------------------------------------- item 11: JSON grid


def _env_json(tmp_path: Path, **changes: object) -> Path:
    pixels = np.zeros((20, 20), dtype=np.uint8)
    pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
    env = Environment(
        pixels=pixels,
        origin_m=(0.0, 0.0),
        wall_box_px=1,
        start=(0.5, 0.5, 0.0),
        goal=(1.5, 1.5),
        astar_start_px=(5, 5),
        astar_goal_px=(15, 15),
        name="small",
    )
    data = {**environment_to_dict(env), **changes}
    path = tmp_path / "env.json"
    path.write_text(json.dumps(data))
    return path


def test_huge_declared_grid_is_refused_without_allocating(tmp_path: Path) -> None:
    path = _env_json(tmp_path, size_px=[3, 10**10], grid={"encoding": "rle-rows", "rows": [[10**10]] * 3})
    assert path.stat().st_size < 1000
    with pytest.raises(EnvironmentFormatError, match=r"env.json: field 'size_px'.*3x10000000000 is too"):
        load_environment(path)


def test_grid_over_the_cell_limit_is_refused_quickly(tmp_path: Path) -> None:
    side = 5000  # the 40 kB file for a 5000^2 grid, which hung in validation
    path = _env_json(tmp_path, size_px=[side, side], grid={"encoding": "rle-rows", "rows": [[side]] * side})
    began = time.process_time()
    with pytest.raises(EnvironmentFormatError, match="5000x5000 is too large"):
        load_environment(path)
    assert time.process_time() - began < 1.0
    assert side * side > MAX_GRID_CELLS


def test_validation_is_linear_in_the_cell_count() -> None:
    def timed(side: int) -> float:
        pixels = np.zeros((side, side), dtype=np.uint8)
        pixels[0, :] = pixels[-1, :] = pixels[:, 0] = pixels[:, -1] = 1
        env = Environment(
            pixels=pixels,
            origin_m=(0.0, 0.0),
            wall_box_px=2,
            start=(1.0, 1.0, 0.0),
            goal=(side * 0.1 - 1.0, side * 0.1 - 1.0),
            astar_start_px=(10, 10),
            astar_goal_px=(side - 10, side - 10),
        )
        best = np.inf
        for _ in range(2):
            began = time.process_time()
            validate_environment(env, "open")
            best = min(best, time.process_time() - began)
        return best

    timed(64)  # warm the numba cache; CPU time, so that the machine's load does not count
    small, large = timed(256), timed(1024)
    # 16x the cells: linear stays near 16x; the old dilation loop (path-length passes) took >100x.
    assert large < 60 * small + 0.05, (small, large)
    assert large < 2.0


def test_too_many_runs_in_a_row_is_refused(tmp_path: Path) -> None:
    # Zero-length runs would let a short row hold any number of runs (decode time without bound).
    rows = [[0, 20]] + [[0, 1, 18, 1]] * 18 + [[0, 20]]
    rows[3] = [0, 1] + [0] * 29 + [18, 1]
    path = _env_json(tmp_path, grid={"encoding": "rle-rows", "rows": rows})
    with pytest.raises(EnvironmentFormatError, match=r"grid.rows\[3\]' has 33 runs"):
        load_environment(path)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"resolution_m": 1e-300}, "resolution_m must lie in"),
        ({"origin_m": [1e300, 0.0]}, "origin_m must be finite and within"),
        ({"wall_box_px": 10**12}, "wall_box_px must lie in"),
    ],
)
def test_geometry_limits(tmp_path: Path, changes: dict[str, object], message: str) -> None:
    with pytest.raises(EnvironmentFormatError, match=message):
        load_environment(_env_json(tmp_path, **changes))


def test_deeply_nested_or_huge_literal_json_is_a_format_error(tmp_path: Path) -> None:
    path = tmp_path / "deep.json"
    path.write_text("{" + '"a":[' * 100000 + "]" * 100000 + "}")
    with pytest.raises(EnvironmentFormatError, match="deep.json: invalid JSON"):
        load_environment(path)
    path.write_text('{"format": "neatnav-environment", "version": ' + "9" * 5000 + "}")
    with pytest.raises(EnvironmentFormatError, match="deep.json: invalid JSON"):
        load_environment(path)


def test_round_trip_of_a_generated_environment_still_validates(tmp_path: Path) -> None:
    env = generate_environment(5, size_m=20)
    back = load_environment(save_environment(env, tmp_path / "g.json"))
    assert np.array_equal(back.pixels, env.pixels)


# ----------------------------------------------------------------------------------- item 12: generator


def test_generator_size_has_a_maximum() -> None:
    with pytest.raises(ValueError, match=r"size_m must lie in \(0, 60\] m, got 150"):
        generate_environment(0, size_m=150)
    with pytest.raises(ValueError, match="size_m must lie in"):
        generate_environment(0, size_m=float("inf"))
    assert MAX_SIZE_M == 60.0
    generate_environment(0, size_m=MAX_SIZE_M)  # the largest size finishes (well under a second)


def test_generator_reports_progress_on_long_searches() -> None:
    seen: list[int] = []
    _, counters = generate_pixels(22, GeneratorParams(size_m=60.0), progress=seen.append)
    assert counters["walk_attempts"] == 118 and seen == [100]
