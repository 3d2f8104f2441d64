"""The study's protocol (bug-zoo-facts A12) on a list of mazes: every algorithm noise free, then each noise
sweep on the algorithms it applies to, each batch one `run_episodes` call over the I-Bug episode settings.

Robot seeds come from (run seed, maze name) only, so a robot draws the same noise whatever else shares its
batch; the same seed serves every algorithm and level on a maze (common random numbers across the sweep).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ibug_controller.bugs.policy import (
    ALGORITHMS,
    NOISE_APPLIES,
    NOISE_KINDS,
    BugParams,
    BugPolicy,
    noise_row,
    robot_seed,
)

NOISE_FREE = "none"
PROBABILITY_KINDS = ("fn", "fp")


@dataclass(frozen=True)
class NoiseSweep:
    """One noise kind (NOISE_KINDS) at several levels: sigma in m (odometry, distance) or a probability."""

    kind: str
    levels: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.kind not in NOISE_KINDS:
            raise ValueError(f"unknown noise kind {self.kind!r} (choose from {', '.join(NOISE_KINDS)})")
        if not self.levels:
            raise ValueError(f"noise {self.kind}: no levels")
        for level in self.levels:
            if not math.isfinite(level):
                raise ValueError(f"noise {self.kind}: level {level!r} is not a finite number")
            if self.kind in PROBABILITY_KINDS and not 0.0 <= level <= 1.0:
                raise ValueError(f"noise {self.kind}: probability {level:g} outside [0, 1]")
            if level < 0.0:
                raise ValueError(f"noise {self.kind}: sigma {level:g} is negative (must be >= 0)")

    @property
    def algorithms(self) -> tuple[str, ...]:
        """The algorithms this noise reaches (NOISE_APPLIES)."""
        return NOISE_APPLIES[self.kind]


def parse_noise(text: str) -> NoiseSweep:
    """`KIND:L1,L2,...` (e.g. `odometry:0.05,0.10,0.15,0.20`, `fn:0,0.5,1`) -> NoiseSweep (ValueError)."""
    kind, sep, levels = text.partition(":")
    kind = kind.strip()
    if kind not in NOISE_KINDS:
        raise ValueError(f"unknown noise kind {kind!r} in {text!r} (choose from {', '.join(NOISE_KINDS)})")
    if not sep or not levels.strip():
        raise ValueError(f"expected KIND:LEVEL[,LEVEL...], e.g. odometry:0.05,0.1, got {text!r}")
    values = []
    for item in levels.split(","):
        try:
            values.append(float(item))
        except ValueError:
            raise ValueError(f"noise {kind}: level {item.strip()!r} is not a number") from None
    return NoiseSweep(kind, tuple(values))


@dataclass
class BugRuns:
    """Every robot's outcome (`rows`, one dict per robot) and the noise-free trajectories per algorithm."""

    rows: list[dict[str, Any]]
    trajectories: dict[str, list[np.ndarray]] | None
    wall_s: float
    robot_steps: int
    params: Any  # the EpisodeParams the episodes ran with
    bug_params: BugParams
    envs: list[Any] = field(default_factory=list)  # the mazes as run (with the walls the robots met)
    sweeps: tuple[NoiseSweep, ...] = ()
    skipped: dict[str, list[str]] = field(default_factory=dict)  # noise kind -> algorithms it does not reach


def outcome_rows(
    results: Any, robots: Sequence[tuple[str, str, float, int]], envs: Sequence[Any], astar: np.ndarray
) -> list[dict[str, Any]]:
    """One row per robot k = (algorithm, noise, level, env index) of `results` (an EpisodeResults)."""
    rows = []
    for k, (a, kind, level, e) in enumerate(robots):
        path = float(results.path_length_m[k])
        rows.append(
            {
                "algorithm": a,
                "noise": kind,
                "level": float(level),
                "env": envs[e].name,
                "success": bool(results.success[k]),
                "steps": int(results.steps[k]),
                "path_m": path,
                "astar_m": float(astar[e]),
                "ratio_study": path / float(astar[e]),
                "ratio_paper": (path + 1.0) / float(astar[e]),
                "collided": bool(results.collided[k]),
                "final_distance_m": float(results.final_distance_m[k]),
            }
        )
    return rows


def astar_lengths(envs: Sequence[Any], astar_lengths_m: Sequence[float] | None) -> np.ndarray:
    """The given A* lengths (one per environment), else the original C++ A* of each."""
    if astar_lengths_m is None:
        from footbot_sim.astar import astar_original_m

        return np.array([astar_original_m(env) for env in envs], dtype=np.float64)
    astar = np.asarray(astar_lengths_m, dtype=np.float64)
    if astar.shape != (len(envs),):
        raise ValueError(f"bugs: {astar.size} A* lengths for {len(envs)} environments")
    return astar


