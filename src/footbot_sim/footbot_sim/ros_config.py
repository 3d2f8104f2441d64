"""Where the ROS parameter files of an episode live (footbot_sim/config/*.yaml), without rclpy.

The files sit next to the package in a source checkout (what the venv's editable install runs, so an
edit takes effect at once) and are installed under `share/footbot_sim/config` (colcon's data_files, the
venv's ament overlay). `neatnav launch` passes them to the nodes with `--params-file`, as
episode.launch.py does.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

SIMULATOR = "simulator.yaml"
GENOME_CONTROLLER = "genome_controller.yaml"
IBUG_CONTROLLER = "ibug_controller.yaml"


def config_file(name: str) -> Path:
    """The source (else installed) parameter file `name`; FileNotFoundError naming where it looked."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    places = [Path(__file__).resolve().parent.parent / "config"]
    places += [Path(p) / "share" / "footbot_sim" / "config" for p in prefixes]
    for place in places:
        if (place / name).is_file():
            return place / name
    raise FileNotFoundError(f"parameter file {name} not found in {', '.join(str(p) for p in places)}")
