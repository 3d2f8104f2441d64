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
