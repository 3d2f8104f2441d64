"""The batched Foot-bot engine: N independent robots in N (possibly shared) worlds, one tick per call.

One tick, in ARGoS order (facts §4): apply the commanded (left, right) wheel speeds in cm/s, advance 0.1 s
with contact against walls, set the sticky crash flag, end on `distance < success_radius` or on the time
limit, then sense.

Motion model (`EpisodeParams.physics = "argos"`, the default): the closed form of ARGoS dynamics2d
(argos-dynamics-facts §2), which reproduces the per-tick ARGoS logs to their print precision. The robot is
dragged by a force-limited velocity joint towards a target: V* = ½(v_l + v_r) along the heading at the
start of the tick and ω* = (v_r − v_l)/0.14f, with v = wheel cm/s × 0.01f (ARGoS's float constants, exactly);
both wheels at 0 mean rest. The world-frame velocity (vx, vy) and the angular speed ω are state, carried
from tick to tick (`RobotState.vx/vy/omega`, 0 at reset). Each of 10 substeps of 0.01 s advances the pose
with the current velocity, then moves the velocity toward V* by at most 0.0892857 m/s (15 N on 1.68 kg),
then applies the wall contacts, then sets ω = ω*. So the first substep of a tick still moves with the
previous tick's velocity, and a start from rest takes 4 substeps. Each wheel is clamped to
±`max_wheel_cm_s` first (None = no clamp); NaN/±inf wheel commands read as 0.

Contact model (ARGoS): walls are the solid cells of the `WorldBatch` (exactly the union of the wall
squares); the body is a disc of radius 0.085036758f. Coulomb friction μ = 0.07 between robot and wall
(0.7 × 0.1), no bounce and no push-out: per substep and contact with outward normal n, a velocity with
V·n < 0 loses its inward part j = −V·n and its tangential part shrinks by min(|V_t|, 0.07·j). The overlap
made by the substep that hit (up to |V|·0.01 s, 3.4 mm at full speed) is kept, below Chipmunk's 0.1 m
slop; the robot only stops approaching. Pushing into a wall at angle θ from its inward normal, the robot
slides at v·(sin θ − 0.07·cos θ) and sticks below θ ≈ 4°. The heading is never changed by contact. The
crash flag is set whenever the disc is within 1e-9 m of (or overlaps) a wall at a substep. Robots do not
collide with each other (every robot runs its own episode).

`physics = "kinematic"` keeps the former model: the robot moves exactly at its commanded unicycle speeds
(v = (l + r)/200 m/s, ω = (r − l)/14 rad/s, position with the heading at the start of the tick), split
into ≤ 2 cm substeps, each followed by a frictionless projection out of the walls (no penetration).

Sensing: rays are cast box by box against the wall squares, and a square containing the ray's start is
skipped (Chipmunk 6 registers a box only where a segment enters it from outside): a ray that starts
inside a wall, which only happens while touching it, reads the next face it enters from outside.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from footbot_sim.constants import BODY_RADIUS_M, MAX_WHEEL_CM_S
from footbot_sim.constants import DT_S as DT_S  # re-exported: the nodes pace ticks with engine.DT_S
from footbot_sim.sensors import SensorConfig
from footbot_sim.world import WorldBatch

PHYSICS_MODELS = ("argos", "kinematic")  # index = the kernels' PHYSICS_ARGOS / PHYSICS_KINEMATIC
# Below this many robots a tick is cheaper on the calling thread than waking the thread pool
# (~0.6 µs per robot-step against tens of µs to start a parallel region).
PARALLEL_MIN_ROBOTS = 128


@dataclass
class EpisodeParams:
    """Episode rules shared by every robot of a batch: stop radius, time limit, wheel clamp, physics."""

    success_radius_m: float = 1.0
    time_limit_ticks: int = 3000  # 300 s at 10 Hz
    # Clamp of each wheel; None = no clamp (I-Bug's ROS bridge does not saturate: its 0.8 m arcs need
    # 37.3 cm/s on the outer wheel).
    max_wheel_cm_s: float | None = MAX_WHEEL_CM_S
    # "argos": the ARGoS dynamics2d drive and contact (the default); "kinematic": the unicycle model.
    physics: str = "argos"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.success_radius_m) and self.success_radius_m >= 0):
            raise ValueError(
                f"EpisodeParams: field 'success_radius_m' must be >= 0, got {self.success_radius_m}"
            )
        if int(self.time_limit_ticks) != self.time_limit_ticks or self.time_limit_ticks < 1:
            raise ValueError(
                "EpisodeParams: field 'time_limit_ticks' must be an integer >= 1, "
                f"got {self.time_limit_ticks!r}"
            )
        if self.max_wheel_cm_s is not None and not (self.max_wheel_cm_s >= 0):
            raise ValueError(
                f"EpisodeParams: field 'max_wheel_cm_s' must be >= 0 or None, got {self.max_wheel_cm_s}"
            )
        if self.physics not in PHYSICS_MODELS:
            raise ValueError(
                f"EpisodeParams: field 'physics' must be one of {', '.join(PHYSICS_MODELS)}, "
                f"got {self.physics!r}"
            )

    @property
    def wheel_clamp(self) -> float:
        """The wheel clamp in cm/s as a float (inf when `max_wheel_cm_s` is None)."""
        return np.inf if self.max_wheel_cm_s is None else float(self.max_wheel_cm_s)


@dataclass
class RobotState:
    """Structure of arrays, one row per robot."""

    world: np.ndarray  # int32 [N], index into the WorldBatch
    x: np.ndarray  # float64 [N]
    y: np.ndarray
    yaw: np.ndarray  # in [-π, π)
    collided: np.ndarray  # bool [N], sticky crash flag
    done: np.ndarray  # bool [N], success or time limit reached
    success: np.ndarray  # bool [N]
    steps: np.ndarray  # int32 [N], ticks simulated
    path_length: np.ndarray  # float64 [N], metres travelled by the centre
    # The drive's state, carried between ticks (0 at reset): world-frame velocity (m/s), angular speed
    # (rad/s). None in the constructor means 0.
    vx: np.ndarray = None  # type: ignore[assignment]
    vy: np.ndarray = None  # type: ignore[assignment]
    omega: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        for name in ("vx", "vy", "omega"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros(self.x.shape[0], dtype=np.float64))

    @property
    def n(self) -> int:
        """Number of robots."""
        return int(self.x.shape[0])

    def copy(self) -> RobotState:
        """A deep copy (every array copied), so that `step` never modifies its input."""
        return RobotState(
            self.world.copy(),
            self.x.copy(),
            self.y.copy(),
            self.yaw.copy(),
            self.collided.copy(),
            self.done.copy(),
            self.success.copy(),
            self.steps.copy(),
            self.path_length.copy(),
            self.vx.copy(),
            self.vy.copy(),
            self.omega.copy(),
        )


class Observation(NamedTuple):
    """What the controller sees after a tick."""

    proximity: np.ndarray  # float64 [N, n_rays], metres from the ray start, 0 = nothing
    range_cm: np.ndarray  # float64 [N], centre-to-centre distance to the goal through walls (0 if disabled)
    bearing: np.ndarray  # float64 [N], goal direction in the robot frame, CCW positive (0 if disabled)
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    collided: np.ndarray
    done: np.ndarray


def _kernels() -> Any:
    # numba is imported only when something is simulated (CLI start-up stays fast).
    from footbot_sim import _kernels

    return _kernels


def _ray_tables(sensors: SensorConfig) -> tuple[np.ndarray, np.ndarray]:
    angles = sensors.angles_array()
    return np.cos(angles), np.sin(angles)


def _check_world_index(worlds: WorldBatch, world_index: Any) -> np.ndarray:
    index = np.atleast_1d(np.asarray(world_index))
    if index.ndim != 1 or index.size == 0 or not np.issubdtype(index.dtype, np.integer):
        raise ValueError(
            f"world_index: expected a non-empty 1-D integer array, got {index.dtype} {index.shape}"
        )
    if index.min() < 0 or index.max() >= worlds.n:
        raise ValueError(
            f"world_index: values must be in [0, {worlds.n}), got [{index.min()}, {index.max()}]"
        )
    return index.astype(np.int32)


def _check_start(start: Any, n: int) -> np.ndarray:
    poses = np.asarray(start, dtype=np.float64)
    if poses.shape != (n, 3):
        raise ValueError(f"start: expected shape ({n}, 3) (x, y, yaw per robot), got {poses.shape}")
    if not np.all(np.isfinite(poses)):
        raise ValueError("start: poses must be finite numbers")
    return poses


def check_wheels(wheel_cm_s: Any, n: int) -> np.ndarray:
    """Wheel commands as float64 [n, 2] (left, right) in cm/s; wrong shape -> ValueError."""
    try:
        wheels = np.asarray(wheel_cm_s, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"wheel_cm_s: expected float64 [{n}, 2] wheel speeds in cm/s ({exc})") from exc
    if wheels.shape != (n, 2):
        raise ValueError(f"wheel_cm_s: expected shape ({n}, 2) (left, right per robot), got {wheels.shape}")
    return np.ascontiguousarray(wheels)


# Every per-robot array of a RobotState, in constructor order.
STATE_ARRAYS = (
    "world",
    "x",
    "y",
    "yaw",
    "collided",
    "done",
    "success",
    "steps",
    "path_length",
    "vx",
    "vy",
    "omega",
)


def _check_state(worlds: WorldBatch, state: RobotState) -> None:
    # The kernels do not bounds-check: a foreign or hand-made state must not index past the worlds.
    if state.n == 0 or int(state.world.min()) < 0 or int(state.world.max()) >= worlds.n:
        raise ValueError(f"state.world: values must be in [0, {worlds.n}) for this WorldBatch")
    for name in STATE_ARRAYS[2:]:
        if getattr(state, name).shape != (state.n,):
            raise ValueError(f"state.{name}: expected shape ({state.n},), got {getattr(state, name).shape}")


def new_state(worlds: WorldBatch, world_index: Any, start: Any = None) -> RobotState:
    """A fresh RobotState at the worlds' start poses (or at `start`, float64 [N, 3])."""
    index = _check_world_index(worlds, world_index)
    poses = worlds.start[index] if start is None else _check_start(start, index.size)
    n = index.size
    return RobotState(
        world=index,
        x=poses[:, 0].copy(),
        y=poses[:, 1].copy(),
        yaw=wrap_angles(poses[:, 2]),
        collided=np.zeros(n, dtype=bool),
        done=np.zeros(n, dtype=bool),
        success=np.zeros(n, dtype=bool),
        steps=np.zeros(n, dtype=np.int32),
        path_length=np.zeros(n, dtype=np.float64),
    )


