"""The simulator against per-tick logs of the original ARGoS system (argos-dynamics-facts §1, §5).

A log (`debug*.txt`) has one row per tick, 32 comma-separated numbers and a trailing comma: bias, range
input (range_cm / 1350), bearing inputs R and L, 12 pairs (proximity input, raw distance in m), the two
network outputs and the two wheel speeds in cm/s. Row t is sensed after physics step t and its wheel speeds
drive step t + 1 (step 1 runs with zero speeds). The robot starts at (−5.5, −5.5), yaw 0, with the goal at
(4, 4); range and bearing to that fixed goal give the position, and the heading is dead-reckoned from the
logged wheel speeds (contact never turns the robot), so a log is a complete ground truth for the motion.

What is measured (the engine is driven by the logged wheel speeds, "open loop"):
- one-step predictions: from the logged pose of every tick (the velocity state taken from the model's
  own step into that tick), one step ahead; errors of range (cm) and bearing (rad) against the next row;
- n-tick predictions: the same from every tick, n steps ahead, over windows whose n ticks are all free;
- a span (e.g. a wall slide): from the logged pose at one tick to another, the position error at the end;
- closed loop: a policy (the logged genome) driving the engine from the start; the first tick at which
  the simulated position is more than 1 mm from the log.
Free-space ticks are those in which the model's step touches no wall and no logged ray of the tick or of
the tick before reads under 1 cm. All ticks are numbered as the log's rows, from 1.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from footbot_sim.engine import STATE_ARRAYS, Engine, EpisodeParams, RobotState, new_state, wrap_angles
from footbot_sim.episode import run_episodes
from footbot_sim.policy import BatchedPolicy
from footbot_sim.sensors import EVOLVED_12
from footbot_sim.world import WorldBatch

LOG_COLUMNS = 32
RANGE_SCALE_CM = 1350.0  # the range input is range_cm / 1350
START_POSE = (-5.5, -5.5, 0.0)
GOAL_XY = (4.0, 4.0)
FREE_RAY_MIN_M = 0.01  # a logged ray under this marks a tick as near a wall (not free space)
AGREEMENT_M = 1e-3  # closed loop: the pose "leaves the log" beyond this distance
NO_LIMIT = 10**9


class LogFormatError(ValueError):
    """A malformed ARGoS log; the message names the file and line."""


@dataclass(frozen=True)
class ArgosLog:
    """One ARGoS run, row t = tick t + 1 (0-based arrays)."""

    name: str
    range_cm: np.ndarray  # float64 [T]
    bearing: np.ndarray  # float64 [T], rad, robot frame, CCW positive
    proximity_m: np.ndarray  # float64 [T, 12], raw distances, 0 = nothing
    outputs: np.ndarray  # float64 [T, 2], network outputs o17, o18
    wheels_cm_s: np.ndarray  # float64 [T, 2], (left, right), applied in the next tick

    @property
    def ticks(self) -> int:
        """Number of logged ticks T."""
        return int(self.range_cm.shape[0])

    def commands(self) -> np.ndarray:
        """float64 [T, 2]: the wheel speeds applied in each tick (zero in tick 1)."""
        return np.vstack([np.zeros((1, 2)), self.wheels_cm_s[:-1]])


def read_argos_log(path: str | Path) -> ArgosLog:
    """Parse a log; a truncated row, a wrong column count or a non-numeric field -> LogFormatError."""
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError as exc:
        raise LogFormatError(f"{path}: not a text file ({exc.reason})") from exc
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        fields = line.strip().split(",")
        if fields[-1].strip() != "":
            raise LogFormatError(f"{path}:{number}: truncated row (every row ends with a comma)")
        fields = fields[:-1]
        if len(fields) != LOG_COLUMNS:
            raise LogFormatError(f"{path}:{number}: {len(fields)} columns, expected {LOG_COLUMNS}")
        try:
            values = [float(field) for field in fields]
        except ValueError:
            bad = next(f for f in fields if not _is_number(f))
            raise LogFormatError(f"{path}:{number}: field {bad.strip()!r} is not a number") from None
        if not all(math.isfinite(v) for v in values):
            raise LogFormatError(f"{path}:{number}: non-finite field")
        if values[0] != 1.0:
            raise LogFormatError(f"{path}:{number}: column 1 (bias) is {values[0]:g}, expected 1")
        rows.append(values)
    if not rows:
        raise LogFormatError(f"{path}: no rows")
    table = np.array(rows, dtype=np.float64)
    right, left = table[:, 2], table[:, 3]
    # β ≥ 0 is stored as R = β/2π, β < 0 as L = |β|/2π; the smaller one carries the printed digits.
    bearing = np.where(right <= left, 2.0 * np.pi * right, -2.0 * np.pi * left)
    return ArgosLog(
        name=path.stem,
        range_cm=table[:, 1] * RANGE_SCALE_CM,
        bearing=bearing,
        proximity_m=table[:, 5:29:2].copy(),
        outputs=table[:, 28:30].copy(),
        wheels_cm_s=table[:, 30:32].copy(),
    )


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


def environment_index(log_name: str) -> int:
    """The kim maze of a log: `debug<k>` and `debug<name>_<k>` ran in rand_env_<k + 1> (facts §1)."""
    match = re.search(r"(\d+)$", log_name)
    if match is None:
        raise ValueError(f"{log_name}: no trailing number naming its maze (debug<k> ran in rand_env_<k+1>)")
    return int(match.group(1)) + 1


def position_from_log(range_cm: np.ndarray, bearing: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """float64 [T, 2]: positions from range and bearing to the goal and the heading."""
    direction = yaw + bearing
    distance = range_cm / 100.0
    return np.column_stack(
        [GOAL_XY[0] - distance * np.cos(direction), GOAL_XY[1] - distance * np.sin(direction)]
    )


@dataclass
class Prediction:
    """The teacher-forced one-step run: what the model predicts for each row from the logged row before."""

    range_cm: np.ndarray  # [T] predicted
    bearing: np.ndarray  # [T]
    touched: np.ndarray  # bool [T], the predicted step touched a wall
    free: np.ndarray  # bool [T], free-space tick
    before: RobotState  # [T] robots: the logged state at the start of each tick (pose from the log)
    log_xy: np.ndarray  # [T, 2] the logged positions


def _single(worlds: WorldBatch, world: int) -> RobotState:
    return new_state(worlds, [world], np.array([START_POSE]))


def _rows(state: RobotState, rows: np.ndarray) -> RobotState:
    """A RobotState made of the given rows of `state`."""
    return RobotState(*(getattr(state, name)[rows].copy() for name in STATE_ARRAYS))


def predict_one_step(log: ArgosLog, worlds: WorldBatch, world: int, physics: str = "argos") -> Prediction:
    """Step the model from every logged pose (teacher forcing), one tick at a time, with the logged speeds.

    The heading is the model's own (contact never changes it, so it is the dead reckoning of the logged
    wheel speeds), the position is reset to the logged one after each tick, the velocity state is kept.
    """
    engine = Engine(
        worlds, EVOLVED_12, EpisodeParams(success_radius_m=0.0, time_limit_ticks=NO_LIMIT, physics=physics)
    )
    commands = log.commands()
    n = log.ticks
    state = _single(worlds, world)
    before = [state]
    range_cm, bearing = np.zeros(n), np.zeros(n)
    touched = np.zeros(n, dtype=bool)
    log_xy = np.zeros((n, 2))
    for t in range(n):
        state = state.copy()
        state.collided[:] = False
        state, obs = engine.step(state, commands[t : t + 1])
        range_cm[t], bearing[t], touched[t] = obs.range_cm[0], obs.bearing[0], state.collided[0]
        log_xy[t] = position_from_log(log.range_cm[t : t + 1], log.bearing[t : t + 1], state.yaw)[0]
        state.x[0], state.y[0] = log_xy[t]
        before.append(state)
    near = np.any((log.proximity_m > 0.0) & (log.proximity_m < FREE_RAY_MIN_M), axis=1)
    free = ~touched & ~near & ~np.concatenate([[False], near[:-1]])
    starts = before[:-1]
    stacked = RobotState(*(np.concatenate([getattr(s, name) for s in starts]) for name in STATE_ARRAYS))
    return Prediction(range_cm, bearing, touched, free, stacked, log_xy)


def errors(log: ArgosLog, rows: np.ndarray, range_cm: np.ndarray, bearing: np.ndarray) -> np.ndarray:
    """float64 [K, 2]: (range cm, bearing rad) errors of predictions for the given rows (bearing wrapped)."""
    return np.column_stack([range_cm - log.range_cm[rows], wrap_angles(bearing - log.bearing[rows])])


def rms(values: np.ndarray) -> np.ndarray:
    """Column-wise root mean square (NaN for no rows)."""
    if values.shape[0] == 0:
        return np.full(values.shape[1:], np.nan)
    return np.sqrt(np.mean(values**2, axis=0))


def predict_ahead(
    log: ArgosLog,
    worlds: WorldBatch,
    prediction: Prediction,
    starts: np.ndarray,
    ticks: int,
    physics: str = "argos",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From the logged state at the start of each row in `starts` (0-based), `ticks` steps with the logged
    speeds, all windows as one batch: (range_cm, bearing, xy [K, 2]) at row start + ticks − 1."""
    starts = np.asarray(starts, dtype=np.int64)
    if starts.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros((0, 2))
    engine = Engine(
        worlds, EVOLVED_12, EpisodeParams(success_radius_m=0.0, time_limit_ticks=NO_LIMIT, physics=physics)
    )
    state = _rows(prediction.before, starts)
    commands = log.commands()
    obs = None
    for k in range(ticks):
        state, obs = engine.step(state, commands[starts + k])
    assert obs is not None
    return obs.range_cm, obs.bearing, np.column_stack([state.x, state.y])


