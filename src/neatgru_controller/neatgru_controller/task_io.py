"""The controller I/O of the paper's two experiments (facts §3, §4), defined once and used everywhere.

- `bearing`: the EVOLVED_12 rays plus the goal's range and bearing: 16 inputs (bias, range, bearing
  right/left, 12 proximity rays);
- `no-bearing`: the goal's range only (RANGE_ONLY): 2 inputs (bias, range).
Both drive the two wheels from two outputs, clamped by the simulator to ±MAX_WHEEL_CM_S cm/s (the
original controllers saturate; I-Bug's bridge does not, so it runs without a clamp). The experiment's
name selects its I/O: `task_io("bearing")`. Nothing here imports numba.
"""

from __future__ import annotations

from dataclasses import dataclass

from footbot_sim.constants import MAX_WHEEL_CM_S
from footbot_sim.sensors import SensorConfig

from footbot_sim import sensors

N_BEARING_INPUTS = 4  # bias, range, bearing right, bearing left (then one input per proximity ray)


@dataclass(frozen=True)
class TaskIO:
    """What an evolved controller of one experiment reads and commands."""

    experiment: str  # "bearing" | "no-bearing"
    sensors: str  # sensor preset name (footbot_sim.nodes.common.SENSOR_PRESETS), e.g. "evolved_12"
    n_inputs: int  # network inputs, bias included
    n_outputs: int = 2  # left and right wheel
    max_wheel_cm_s: float = MAX_WHEEL_CM_S  # the simulator's wheel clamp, cm/s

    @property
    def sensor_config(self) -> SensorConfig:
        """The footbot_sim sensor preset object (EVOLVED_12 or RANGE_ONLY)."""
        config: SensorConfig = getattr(sensors, self.sensors.upper())
        return config

    @property
    def uses_bearing(self) -> bool:
        """True when the inputs include the goal bearing and the proximity rays."""
        return self.sensor_config.bearing


BEARING = TaskIO("bearing", "evolved_12", N_BEARING_INPUTS + sensors.EVOLVED_12.n_rays)
NO_BEARING = TaskIO("no-bearing", "range_only", 2)
# The I/O of every known experiment by name: the paper's two, then those registered (register_task_io).
TASK_IOS: dict[str, TaskIO] = {io.experiment: io for io in (BEARING, NO_BEARING)}
EXPERIMENTS: tuple[str, ...] = tuple(TASK_IOS)  # the paper's experiments


def register_task_io(io: TaskIO) -> TaskIO:
    """Make `io` known by its experiment name (evolution_manager's experiment registry calls this);
    another I/O under a taken name is a ValueError."""
    known = TASK_IOS.get(io.experiment)
    if known is not None and known != io:
        raise ValueError(f"experiment {io.experiment!r}: another I/O has that name")
    TASK_IOS[io.experiment] = io
    return io


def task_io(experiment: str) -> TaskIO:
    """The I/O of an experiment by name; ValueError naming the expected names otherwise."""
    try:
        return TASK_IOS[experiment]
    except KeyError:
        raise ValueError(
            f"experiment: unknown value {experiment!r} (expected one of {', '.join(TASK_IOS)})"
        ) from None


def infer_task_io(n_inputs: int, source: str) -> TaskIO:
    """The experiment whose controllers take `n_inputs` inputs (16 bearing, 2 no-bearing)."""
    for io in TASK_IOS.values():
        if io.n_inputs == n_inputs:
            return io
    expected = ", ".join(f"{io.n_inputs} {io.experiment}" for io in TASK_IOS.values())
    raise ValueError(f"{source}: {n_inputs} inputs match neither experiment ({expected})")
