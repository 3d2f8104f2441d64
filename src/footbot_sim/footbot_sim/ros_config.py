"""Where the ROS parameter files of an episode live (footbot_sim/config/*.yaml), without rclpy.

The files sit next to the package in a source checkout (what the venv's editable install runs, so an
edit takes effect at once) and are installed under `share/footbot_sim/config` (colcon's data_files, the
venv's ament overlay). `neatnav launch` passes them to the nodes with `--params-file`, as
episode.launch.py does.
"""

from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping
from pathlib import Path

SIMULATOR = "simulator.yaml"
GENOME_CONTROLLER = "genome_controller.yaml"
IBUG_CONTROLLER = "ibug_controller.yaml"
FASTDDS_PROFILE = "fastdds_loopback.xml"  # Fast DDS transports on 127.0.0.1 only (see the file)
PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"  # the variable Fast DDS 2.x (Jazzy) reads


def config_file(name: str) -> Path:
    """The source (else installed) parameter file `name`; FileNotFoundError naming where it looked."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    places = [Path(__file__).resolve().parent.parent / "config"]
    places += [Path(p) / "share" / "footbot_sim" / "config" for p in prefixes]
    for place in places:
        if (place / name).is_file():
            return place / name
    raise FileNotFoundError(f"parameter file {name} not found in {', '.join(str(p) for p in places)}")


def apply_loopback_profile(env: MutableMapping[str, str]) -> None:
    """Confine DDS to 127.0.0.1 in `env` (os.environ before rclpy.init, or a child's environment).

    The discovery range stays ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (set here when unset; the project
    rule), and where no other Fast DDS profile is set this adds neatnav's loopback profile (FASTDDS_PROFILE:
    shared memory + UDP on 127.0.0.1, no multicast): every socket DDS receives on is then bound to
    127.0.0.1 (LOCALHOST alone binds them to 0.0.0.0). rmw_fastrtps's LOCALHOST mode still adds a UDP
    transport of its own, whose send-only sockets (ephemeral ports, never read) bind 0.0.0.0 and the
    external address; its multicast TTL is 0 and every peer locator is 127.0.0.1, so nothing leaves the
    machine. A caller's SUBNET (workers on other hosts), OFF or own profile is left alone.
    """
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if not env["ROS_AUTOMATIC_DISCOVERY_RANGE"]:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and not env.get(PROFILE_VARIABLE):
        env[PROFILE_VARIABLE] = str(config_file(FASTDDS_PROFILE))
