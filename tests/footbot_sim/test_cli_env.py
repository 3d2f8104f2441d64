"""`neatnav env generate | render | astar` through the real dispatcher (in-process and one subprocess)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.environment import load_environment
from footbot_sim.generator import generate_environment
from footbot_sim.trajectory import read_trajectory_csv, write_trajectory_csv
from neatnav.cli import main
from PIL import Image


def test_generate_writes_the_seeded_environment(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "e.json"
    assert main(["env", "generate", "--seed", "11", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    env = load_environment(out)
    assert np.array_equal(env.pixels, generate_environment(11).pixels)
    assert env.meta["generator"]["seed"] == 11


def test_generate_count_and_size(tmp_path: Path) -> None:
    out = tmp_path / "many"
    assert main(["env", "generate", "--seed", "3", "--count", "3", "--size", "10", "--out", str(out)]) == 0
    files = sorted(out.glob("*.json"))
    assert [f.name for f in files] == ["gen_10m_s3.json", "gen_10m_s4.json", "gen_10m_s5.json"]
    assert load_environment(files[0]).shape == (100, 100)


def test_astar_prints_one_json_line_per_file(
    tmp_path: Path, kim209_dir: Path, kim209_astar: list[float], capsys: pytest.CaptureFixture[str]
) -> None:
    generated = tmp_path / "g.json"
    main(["env", "generate", "--seed", "2", "--out", str(generated)])
    capsys.readouterr()
    files = [kim209_dir / "rand_env_1.png", kim209_dir / "rand_env_5.png", generated]
    assert main(["env", "astar", *map(str, files)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["file"] for r in rows] == [str(f) for f in files]
    assert rows[0]["astar_original_m"] == pytest.approx(kim209_astar[0], abs=1e-3)
    assert rows[1]["astar_original_m"] == pytest.approx(kim209_astar[4], abs=1e-3)
    assert all(r["astar_m"] <= r["astar_original_m"] + 1e-9 for r in rows)


def test_render_with_trajectory(tmp_path: Path, kim209_dir: Path) -> None:
    xy = np.array([[-5.5, -5.5], [-5.0, -5.2], [-4.0, -4.5]])
    trajectory = write_trajectory_csv(tmp_path / "t.csv", xy)
    assert read_trajectory_csv(trajectory).shape == (3, 2)
    out = tmp_path / "r.png"
    code = main(
        [
            "env",
            "render",
            str(kim209_dir / "rand_env_3.png"),
            "--out",
            str(out),
            "--trajectory",
            str(trajectory),
            "--astar",
        ]
    )
    assert code == 0
    with Image.open(out) as image:
        assert image.format == "PNG" and min(image.size) > 300


def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["env", "astar", str(tmp_path / "missing.json")]) == 2
    err = capsys.readouterr().err
    assert "missing.json: no such environment file" in err and "Traceback" not in err
    (tmp_path / "bad.json").write_text('{"format": "neatnav-environment", "version": 9}')
    assert main(["env", "render", str(tmp_path / "bad.json"), "--out", str(tmp_path / "x.png")]) == 2
    assert "field 'version' is 9" in capsys.readouterr().err
    assert main(["env", "generate", "--seed", "1", "--size", "9", "--out", str(tmp_path / "x.json")]) == 2
    assert "size_m must be a multiple of 2" in capsys.readouterr().err


def test_astar_subprocess(kim209_dir: Path) -> None:
    cmd = [sys.executable, "-m", "neatnav.cli", "env", "astar", str(kim209_dir / "rand_env_2.png")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
    row = json.loads(done.stdout)
    assert row["astar_original_m"] == pytest.approx(13.548, abs=1e-3)


def _rgb(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def test_render_puts_rows_on_x(tmp_path: Path) -> None:
    from footbot_sim.environment import Environment
    from footbot_sim.render import new_figure, render_environment

    pixels = np.zeros((140, 140), dtype=np.uint8)
    pixels[100, 30] = 1  # world X = 3.0, Y = -4.0
    env = Environment(pixels=pixels, name="one")
    figure = new_figure(1, 1, panel_in=8.0)
    ax = render_environment(env, None, figure.subplots(), success_radius_m=None)
    figure.canvas.draw()
    image = np.asarray(figure.canvas.buffer_rgba())[..., :3].astype(int)
    height = image.shape[0]

    def dark_at(x: float, y: float) -> bool:
        col, row = ax.transData.transform((x, y))
        return bool(image[int(round(height - row)), int(round(col))].sum() < 300)

    assert dark_at(3.0, -4.0) and dark_at(3.06, -3.94)  # inside the 0.2 m square
    assert not dark_at(-4.0, 3.0) and not dark_at(3.0, -3.8)


def test_render_grid_marks_failures(tmp_path: Path) -> None:
    from footbot_sim.environment import empty_arena
    from footbot_sim.render import render_grid

    env = empty_arena()
    xy = np.array([[-2.5, -2.5], [0.0, 0.0], [1.0, 2.0]])
    ok = render_grid([(env, xy, True, "a"), (env, xy, True, "b")], tmp_path / "ok.png", ncols=2)
    bad = render_grid(
        tmp_path / "bad.png", [env, env], [xy, None], success=[True, False], titles=["a", "b"], title="run"
    )

    def red(path: Path) -> int:
        rgb = _rgb(path)
        return int(((rgb[..., 0] > 180) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)).sum())

    assert red(ok) == 0 and red(bad) > 100
    with pytest.raises(ValueError, match="one trajectory, success flag and title per env"):
        render_grid(tmp_path / "x.png", [env], [xy, xy])