def wrap_angles(angles: np.ndarray) -> np.ndarray:
    """Angles in [-π, π) (the kernels' convention)."""
    angles = np.asarray(angles, dtype=np.float64)
    return angles - 2 * np.pi * np.floor((angles + np.pi) / (2 * np.pi))


def _empty_observation(state: RobotState, n_rays: int) -> Observation:
    n = state.n
    return Observation(
        proximity=np.zeros((n, n_rays), dtype=np.float64),
        range_cm=np.zeros(n, dtype=np.float64),
        bearing=np.zeros(n, dtype=np.float64),
        x=state.x,
        y=state.y,
        yaw=state.yaw,
        collided=state.collided,
        done=state.done,
    )


# The kernels' argument groups (see `footbot_sim._kernels`).


def _geometry(worlds: WorldBatch) -> tuple[Any, ...]:
    return (
        worlds.solid,
        worlds.clearance,
        worlds.boxes,
        worlds.box_cells,
        worlds.lower_left,
        worlds.goal,
        worlds.cell_m,
    )


def _poses(state: RobotState) -> tuple[np.ndarray, ...]:
    return state.world, state.x, state.y, state.yaw


def _drive(state: RobotState) -> tuple[np.ndarray, ...]:
    return state.vx, state.vy, state.omega


