"""The simulator node's parameters, defined once: `SimulatorParams` (no rclpy).

The node declares one ROS parameter per field (default = the field's default), and the parameter file
`config/simulator.yaml` is this module's `simulator_yaml()` (a test holds the committed file to it;
`python -m footbot_sim.simulator_config > src/footbot_sim/config/simulator.yaml` writes it). Each field's
metadata `doc` is its comment there.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from footbot_sim.constants import MAX_WHEEL_CM_S

MAP_FRAME = "map"
ODOM_FRAME = "odom"
YAML_HEADER = """\
# footbot_sim simulator_node parameters (the node's defaults), used by episode.launch.py and `neatnav launch`:
#   ros2 run footbot_sim simulator_node --ros-args --params-file simulator.yaml -p environment:=/path/env.png
# Units: SI except where a name says otherwise (max_wheel_cm_s is the original controllers' cm/s).
simulator:
  ros__parameters:
"""
# Parameters every node has (rclpy declares them): written to the file, not declared by the node.
NODE_PARAMETERS = (
    ("use_sim_time", False, "the simulator is the /clock source and paces itself on the steady clock"),
)


def _param(default: Any, doc: str = "") -> Any:
    return field(default=default, metadata={"doc": doc})


@dataclass(frozen=True)
class SimulatorParams:
    """Every simulator_node parameter with its default (docs/interfaces.md describes them)."""

    environment: str = _param("", "our JSON format or an original PNG; empty = generate_environment(seed)")
    seed: int = _param(0)
    sensors: str = _param("evolved_12", "evolved_12 | ibug_24 | range_only")
    lockstep: bool = _param(True, "step once per command received (as fast as the loop goes)")
    real_time_factor: float = _param(1.0, "when not lockstep: 1.0 = 10 Hz, k = k x 10 Hz")
    robot_name: str = _param("bot0", "topic prefix and frame prefix (<robot>/base_link, <robot>/proximity)")
    success_radius_m: float = _param(1.0)
    time_limit_ticks: int = _param(3000, "300 s of sim time at 10 Hz")
    max_wheel_cm_s: float = _param(
        MAX_WHEEL_CM_S, "wheel clamp; < 0 = none (the I-Bug bridge does not saturate)"
    )
    physics: str = _param("argos", "argos (ARGoS dynamics2d drive and contact) | kinematic (unicycle)")
    autostart: bool = _param(True, "start the first episode once min_subscribers nodes listen to status")
    min_subscribers: int = _param(1)
    auto_reset: bool = _param(False, "start a new episode when one ends")
    map_frame: str = _param(MAP_FRAME)
    odom_frame: str = _param(ODOM_FRAME)
    wait_for_recorder: bool = _param(
        False, "lockstep: step only once the recorder acknowledged the tick (recorded_tick)"
    )
    recorder_timeout_s: float = _param(60.0, "...and stop waiting for a recorder silent this long (warning)")

    @classmethod
    def from_values(cls, value: Any) -> SimulatorParams:
        """The parameters read through `value(name)` (the node's get_parameter), typed as the fields."""
        kinds = {"str": str, "int": int, "float": float, "bool": bool}
        return cls(**{f.name: kinds[str(f.type)](value(f.name)) for f in dataclasses.fields(cls)})

    def check_rate(self) -> float:
        """`real_time_factor` (> 0, finite; only real time reads it), else ValueError naming it."""
        rate = self.real_time_factor
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"parameter 'real_time_factor': must be > 0, got {rate}")
        return rate


def defaults() -> dict[str, Any]:
    """name -> default of every declared parameter, in file order."""
    return {f.name: f.default for f in dataclasses.fields(SimulatorParams)}


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if value else '""'
    return repr(value)


def simulator_yaml() -> str:
    """The text of config/simulator.yaml: every parameter's default with its doc as the comment."""
    entries = [(f.name, f.default, f.metadata.get("doc", "")) for f in dataclasses.fields(SimulatorParams)]
    lines = []
    for name, default, doc in [*entries, *NODE_PARAMETERS]:
        entry = f"{name}: {_yaml_value(default)}"
        lines.append(f"    {entry:<24} # {doc}" if doc else f"    {entry}")
    return YAML_HEADER + "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(simulator_yaml(), end="")
