"""The Gymnasium environments' rgb_array render (RecordVideo's input) and their registration on `import
neatnav`."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import evolution_manager.gym  # noqa: F401  (registers the ids)
import gymnasium
import numpy as np
import pytest
from evolution_manager.gym.envs import FootbotMazeEnv
from evolution_manager.gym.render import FRAME_PX, ROBOT, TRAIL, WALL
from gymnasium.utils.env_checker import check_env

MAZE = "neatnav/FootbotMaze-v0"
ARENA = "neatnav/FootbotArena-v0"


def _pixels(frame: np.ndarray, colour: tuple[int, int, int]) -> np.ndarray:
    return np.argwhere((frame == np.array(colour, dtype=np.uint8)).all(axis=-1))


@pytest.mark.parametrize("env_id", [MAZE, ARENA])
def test_rgb_array_frames_show_the_maze_and_the_moving_robot(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array", time_limit_s=5.0)
    check_env(env.unwrapped)  # with gymnasium's render checks this time
    env.reset(seed=2)
    first = env.render()
    assert first.shape == (FRAME_PX, FRAME_PX, 3) and first.dtype == np.uint8
    assert len(_pixels(first, WALL)) > 1000  # the outer walls at least
    start = _pixels(first, ROBOT).mean(axis=0)
    for _ in range(30):
        env.step(np.array([1.0, 1.0]))  # straight ahead at full speed: about 1 m in 3 s
    last = env.render()
    moved = _pixels(last, ROBOT).mean(axis=0)
    assert np.hypot(*(moved - start)) > 10  # pixels
    assert len(_pixels(last, TRAIL)) > 10  # the path driven
    env.reset(seed=2)
    assert np.array_equal(env.render(), first)  # a new episode forgets the path; frames are deterministic


def test_render_collection_and_record_video(tmp_path: Path) -> None:
    env = gymnasium.wrappers.RenderCollection(gymnasium.make(MAZE, render_mode="rgb_array", time_limit_s=1.0))
    env.reset(seed=0)
    for _ in range(4):
        env.step(np.array([0.5, -0.5]))
    frames = env.render()
    assert len(frames) == 5 and {f.shape for f in frames} == {(FRAME_PX, FRAME_PX, 3)}
    assert gymnasium.make(MAZE).unwrapped.metadata["render_fps"] == 10  # one frame per 0.1 s tick
    if importlib.util.find_spec("moviepy") is None:  # RecordVideo's encoder, not a dependency of neatnav
        with pytest.raises(gymnasium.error.DependencyNotInstalled, match="moviepy"):
            gymnasium.wrappers.RecordVideo(gymnasium.make(MAZE, render_mode="rgb_array"), str(tmp_path))
        return
    folder = tmp_path / "videos"
    video = gymnasium.wrappers.RecordVideo(
        gymnasium.make(MAZE, render_mode="rgb_array", time_limit_s=1.0), str(folder), name_prefix="maze"
    )
    video.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = video.step(np.array([1.0, 1.0]))
        done = terminated or truncated
    video.close()
    written = list(folder.iterdir())
    assert [p.name for p in written] == ["maze-episode-0.mp4"] and written[0].stat().st_size > 1000


def test_bad_render_modes_are_one_line_errors() -> None:
    with pytest.raises(ValueError, match="render_mode: must be None or 'rgb_array'"):
        FootbotMazeEnv(render_mode="ansi")
    with pytest.raises(ValueError, match="the vector environments do not render"):
        gymnasium.make_vec(MAZE, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    plain = gymnasium.make(MAZE)
    plain.reset(seed=0)
    assert plain.render() is None  # no render mode: nothing drawn


PROBE = """
import sys
{first}
import gymnasium
print("neatnav/FootbotMaze-v0" in gymnasium.registry, "neatnav/FootbotArena-v0" in gymnasium.registry)
"""


@pytest.mark.parametrize("order", ["neatnav first", "gymnasium first"])
def test_import_neatnav_registers_the_environments(order: str) -> None:
    first = (
        "import neatnav\nassert 'gymnasium' not in sys.modules, 'import neatnav imported gymnasium'"
        if order == "neatnav first"
        else "import gymnasium\nimport neatnav"
    )
    done = subprocess.run(
        [sys.executable, "-c", PROBE.format(first=first)], capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ["True", "True"]