def free_windows(free: np.ndarray, ticks: int) -> np.ndarray:
    """0-based start rows of every window of `ticks` consecutive free rows."""
    counts = np.concatenate([[0], np.cumsum(free.astype(np.int64))])
    starts = np.arange(free.size - ticks + 1)
    return starts[counts[starts + ticks] - counts[starts] == ticks]


def closed_loop_agreement(
    log: ArgosLog,
    worlds: WorldBatch,
    world: int,
    policy: BatchedPolicy,
    log_xy: np.ndarray,
    physics: str = "argos",
) -> int | None:
    """Run `policy` from the start for the log's length; the first tick (1-based) more than 1 mm off the
    logged position, None if it never leaves."""
    params = EpisodeParams(success_radius_m=0.0, time_limit_ticks=log.ticks, physics=physics)
    results = run_episodes(
        worlds, EVOLVED_12, params, policy, [world], start=np.array([START_POSE]), record_trajectories=True
    )
    assert results.trajectories is not None
    simulated = results.trajectories[0][1:]
    off = np.flatnonzero(np.hypot(*(simulated - log_xy).T) > AGREEMENT_M)
    return int(off[0]) + 1 if off.size else None


@dataclass(frozen=True)
class Span:
    """An open-loop span of a log (1-based ticks): predict from the pose at `first` to `last`."""

    log: str
    first: int
    last: int

    @classmethod
    def parse(cls, text: str) -> Span:
        """`NAME:FIRST:LAST`, e.g. `debugtyner_0:2375:2525`."""
        parts = text.split(":")
        if (
            len(parts) != 3
            or not parts[1].isdigit()
            or not parts[2].isdigit()
            or int(parts[1]) >= int(parts[2])
        ):
            raise ValueError(f"span {text!r}: expected NAME:FIRST:LAST with ticks FIRST < LAST")
        return cls(parts[0], int(parts[1]), int(parts[2]))