def _status(state: RobotState) -> tuple[np.ndarray, ...]:
    return state.collided, state.done, state.success, state.steps, state.path_length


def _motion(params: EpisodeParams) -> tuple[float | int, ...]:
    return (
        PHYSICS_MODELS.index(params.physics),
        params.wheel_clamp,
        BODY_RADIUS_M,
        float(params.success_radius_m),
        int(params.time_limit_ticks),
    )


def _sensing(sensors: SensorConfig) -> tuple[Any, ...]:
    try:
        return _cached_sensing(sensors)
    except TypeError:  # unhashable: ray_angles given as a list
        return _sensing_tables(sensors)


def _sensing_tables(sensors: SensorConfig) -> tuple[Any, ...]:
    ray_cos, ray_sin = _ray_tables(sensors)
    return (
        ray_cos,
        ray_sin,
        float(sensors.ray_origin_radius_m),
        float(sensors.ray_length_m),
        bool(sensors.range),
        bool(sensors.bearing),
    )


# SensorConfig is frozen and the kernels only read the ray tables: built once per configuration.
_cached_sensing = functools.lru_cache(maxsize=32)(_sensing_tables)


def _readings(obs: Observation) -> tuple[np.ndarray, ...]:
    return obs.proximity, obs.range_cm, obs.bearing


