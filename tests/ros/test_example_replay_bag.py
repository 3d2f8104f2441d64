"""examples/replay_bag.py on a bag recorded by `neatnav launch --record` (real ROS 2 nodes)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from rosutil import REPO, domain_id, neatnav

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_replay_bag_example(kim209_dir: Path, tmp_path: Path) -> None:
    bag = tmp_path / "ep.mcap"
    launched = neatnav(
        "launch",
        "--env",
        str(kim209_dir / "rand_env_3.png"),
        "--controller",
        "ibug",
        "--record",
        str(bag),
        "--time-limit-ticks",
        "30",
        "--timeout",
        "120",
        domain=domain_id(),
    )
    assert launched.returncode == 0, launched.stderr
    png = tmp_path / "ep.png"
    script = REPO / "examples" / "replay_bag.py"
    done = subprocess.run(
        [sys.executable, str(script), str(bag), "--out", str(png)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert re.search(r"^rand_env_3: 30 ticks, success False", done.stdout, re.M)
    assert re.search(r"/bot0/pose: \d+ messages", done.stdout)
    assert png.read_bytes().startswith(b"\x89PNG")