def span_error_cm(
    log: ArgosLog, worlds: WorldBatch, prediction: Prediction, span: Span, physics: str = "argos"
) -> float:
    """Position error (cm) at tick `span.last` of the open-loop prediction from the logged `span.first`."""
    if not 1 <= span.first < span.last <= log.ticks:
        raise ValueError(f"span {span.log}:{span.first}:{span.last}: the log has ticks 1..{log.ticks}")
    # The state at the start of row `first` (0-based) is the logged pose after tick `first`.
    _, _, xy = predict_ahead(log, worlds, prediction, np.array([span.first]), span.last - span.first, physics)
    return float(100.0 * np.hypot(*(xy[0] - prediction.log_xy[span.last - 1])))


def fidelity_report(
    log: ArgosLog,
    worlds: WorldBatch,
    world: int,
    *,
    policy: BatchedPolicy | None = None,
    spans: tuple[Span, ...] = (),
    ahead_ticks: int = 50,
    physics: str = "argos",
) -> dict[str, Any]:
    """Every figure for one log (see the module docstring), as a JSON-ready dict."""
    prediction = predict_one_step(log, worlds, world, physics)
    rows = np.flatnonzero(prediction.free)
    one = rms(errors(log, rows, prediction.range_cm[rows], prediction.bearing[rows]))
    starts = free_windows(prediction.free, ahead_ticks)
    ahead_range, ahead_bearing, _ = predict_ahead(log, worlds, prediction, starts, ahead_ticks, physics)
    ahead = rms(errors(log, starts + ahead_ticks - 1, ahead_range, ahead_bearing))
    report: dict[str, Any] = {
        "log": log.name,
        "environment": worlds.names[world],
        "physics": physics,
        "ticks": log.ticks,
        "free_ticks": int(rows.size),
        "one_step_range_rms_cm": float(one[0]),
        "one_step_bearing_rms_rad": float(one[1]),
        "ahead_ticks": ahead_ticks,
        "ahead_windows": int(starts.size),
        "ahead_range_rms_cm": float(ahead[0]),
        "ahead_bearing_rms_rad": float(ahead[1]),
        "spans": [
            {
                "first": s.first,
                "last": s.last,
                "position_error_cm": span_error_cm(log, worlds, prediction, s, physics),
            }
            for s in spans
            if s.log == log.name
        ],
    }
    if policy is not None:
        report["closed_loop_off_tick"] = closed_loop_agreement(
            log, worlds, world, policy, prediction.log_xy, physics
        )
    return report
