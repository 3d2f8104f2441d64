"""The accepted range of every numeric input of a task: command-line options, service requests, worker
messages, Gym settings (docs/interfaces.md, "Bounds of numeric inputs").

Every bound is checked where the number enters (argparse types, `RunConfig.validate`, the manager's
services, the worker's work items), so that no later computation sees a value it cannot handle (an
episode of 1e300 s overflows the tick count; `inf` does not convert to an int at all).
"""

from __future__ import annotations

import math
from typing import Any

MAX_TIME_LIMIT_S = 3600.0  # one hour of simulated time per episode (the paper uses 300 s and 80 s)
MAX_TIME_LIMIT_TICKS = 36_000  # the same in 0.1 s ticks
MAX_SEED = 2**32 - 1
MAX_GENERATION = 10**9
MAX_TRIALS = 1000  # trial mazes (or start yaws) per genome
MAX_GENOMES = 10_000  # genomes in one evaluation request
MAX_WORKERS = 256


class BoundsError(ValueError):
    """A number outside its documented range (the message names the field and the range)."""


def check_number(
    name: str, value: Any, low: float, high: float, *, integer: bool = False, low_open: bool = False
) -> float:
    """`value` as a float when it is a finite number in [low, high] (or (low, high] with `low_open`),
    an integer when `integer`; else BoundsError naming `name` and the range."""
    kind = "an integer" if integer else "a number"
    opening = "(" if low_open else "["
    expected = f"{kind} in {opening}{low:g}, {high:g}]"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BoundsError(f"{name}: expected {expected}, got {type(value).__name__}")
    number = float(value)
    in_range = math.isfinite(number) and (number > low if low_open else number >= low) and number <= high
    if not in_range or (integer and number != math.floor(number)):
        raise BoundsError(f"{name}: expected {expected}, got {value!r:.40}")
    return number


def check_int(name: str, value: Any, low: int, high: int) -> int:
    """`value` as an int in [low, high] (see `check_number`)."""
    return int(check_number(name, value, low, high, integer=True))


def check_time_limit_s(name: str, value: Any, *, zero_is_default: bool = False) -> float:
    """An episode limit in s: (0, MAX_TIME_LIMIT_S], or 0 meaning the experiment's default."""
    if zero_is_default and not isinstance(value, bool) and value == 0:
        return 0.0
    return check_number(name, value, 0.0, MAX_TIME_LIMIT_S, low_open=True)
