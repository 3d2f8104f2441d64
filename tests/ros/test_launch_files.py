"""The launch files: they live where they may import what they compose, and they compile.

episode.launch.py composes the simulator with a controller package, so it lives in evolution_manager and
takes the controller's node, sensors and parameter file from `evolution_manager.ros.launch` (what `neatnav
launch` runs); footbot_sim ships none (it imports no package above it). `launch` itself is not in the venv,
so the files are compiled and their imports checked, not run.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"


def test_launch_files_compile_and_episode_uses_the_launch_logic() -> None:
    files = sorted(SRC.glob("*/launch/*.launch.py"))
    assert {p.parent.parent.name for p in files} == {"evolution_manager"}
    for path in files:
        compile(path.read_text(encoding="utf-8"), str(path), "exec")
    episode = ast.parse((SRC / "evolution_manager" / "launch" / "episode.launch.py").read_text())
    imported = {n.module for n in ast.walk(episode) if isinstance(n, ast.ImportFrom)}
    assert "evolution_manager.ros.launch" in imported
    assert not any(m and m.startswith("neatgru_controller") for m in imported)  # through ros.launch only