def run_range_noise(
    name: str,
    make_policy: Callable[[int], Any],
    sensors: Any,
    envs: Sequence[Any],
    episode: Any,
    levels: Sequence[float],
    *,
    seed: int = 0,
    astar_lengths_m: Sequence[float] | None = None,
) -> tuple[list[dict[str, Any]], int]:
    """Any controller (`make_policy(n)`: a BatchedPolicy for n robots) noise free and under the zoo's
    goal-distance noise at each level (m), on `envs` as given, one batch; rows as `run_bugs` (algorithm =
    `name`, noise "none" then "distance") and the robot-steps. The seeds are the zoo's (run seed, maze), so
    robot k reads the error sequence that Com1 and Alg2 read on that maze."""
    from footbot_sim.episode import run_episodes
    from footbot_sim.world import WorldBatch

    from ibug_controller.bugs.range_noise import RangeNoisePolicy

    NoiseSweep("distance", tuple(levels))  # the same checks as --noise distance:...
    astar = astar_lengths(envs, astar_lengths_m)
    settings = [(NOISE_FREE, 0.0)] + [("distance", float(level)) for level in levels]
    robots = [(name, kind, level, e) for kind, level in settings for e in range(len(envs))]
    env_seeds = [robot_seed(seed, env.name) for env in envs]
    policy = RangeNoisePolicy(
        make_policy(len(robots)), [level for _, _, level, _ in robots], [env_seeds[e] for *_, e in robots]
    )
    index = np.array([e for *_, e in robots], dtype=np.int32)
    results = run_episodes(WorldBatch.from_environments(list(envs)), sensors, episode, policy, index)
    return outcome_rows(results, robots, envs, astar), int(results.steps.sum())


def _progress_bar(total: int, label: str) -> Any:
    from footbot_sim.progress import ProgressBar

    return ProgressBar(total, label)


def _check_algorithms(algorithms: Sequence[str]) -> list[str]:
    names = list(dict.fromkeys(algorithms))
    unknown = [a for a in names if a not in ALGORITHMS]
    if unknown or not names:
        raise ValueError(
            f"unknown bug algorithm {unknown[0] if unknown else ''!r} (choose from {', '.join(ALGORITHMS)})"
        )
    return names


def run_bugs(
    envs: Sequence[Any],
    algorithms: Sequence[str] = ALGORITHMS,
    sweeps: Sequence[NoiseSweep] = (),
    *,
    seed: int = 0,
    success_radius_m: float = 1.0,
    time_limit_ticks: int = 3000,
    walls: Any = "ibug-build",
    params: BugParams | None = None,
    astar_lengths_m: Sequence[float] | None = None,
    record_trajectories: bool = True,
    progress: bool = False,
) -> BugRuns:
    """Run the algorithms noise free and under each sweep; one robot per (algorithm, level, maze).

    Rows: algorithm, noise, level, env, success, steps, path_m, astar_m, ratio_study (path to the first
    arrival within the success radius / A*: the study's convention), ratio_paper ((path + 1 m) / A*, the
    NEAT-GRU paper's), collided, final_distance_m. A* is the original C++ convention unless given.
    """
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import IBUG_24
    from footbot_sim.world import WorldBatch

    from ibug_controller.runner import with_walls

    names = _check_algorithms(algorithms)
    envs = with_walls(list(envs), walls)
    if not envs:
        raise ValueError("bugs: no environments to run")
    astar = astar_lengths(envs, astar_lengths_m)
    bug_params = params or BugParams()
    episode = EpisodeParams(
        success_radius_m=success_radius_m, time_limit_ticks=int(time_limit_ticks), max_wheel_cm_s=None
    )
    worlds = WorldBatch.from_environments(envs)
    env_seeds = [robot_seed(seed, env.name) for env in envs]

    # One batch per noise setting family: (kind, algorithms, levels); the noise-free batch first.
    batches: list[tuple[str, list[str], tuple[float, ...]]] = [(NOISE_FREE, names, (0.0,))]
    skipped: dict[str, list[str]] = {}
    for sweep in sweeps:
        reached = [a for a in names if a in sweep.algorithms]
        skipped[sweep.kind] = [a for a in names if a not in sweep.algorithms]
        if reached:
            batches.append((sweep.kind, reached, sweep.levels))

    rows: list[dict[str, Any]] = []
    trajectories: dict[str, list[np.ndarray]] | None = None
    robot_steps = 0
    started = time.perf_counter()
    n_env = len(envs)
    for kind, batch_algorithms, levels in batches:
        combos = [(a, level) for a in batch_algorithms for level in levels]
        robots = [(a, level, e) for a, level in combos for e in range(n_env)]
        noise = np.array(
            [noise_row(None if kind == NOISE_FREE else kind, level) for _, level, _ in robots],
            dtype=np.float64,
        )
        policy = BugPolicy(
            [a for a, _, _ in robots],
            noise=noise,
            seeds=[env_seeds[e] for _, _, e in robots],
            params=bug_params,
        )
        record = record_trajectories and kind == NOISE_FREE
        bar = _progress_bar(len(robots), f"bugs {kind}") if progress else None
        results = run_episodes(
            worlds,
            IBUG_24,
            episode,
            policy,
            np.array([e for _, _, e in robots], dtype=np.int32),
            record_trajectories=record,
            progress=bar,
        )
        if bar is not None:
            bar.close()
        robot_steps += int(results.steps.sum())
        rows += outcome_rows(results, [(a, kind, level, e) for a, level, e in robots], envs, astar)
        if record and results.trajectories is not None:
            trajectories = {
                a: results.trajectories[j * n_env : (j + 1) * n_env] for j, a in enumerate(batch_algorithms)
            }
    return BugRuns(
        rows=rows,
        trajectories=trajectories,
        wall_s=time.perf_counter() - started,
        robot_steps=robot_steps,
        params=episode,
        bug_params=bug_params,
        envs=envs,
        sweeps=tuple(sweeps),
        skipped=skipped,
    )