def _threaded(n_robots: int) -> bool:
    import numba  # already loaded by the kernels; imported here so that CLI start-up stays fast

    # With one numba thread (a worker process owning one core) the threaded build only adds the wake-up cost.
    return n_robots >= PARALLEL_MIN_ROBOTS and numba.get_num_threads() > 1


def observe(worlds: WorldBatch, sensors: SensorConfig, state: RobotState) -> Observation:
    """Sense without moving (what `reset` returns)."""
    obs = _empty_observation(state, sensors.n_rays)
    kernels = _kernels()
    sense = kernels.sense_batch if _threaded(state.n) else kernels.sense_serial
    sense(_geometry(worlds), _poses(state), _sensing(sensors), _readings(obs))
    return obs


def reset(
    worlds: WorldBatch, sensors: SensorConfig, world_index: Any, start: Any = None
) -> tuple[RobotState, Observation]:
    """New robots in worlds `world_index` (int [N]) at the start poses (or `start`), and their readings."""
    state = new_state(worlds, world_index, start)
    return state, observe(worlds, sensors, state)


def step(
    worlds: WorldBatch, sensors: SensorConfig, params: EpisodeParams, state: RobotState, wheel_cm_s: Any
) -> tuple[RobotState, Observation]:
    """One tick for all robots; returns a new state (the input state is not modified)."""
    wheels = check_wheels(wheel_cm_s, state.n)
    _check_state(worlds, state)
    nxt = state.copy()
    obs = _empty_observation(nxt, sensors.n_rays)
    kernels = _kernels()
    advance = kernels.step_batch if _threaded(state.n) else kernels.step_serial
    geometry, sensing = _geometry(worlds), _sensing(sensors)
    advance(
        geometry,
        _poses(nxt),
        _drive(nxt),
        _status(nxt),
        wheels,
        _motion(params),
        sensing,
        _readings(obs),
        contact_scratch(chunks(state.n)),
    )
    return nxt, obs


