"""The batched core behind neatnav's Gymnasium environments: N robots on footbot_sim's episode stepper.

Both the single environments (N = 1) and the vector environment (N = num_envs, one engine call per step)
run this class, so they behave identically. One step = one 0.1 s tick of footbot_sim's engine.

- Observation: the controller's normalised input vector (`neatgru_controller.policy.network_inputs`), in
  [0, 1]: bias 1, goal range / 13.5 m (saturating at 1), the bearing as (right, left) fractions of a
  turn, then one input per proximity ray, 1 − distance / ray length (0 = nothing seen). The no-bearing
  arena sees only (bias, range).
- Action: the two wheel speeds normalised to [−1, 1] (left, right); ±1 = ±34.35 cm/s. Values outside
  are clipped; NaN/inf or a wrong shape raise ValueError.
- Reward: by default only at the episode's end, the paper's fitness (maze: 1/√T if the goal is reached,
  T = (path + 1 m) / A*, ÷10 after a crash; arena: (19.799 m − final distance)³, (… / 10)³ after a
  crash). `progress_reward` adds that many reward units per metre the robot gets closer to the goal,
  each step (0 by default).
- `terminated` when the robot is within `success_radius_m` of the goal; `truncated` at the time limit.
  A crash is recorded (`info["collided"]`) and divides the fitness but does not end the episode.
- Reset: the robot starts at the maze's start pose (arena: (−2.5, −2.5) facing one of 0, π/2, π, 3π/2,
  5π/4 rad, drawn from the environment's RNG), and the first tick runs with both wheels at 0, as in
  ARGoS and `footbot_sim.run_episodes`, so a controller sees the same observations in both. Reset
  options: `maze_index` (which maze of the pool, or one per robot of a vector env; default random) and
  `yaw` (start heading in rad).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from footbot_sim.constants import TICKS_PER_S

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.bounds import MAX_TIME_LIMIT_S
from evolution_manager.experiment.registry import get_experiment
from evolution_manager.experiment.tasks import TEST_RADIUS_M, TRAINING_RADIUS_M, Outcomes, TrialSet

# (observations, rewards, terminated, truncated, info) of N robots
StepResult = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]


@dataclass(frozen=True)
class GymTask:
    """One family of environments: an experiment's observation (its I/O) and reward (its fitness).

    `own_trials`: the robot starts where the experiment's trials start (the arena at its start yaws);
    else in mazes given by the `maze` / generator options, seeing any preset with range and bearing.
    """

    key: str  # the `task` of `make_settings` and EnvSettings: "maze" | "arena"
    env_name: str  # as errors name it, e.g. "FootbotMaze-v0"
    experiment: str  # the experiment whose I/O and fitness it runs (experiment.registry)
    success_radius_m: float  # the default goal radius
    own_trials: bool

    @property
    def spec(self) -> Experiment:
        """The experiment object."""
        return get_experiment(self.experiment)


# The environments' tasks are the paper's experiments: "maze" = bearing (the test protocol's 1 m radius),
# "arena" = no-bearing (its training trials and radius).
GYM_TASKS = {
    task.key: task
    for task in (
        GymTask("maze", "FootbotMaze-v0", "bearing", TEST_RADIUS_M, own_trials=False),
        GymTask("arena", "FootbotArena-v0", "no-bearing", TRAINING_RADIUS_M, own_trials=True),
    )
}
TASKS = tuple(GYM_TASKS)


def sensor_presets() -> dict[str, Any]:
    """The footbot_sim sensor presets a maze environment may see by name (those with range and bearing)."""
    from footbot_sim import sensors

    return {
        name.lower(): value
        for name, value in vars(sensors).items()
        if isinstance(value, sensors.SensorConfig) and name.isupper() and value.range and value.bearing
    }


class EnvOptionError(ValueError):
    """A bad environment option (the message names the environment, the option and the problem)."""


@dataclass(frozen=True, eq=False)
class EnvSettings:
    """What every robot of a batch runs (resolved from the `make` options by `make_settings`)."""

    task: str  # a GYM_TASKS key: "maze" (goal bearing and proximity rays) or "arena" (goal range only)
    environments: tuple[Any, ...]  # footbot_sim Environment, the pool an episode draws its maze from
    astar_m: np.ndarray  # float64 [n_environments], original A* length in m (NaN in the arena)
    sensors: Any  # footbot_sim SensorConfig
    time_limit_ticks: int  # 0.1 s ticks
    success_radius_m: float
    progress_reward: float  # reward units per metre of progress towards the goal
    start_yaws: tuple[float, ...] | None  # rad; None = each environment's own start pose

    @property
    def spec(self) -> Experiment:
        """The experiment of the task: its I/O (the observation) and fitness (the reward)."""
        return GYM_TASKS[self.task].spec

    @property
    def task_io(self) -> str:
        """The experiment (controller I/O) of the task: "bearing" (maze) or "no-bearing" (arena)."""
        return GYM_TASKS[self.task].experiment

    @property
    def n_inputs(self) -> int:
        """Length of the observation vector (bias included): the experiment's own, or with bearing
        inputs, one per ray of the sensors seen."""
        from neatgru_controller.task_io import N_BEARING_INPUTS

        io = self.spec.io
        return N_BEARING_INPUTS + self.sensors.n_rays if io.uses_bearing else io.n_inputs


def _finite_number(name: str, option: str, value: Any, *, minimum: float, strict: bool) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > minimum if strict else value >= minimum)
    if not ok:
        relation = ">" if strict else ">="
        raise EnvOptionError(
            f"{name}: option {option!r} must be a finite number {relation} {minimum}, got {value!r}"
        )
    return float(value)


def _load_mazes(name: str, maze: Any, generator_seed: Any, n_mazes: Any) -> list[Any]:
    from footbot_sim.environment import Environment, generate_environment, load_environment
    from footbot_sim.envset import environment_files

    if maze is None:
        if isinstance(generator_seed, bool) or not isinstance(generator_seed, int) or generator_seed < 0:
            raise EnvOptionError(
                f"{name}: option 'generator_seed' must be an integer >= 0, got {generator_seed!r}"
            )
        if isinstance(n_mazes, bool) or not isinstance(n_mazes, int) or n_mazes < 1:
            raise EnvOptionError(f"{name}: option 'n_mazes' must be an integer >= 1, got {n_mazes!r}")
        return [generate_environment(generator_seed + i) for i in range(n_mazes)]
    items = list(maze) if isinstance(maze, list | tuple) else [maze]
    if not items:
        raise EnvOptionError(f"{name}: option 'maze' is an empty list")
    envs: list[Any] = []
    for item in items:
        if isinstance(item, Environment):
            envs.append(item)
        elif isinstance(item, str | Path):
            envs.extend(load_environment(path) for path in environment_files([item]))
        else:
            raise EnvOptionError(
                f"{name}: option 'maze' must be a file, a directory, an Environment or a "
                f"list of them, got {type(item).__name__}"
            )
    return envs


def _sensors(name: str, sensors: Any) -> Any:
    from footbot_sim.sensors import SensorConfig

    if isinstance(sensors, str):
        presets = sensor_presets()
        if sensors.lower() not in presets:
            raise EnvOptionError(
                f"{name}: option 'sensors' must be one of {', '.join(presets)} "
                f"or a SensorConfig, got {sensors!r}"
            )
        return presets[sensors.lower()]
    if not isinstance(sensors, SensorConfig):
        raise EnvOptionError(f"{name}: option 'sensors' must be a preset name or a SensorConfig")
    if not (sensors.range and sensors.bearing):
        raise EnvOptionError(f"{name}: option 'sensors' must measure the goal range and bearing")
    return sensors


def make_settings(
    task: str,
    *,
    maze: Any = None,
    generator_seed: int = 0,
    n_mazes: int = 1,
    sensors: Any = "evolved_12",
    time_limit_s: float | None = None,
    success_radius_m: float | None = None,
    progress_reward: float = 0.0,
) -> EnvSettings:
    """Resolve and check the options of `FootbotMaze-v0` (task "maze") or `FootbotArena-v0` ("arena").

    maze: a maze file (PNG or neatnav JSON), a directory of them, an Environment, or a list of these;
    None = `n_mazes` mazes from the generator, seeds `generator_seed` … `generator_seed + n_mazes − 1`.
    Each reset draws one maze of the pool. time_limit_s: episode limit in seconds (default 300 maze, 80
    arena); success_radius_m: goal radius in m (default 1.0 maze, the paper's test protocol; 0.32 arena).
    """
    if task not in GYM_TASKS:
        raise EnvOptionError(f"unknown task {task!r} (expected one of {', '.join(TASKS)})")
    gym_task = GYM_TASKS[task]
    name, spec = gym_task.env_name, gym_task.spec
    limit_s = spec.time_limit_s if time_limit_s is None else time_limit_s
    limit_s = _finite_number(name, "time_limit_s", limit_s, minimum=0.0, strict=True)
    if limit_s > MAX_TIME_LIMIT_S:  # 1e300 s would overflow the tick count
        raise EnvOptionError(
            f"{name}: option 'time_limit_s' must be a finite number in (0, {MAX_TIME_LIMIT_S:g}], "
            f"got {limit_s!r}"
        )
    ticks = max(1, round(limit_s * TICKS_PER_S))
    radius = gym_task.success_radius_m if success_radius_m is None else success_radius_m
    radius = _finite_number(name, "success_radius_m", radius, minimum=0.0, strict=True)
    shaping = _finite_number(name, "progress_reward", progress_reward, minimum=0.0, strict=False)
    if gym_task.own_trials:  # the experiment's trials: its environments, robots from their start yaws
        trials = spec.trials(_TrialRecipe(0, spec.trials_per_generation), 0)
        envs = tuple(trials.environments)
        astar = np.full(len(envs), np.nan)  # fixed starts: the fitness reads no A* length
        yaws = tuple(float(yaw) for yaw in trials.start[:, 2])
        return EnvSettings(task, envs, astar, spec.io.sensor_config, ticks, radius, shaping, yaws)
    from footbot_sim.astar import astar_original_m

    envs = tuple(_load_mazes(name, maze, generator_seed, n_mazes))
    astar = np.array([astar_original_m(env) for env in envs], dtype=np.float64)
    return EnvSettings(task, envs, astar, _sensors(name, sensors), ticks, radius, shaping, None)


@dataclass(frozen=True)
class _TrialRecipe:
    """The task fields an experiment builds its trials from (experiment.trials.TrialRecipe)."""

    seed: int
    n_trials: int
    extra: dict[str, Any] = dataclasses.field(default_factory=dict)


def check_actions(action: Any, n: int, single: bool) -> np.ndarray:
    """Normalised actions as float64 [n, 2] clipped to [−1, 1]; ValueError for a wrong shape or NaN/inf."""
    expected = (2,) if single else (n, 2)
    if np.iscomplexobj(action):  # float64 conversion would silently drop the imaginary part
        raise ValueError(f"action: expected real numbers, got a complex array of shape {np.shape(action)}")
    try:
        values = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action: expected a float array of shape {expected}, got {action!r}") from None
    if values.shape != expected:
        raise ValueError(
            f"action: expected shape {expected} (left, right wheel in [-1, 1]), got {values.shape}"
        )
    if not np.isfinite(values).all():
        raise ValueError("action: wheel commands must be finite numbers (got NaN or inf)")
    return np.clip(values.reshape(n, 2), -1.0, 1.0)


class FootbotBatch:
    """N independent episodes stepped together (one footbot_sim kernel call per step).

    `autoreset=True` (the vector environment) resets a robot on the step after its episode ended, as
    gymnasium's next-step autoreset mode: that step ignores its action, returns the first observation of
    the new episode with reward 0, and neither `terminated` nor `truncated`.
    """

    def __init__(self, settings: EnvSettings, n: int, *, autoreset: bool) -> None:
        from footbot_sim.constants import MAX_WHEEL_CM_S
        from footbot_sim.engine import EpisodeParams
        from footbot_sim.world import WorldBatch

        self.settings = settings
        self.n = int(n)
        self.autoreset = autoreset
        self.worlds = WorldBatch.from_environments(list(settings.environments))
        self.params = EpisodeParams(
            success_radius_m=settings.success_radius_m, time_limit_ticks=settings.time_limit_ticks
        )
        self.wheel_scale_cm_s = float(MAX_WHEEL_CM_S)
        self._proximity_scale = None
        from neatgru_controller.policy_kernel import PROXIMITY_RANGE_M

        if settings.spec.io.uses_bearing and settings.sensors.ray_length_m != PROXIMITY_RANGE_M:
            # The controller's inputs are defined for 0.1 m rays: longer rays are rescaled to the same [0, 1].
            self._proximity_scale = PROXIMITY_RANGE_M / settings.sensors.ray_length_m
        self.stepper: Any = None
        self.pending = np.zeros(self.n, dtype=bool)  # episodes that ended last step (reset on this one)
        self.distance_m = np.zeros(self.n)

    # ---- episodes --------------------------------------------------------------------------------------
    def _draw_starts(
        self, rng: np.random.Generator, count: int, options: dict[str, Any] | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """(world index int32 [count], start pose float64 [count, 3]) for `count` new episodes."""
        options = options or {}
        n_worlds = self.worlds.n
        index = options.get("maze_index")
        world: np.ndarray
        if index is None:
            world = rng.integers(0, n_worlds, size=count) if n_worlds > 1 else np.zeros(count, dtype=np.int64)
        else:  # one maze for every robot, or one per robot (vector env: a sequence of num_envs indices)
            given = np.asarray(index)
            shape_ok = given.ndim == 0 or given.shape == (count,)
            world = np.broadcast_to(given, (count,)) if shape_ok else np.zeros(0)
            integral = not isinstance(index, bool) and np.issubdtype(world.dtype, np.integer)
            if not integral or world.min() < 0 or world.max() >= n_worlds:
                raise ValueError(
                    f"reset: option 'maze_index' must be an integer in [0, {n_worlds}) or "
                    f"{count} of them, got {index!r}"
                )
        start = self.worlds.start[world].copy()
        yaws = self.settings.start_yaws
        yaw = options.get("yaw")
        if yaw is not None:
            start[:, 2] = _finite_number("reset", "yaw", yaw, minimum=-math.inf, strict=True)
        elif yaws is not None:
            start[:, 2] = np.asarray(yaws)[rng.integers(0, len(yaws), size=count)]
        return world.astype(np.int32), start

    def reset(self, rng: np.random.Generator, options: dict[str, Any] | None = None) -> np.ndarray:
        """Start every episode afresh; returns the observations after the first (zero-command) tick."""
        from footbot_sim.engine import EpisodeStepper, new_state

        world, start = self._draw_starts(rng, self.n, options)
        state = new_state(self.worlds, world, start)
        self.stepper = EpisodeStepper(self.worlds, self.settings.sensors, self.params, state)
        self.stepper.step(np.zeros((self.n, 2)))  # tick 1 with both wheels at 0, as in ARGoS
        self.pending[:] = False
        self.distance_m = self._distance()
        self._rng = rng
        return self.observations()

    def _restart(self, robots: np.ndarray) -> None:
        """Put `robots` (bool mask) back at a start pose, in place: the stepper keeps its arrays."""
        from footbot_sim.engine import RobotState, new_state

        count = int(robots.sum())
        world, start = self._draw_starts(self._rng, count, None)
        fresh = new_state(self.worlds, world, start)
        state = self.stepper.state
        for f in dataclasses.fields(RobotState):  # every field, whatever the engine keeps per robot
            getattr(state, f.name)[robots] = getattr(fresh, f.name)

    def step(self, action: np.ndarray) -> StepResult:
        """One tick with `action` float64 [n, 2] in [−1, 1] (checked); (obs, reward, term, trunc, info)."""
        if self.stepper is None:
            raise RuntimeError("call reset() before step()")
        state = self.stepper.state
        wheels = action * self.wheel_scale_cm_s
        restarted = self.pending.copy() if self.autoreset else np.zeros(self.n, dtype=bool)
        if restarted.any():
            self._restart(restarted)
            wheels[restarted] = 0.0  # the new episode's first tick, as in reset()
        was_done = state.done.copy()
        self.stepper.step(wheels)
        distance = self._distance()
        reward = self.settings.progress_reward * (self.distance_m - distance)
        reward[restarted | was_done] = 0.0
        self.distance_m = distance
        ended = state.done & ~was_done & ~restarted
        fitness = np.full(self.n, np.nan)
        if ended.any():
            fitness[ended] = self._fitness(ended)
            reward[ended] += fitness[ended]
        terminated = state.done & state.success & ~restarted
        truncated = state.done & ~state.success & ~restarted
        if self.autoreset:
            self.pending = state.done.copy()
        info = {
            "success": state.success.copy(),
            "collided": state.collided.copy(),
            "distance_m": distance,
            "path_length_m": state.path_length.copy(),
            "fitness": fitness,
            "_fitness": ended,
        }
        return self.observations(), reward, terminated, truncated, info

    # ---- readings ------------------------------------------------------------------------------------
    def _distance(self) -> np.ndarray:
        s = self.stepper.state
        goal = self.worlds.goal[s.world]
        return np.hypot(goal[:, 0] - s.x, goal[:, 1] - s.y)

    def _fitness(self, robots: np.ndarray) -> np.ndarray:
        """The experiment's fitness of each robot's episode (the robots as the trials of one genome)."""
        s = self.stepper.state
        outcomes = Outcomes(
            success=s.success[robots][None, :],
            collided=s.collided[robots][None, :],
            steps=s.steps[robots][None, :],
            path_length_m=s.path_length[robots][None, :],
            final_distance_m=self.distance_m[robots][None, :],
        )
        world = s.world[robots]
        starts = np.zeros((world.size, 3))  # scoring reads the outcomes and the A* lengths only
        trials = TrialSet(list(self.settings.environments), world, starts, self.settings.astar_m[world])
        return self.settings.spec.score(outcomes, trials)[0]

    def observations(self) -> np.ndarray:
        """float64 [n, n_inputs]: the controller's normalised inputs after the last tick."""
        from neatgru_controller.policy import network_inputs

        obs = self.stepper.observation()
        if self._proximity_scale is not None:
            obs = obs._replace(proximity=obs.proximity * self._proximity_scale)
        values = network_inputs(obs, self.settings.task_io, self.settings.n_inputs)
        return np.clip(values, 0.0, 1.0, out=values)


def maze_names(settings: EnvSettings) -> Sequence[str]:
    """The maze names of the pool, in pool order (for `reset(options={"maze_index": k})`)."""
    return [env.name for env in settings.environments]
