"""Environment loading: the PNG mapping (rows are X), the JSON round trip and every bad-input error."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from footbot_sim.constants import BODY_RADIUS_M
from footbot_sim.environment import (
    Environment,
    empty_arena,
    environment_to_dict,
    load_environment,
    save_environment,
)
from footbot_sim.trajectory import read_trajectory_csv, write_trajectory_csv
from PIL import Image


def _bordered() -> np.ndarray:
    """A 140x140 grey image (0 free / 255 wall) with the original 3 px border."""
    image = np.zeros((140, 140), dtype=np.uint8)
    image[:3, :] = image[-3:, :] = image[:, :3] = image[:, -3:] = 255
    return image


def _write_png(path: Path, image: np.ndarray, mode: str = "L") -> Path:
    Image.fromarray(image).convert(mode).save(path)
    return path


def test_wall_pixel_maps_to_world_x_from_row(tmp_path: Path) -> None:
    image = _bordered()
    image[100, 30] = 255  # row 100 -> X = 3.0, column 30 -> Y = -4.0
    env = load_environment(_write_png(tmp_path / "one.png", image))
    assert env.pixels.dtype == np.uint8 and env.pixels[100, 30] == 1 and env.pixels[30, 100] == 0
    assert env.pixel_to_world(100, 30) == pytest.approx((3.0, -4.0))
    assert env.world_to_pixel(3.0, -4.0) == (100, 30)
    # The wall is a 0.2 m square centred on the pixel: Y in [-4.1, -3.9].
    edge = -3.9 + BODY_RADIUS_M
    assert env.disc_hits_wall(3.0, edge - 1e-6)
    assert not env.disc_hits_wall(3.0, edge + 1e-6)
    assert not env.disc_hits_wall(-4.0, 3.0)  # the transposed position is free
    assert env.start == (-5.5, -5.5, 0.0) and env.goal == (4.0, 4.0)
    assert env.astar_start_px == (20, 20) and env.astar_goal_px == (110, 110)


def test_kim_environment_facts(kim209_dir: Path) -> None:
    env = load_environment(kim209_dir / "rand_env_1.png")
    assert env.shape == (140, 140) and env.wall_box_px == 2 and env.resolution_m == 0.1
    assert env.pixels[:3].all() and env.pixels[:, -3:].all()  # the 3 px border
    assert env.pixels[15, 15] == 0 and env.pixels[110, 110] == 0
    assert env.extent_m() == pytest.approx((-7.05, 6.95, -7.05, 6.95))
    with pytest.raises(ValueError, match="read-only"):
        env.pixels[50, 50] = 1


def test_json_round_trip(tmp_path: Path, kim209_dir: Path) -> None:
    for env in (load_environment(kim209_dir / "rand_env_7.png"), empty_arena(10.0)):
        path = save_environment(env, tmp_path / f"{env.name}.json")
        back = load_environment(path)
        assert np.array_equal(back.pixels, env.pixels)
        assert environment_to_dict(back) == environment_to_dict(env)
        data = json.loads(path.read_text())
        assert data["format"] == "neatnav-environment" and data["version"] == 1
        assert all(sum(runs) == env.shape[1] for runs in data["grid"]["rows"])


def test_empty_arena_geometry() -> None:
    env = empty_arena()
    assert env.wall_box_px == 1 and env.shape == (101, 101)
    assert env.start == (-2.5, -2.5, 0.0) and env.goal == (4.0, 4.0)
    # 0.1 m walls centred at +-5: the wall's inner face is at 4.95.
    assert env.pixel_to_world(100, 50) == pytest.approx((5.0, 0.0))
    assert env.disc_hits_wall(4.95 - BODY_RADIUS_M + 1e-6, 0.0)
    assert not env.disc_hits_wall(4.95 - BODY_RADIUS_M - 1e-6, 0.0)
    assert env.pixels[1:-1, 1:-1].sum() == 0


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda im: im.__setitem__((slice(14, 17), slice(14, 17)), 255), "start .* is inside a wall"),
        (lambda im: im.__setitem__((111, 109), 255), r"goal \(4, 4\) is inside a wall"),
        (lambda im: im.__setitem__((50, 50), 128), "neither 0 .* row 50, column 50 .value 128"),
    ],
)
def test_bad_png_content(tmp_path: Path, edit: Callable[[np.ndarray], None], message: str) -> None:
    image = _bordered()
    edit(image)
    path = _write_png(tmp_path / "bad.png", image)
    with pytest.raises(ValueError, match=message) as info:
        load_environment(path)
    assert str(path) in str(info.value)


def test_unreachable_goal(tmp_path: Path) -> None:
    image = _bordered()
    image[100:121, 100] = image[100:121, 120] = image[100, 100:121] = image[120, 100:121] = 255
    path = _write_png(tmp_path / "boxed.png", image)
    with pytest.raises(ValueError, match=r"boxed.png: goal unreachable.*\[20, 20\].*\[110, 110\]"):
        load_environment(path)


def test_bad_png_files(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="missing.png"):
        load_environment(tmp_path / "missing.png")
    (tmp_path / "text.png").write_text("hello")
    with pytest.raises(ValueError, match="text.png: not a readable image"):
        load_environment(tmp_path / "text.png")
    small = _write_png(tmp_path / "small.png", np.zeros((100, 120), dtype=np.uint8))
    with pytest.raises(ValueError, match="small.png: image is 120x100 px"):
        load_environment(small)
    rgb = _write_png(tmp_path / "rgb.png", _bordered(), mode="RGB")
    with pytest.raises(ValueError, match="rgb.png: image mode 'RGB'"):
        load_environment(rgb)


def _good_json(tmp_path: Path) -> dict[str, Any]:
    path = save_environment(empty_arena(), tmp_path / "arena.json")
    return json.loads(path.read_text())


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("format", "other", "field 'format'"),
        ("version", 2, "field 'version' is 2"),
        ("size_px", [101], "field 'size_px' must be a list of 2 integers"),
        ("resolution_m", -0.1, "field 'resolution_m' must be a positive number"),
        ("origin_m", ["a", 0], "field 'origin_m'"),
        ("wall_box_px", 0, "field 'wall_box_px'"),
        ("start", [0.0, 0.0], "field 'start' must be a list of 3"),
        ("goal", None, "field 'goal'"),
        ("astar_goal_px", [500, 500], "astar_goal_px .* outside"),
        ("grid", {"encoding": "png"}, "field 'grid'"),
        ("meta", [], "field 'meta'"),
    ],
)
def test_bad_json_fields(tmp_path: Path, field: str, value: object, message: str) -> None:
    data = _good_json(tmp_path)
    data[field] = value
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=message) as info:
        load_environment(path)
    assert "bad.json" in str(info.value)


def test_bad_json_grid_and_syntax(tmp_path: Path) -> None:
    data = _good_json(tmp_path)
    data["grid"]["rows"][5] = [0, 50]
    (tmp_path / "sum.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"sum.json: field 'grid.rows\[5\]' runs sum to 50, expected 101"):
        load_environment(tmp_path / "sum.json")
    data["grid"]["rows"] = data["grid"]["rows"][:-1]
    data["grid"]["rows"][5] = [0, 101]
    (tmp_path / "count.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match="count.json: field 'grid.rows' has 100 rows"):
        load_environment(tmp_path / "count.json")
    (tmp_path / "syntax.json").write_text('{\n "format": "neatnav-environment",\n "version": 1,,\n}')
    with pytest.raises(ValueError, match="syntax.json: invalid JSON at line 3"):
        load_environment(tmp_path / "syntax.json")


def test_constructed_environment_is_private_copy() -> None:
    pixels = np.zeros((10, 10), dtype=np.uint8)
    env = Environment(pixels=pixels, origin_m=(0.0, 0.0), wall_box_px=1)
    pixels[3, 3] = 1
    assert env.pixels[3, 3] == 0 and pixels.flags.writeable


def test_trajectory_csv_round_trip_and_errors(tmp_path: Path) -> None:
    xy = np.random.default_rng(5).normal(size=(50, 2))
    path = write_trajectory_csv(tmp_path / "t.csv", xy)
    assert path.read_text().splitlines()[0] == "tick,x_m,y_m"
    assert path.read_text().splitlines()[1].startswith("0,")
    assert np.array_equal(read_trajectory_csv(path), xy)  # exact: repr keeps every digit
    (tmp_path / "bad.csv").write_text("tick,x_m,y_m\n0,1.0,2.0\n2,1.0,2.0\n")
    with pytest.raises(ValueError, match="bad.csv: line 3: tick 2, expected 1"):
        read_trajectory_csv(tmp_path / "bad.csv")
    (tmp_path / "nan.csv").write_text("tick,x_m,y_m\n0,abc,2.0\n")
    with pytest.raises(ValueError, match="nan.csv: line 2: not numbers"):
        read_trajectory_csv(tmp_path / "nan.csv")
    (tmp_path / "head.csv").write_text("t,x,y\n")
    with pytest.raises(ValueError, match="head.csv: line 1: expected header"):
        read_trajectory_csv(tmp_path / "head.csv")
    with pytest.raises(ValueError, match=r"shape \[T, 2\]"):
        write_trajectory_csv(tmp_path / "x.csv", np.zeros((3, 3)))
    with pytest.raises(FileNotFoundError, match="none.csv"):
        read_trajectory_csv(tmp_path / "none.csv")