def chunks(n_robots: int) -> int:
    """How many chunks of robots the batch kernels split `n_robots` into (one contact scratch each)."""
    return -(-n_robots // _kernels().ROBOTS_PER_CHUNK)


def contact_scratch(n: int) -> np.ndarray:
    """float64 [n, CONTACT_SCRATCH_CELLS, 6]: n contact lists for the kernels (which never allocate)."""
    return np.empty((n, _kernels().CONTACT_SCRATCH_CELLS, 6))


class KernelArguments(NamedTuple):
    """The argument groups of the engine's per-robot kernels (`footbot_sim._kernels.move_robot` and
    `sense_robot`) for one state advanced in place: what another driver of the same physics passes them
    (the whole-episode kernel of `neatgru_controller.episode_kernel`)."""

    geometry: tuple[Any, ...]
    poses: tuple[np.ndarray, ...]
    drive: tuple[np.ndarray, ...]
    status: tuple[np.ndarray, ...]
    motion: tuple[float | int, ...]
    sensing: tuple[Any, ...]
    readings: tuple[np.ndarray, ...]


def kernel_arguments(
    worlds: WorldBatch, sensors: SensorConfig, params: EpisodeParams, state: RobotState
) -> KernelArguments:
    """The kernels' argument groups over `state` (checked against `worlds`; no robot may be done yet).

    The kernels write the state's arrays in place and the readings into fresh buffers.
    """
    _check_state(worlds, state)
    if state.done.any():
        raise ValueError("kernel_arguments: the state must start with no robot done")
    return KernelArguments(
        _geometry(worlds),
        _poses(state),
        _drive(state),
        _status(state),
        _motion(params),
        _sensing(sensors),
        _readings(_empty_observation(state, sensors.n_rays)),
    )


class EpisodeStepper:
    """`run_episodes`' engine: one state advanced in place, every piece of the kernel call built once.

    What `step` costs per tick beyond the robots' own work (validating and copying the state, fresh output
    buffers, rebuilding the argument tuples) is paid here once per episode batch. The readings persist
    between ticks, so robots already done are not sensed again; `observation()` hands out copies, so a
    policy may keep the observations it was shown. Results are those of `step`, bit for bit. The stepper
    owns `state` (the kernels trust the world indices checked here).
    """

    def __init__(
        self, worlds: WorldBatch, sensors: SensorConfig, params: EpisodeParams, state: RobotState
    ) -> None:
        try:
            arguments = kernel_arguments(worlds, sensors, params, state)
        except ValueError as exc:
            raise ValueError(str(exc).replace("kernel_arguments", "EpisodeStepper")) from None
        self.state = state
        self.n_done = 0
        # Every robot is sensed on the first tick (none is done), so the buffers start empty.
        self._readings = arguments.readings
        kernels = _kernels()
        self._advance = kernels.advance_batch if _threaded(state.n) else kernels.advance_serial
        self._fixed = (arguments.geometry, arguments.poses, arguments.drive, arguments.status)
        self._motion = arguments.motion
        self._sensing = arguments.sensing
        self._contact = contact_scratch(chunks(state.n))

    def step(self, wheel_cm_s: Any) -> int:
        """One tick with the wheel commands (checked as in `step`); returns how many robots are done."""
        wheels = check_wheels(wheel_cm_s, self.state.n)  # the kernel does not bounds-check
        geometry, poses, drive, status = self._fixed
        self._advance(
            geometry, poses, drive, status, wheels, self._motion, self._sensing, self._readings, self._contact
        )
        self.n_done = int(np.count_nonzero(self.state.done))
        return self.n_done

    def observation(self) -> Observation:
        """The readings after the last tick and the state, as fresh arrays."""
        proximity, range_cm, bearing = self._readings
        s = self.state
        return Observation(
            proximity.copy(),
            range_cm.copy(),
            bearing.copy(),
            s.x.copy(),
            s.y.copy(),
            s.yaw.copy(),
            s.collided.copy(),
            s.done.copy(),
        )


class Engine:
    """A thin object over `reset` / `step` for one WorldBatch, sensor set and episode parameters."""

    def __init__(
        self, worlds: WorldBatch, sensors: SensorConfig, params: EpisodeParams | None = None
    ) -> None:
        self.worlds = worlds
        self.sensors = sensors
        self.params = params if params is not None else EpisodeParams()

    def reset(self, world_index: Any, start: Any = None) -> tuple[RobotState, Observation]:
        """`reset` on this engine's worlds and sensors."""
        return reset(self.worlds, self.sensors, world_index, start)

    def step(self, state: RobotState, wheel_cm_s: Any) -> tuple[RobotState, Observation]:
        """`step` on this engine's worlds, sensors and episode parameters."""
        return step(self.worlds, self.sensors, self.params, state, wheel_cm_s)
