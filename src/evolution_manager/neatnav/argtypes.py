"""argparse value types shared by every `neatnav` command.

Each is a callable for `parser.add_argument(..., type=...)`: it returns the parsed value or raises
`argparse.ArgumentTypeError`, which argparse prints as one line naming the option (exit status 2), e.g.
`neatnav evolve: error: argument --generations: must be an integer >= 1, got '0'`.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (population sizes, generation counts, periods)."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (seeds, limits where 0 means "all")."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (time limits in s, radii in m, speed factors); `inf` and `nan` are refused."""
    value = _finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


MAX_TIME_LIMIT_S = 3600.0  # = evolution_manager.experiment.bounds.MAX_TIME_LIMIT_S (checked by a test)
MAX_TIMEOUT_S = 7 * 86400.0
MAX_DOMAIN_ID = 232  # ROS 2 (Fast DDS' port arithmetic) accepts domain ids 0..232


def _at_most(text: str, value: float, high: float, unit: str) -> float:
    if value > high:
        raise argparse.ArgumentTypeError(f"must be a finite number in (0, {high:g}] {unit}, got {text!r}")
    return value


def time_limit_s(text: str) -> float:
    """An episode limit in seconds: a finite number in (0, MAX_TIME_LIMIT_S] (one hour of sim time)."""
    return _at_most(text, positive_float(text), MAX_TIME_LIMIT_S, "s")


def time_limit_ticks(text: str) -> int:
    """An episode limit in 0.1 s ticks: an integer in 1..36000 (MAX_TIME_LIMIT_S)."""
    value = _integer(text)
    if not 1 <= value <= round(MAX_TIME_LIMIT_S * 10):
        raise argparse.ArgumentTypeError(
            f"must be an integer in 1..{round(MAX_TIME_LIMIT_S * 10)} ticks, got {text!r}"
        )
    return value


def timeout_s(text: str) -> float:
    """A wall-clock timeout in seconds: a finite number in (0, one week]."""
    return _at_most(text, positive_float(text), MAX_TIMEOUT_S, "s")


def domain_id(text: str) -> int:
    """A ROS_DOMAIN_ID: an integer in 0..232."""
    value = _integer(text)
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"must be an integer in 0..{MAX_DOMAIN_ID} (ROS 2), got {text!r}")
    return value


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def existing_file(text: str) -> Path:
    """A path to an existing regular file."""
    path = Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    return path


def existing_dir(text: str) -> Path:
    """A path to an existing directory."""
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: no such directory")
    return path


def existing_path(text: str) -> Path:
    """A path to an existing file or directory (e.g. `--envs DIR_OR_FILE`)."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file or directory")
    return path


_ROS_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def ros_name(text: str) -> str:
    """A ROS 2 name token (letters, digits, underscores; not starting with a digit), e.g. a robot name."""
    if not _ROS_NAME.match(text):
        raise argparse.ArgumentTypeError(
            f"must be letters, digits and underscores, not starting with a digit, got {text!r}"
        )
    return text


def experiment_names() -> tuple[str, ...]:
    """The `--experiment` choices: every registered experiment (`evolution_manager.experiment.registry`:
    the paper's two, plus the modules named in $NEATNAV_EXPERIMENTS and installed plugins)."""
    from evolution_manager.experiment.registry import experiment_names as registered

    return registered()


def objective_names() -> tuple[str, ...]:
    """The `--objective` choices: `fitness` and the objectives of $NEATNAV_OBJECTIVES and plugins
    (`evolution_manager.evaluation.objective`)."""
    from evolution_manager.evaluation.objective import objective_names as registered

    return registered()


def controller_names() -> tuple[str, ...]:
    """The `--controller` choices: `network` and the controllers of $NEATNAV_CONTROLLERS and plugins
    (`evolution_manager.experiment.controller`)."""
    from evolution_manager.experiment.controller import controller_names as registered

    return registered()
