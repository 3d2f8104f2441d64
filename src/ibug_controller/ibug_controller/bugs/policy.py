"""`BugPolicy`: the bug-algorithm zoo as one footbot_sim BatchedPolicy, any mix of algorithms in one batch.

Every robot carries its algorithm, its configuration row (distances, named variants), its noise row and
its seed; one numba kernel per tick advances all of them (no Python loop over robots). Robots run the
I-Bug sensor set (`IBUG_24`) and the I-Bug bridge's unsaturated twist -> wheel mapping, so the policy
carries I-Bug's `episode_settings` (no wheel clamp).
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numba import njit

from ibug_controller import ibug as ib
from ibug_controller import wall_follower as wfm
from ibug_controller.bugs import alg1, alg2, bug2, com, com1, ibug2, machine, wf
from ibug_controller.bugs import common as c
from ibug_controller.robust_fit import NOMINAL_WEDGE_ANGLES

# Algorithm names as the CLI and the ROS node take them, in the study's order; their ids index this tuple.
ALGORITHMS = ("wf", "com", "com1", "bug2", "alg1", "alg2", "ibug2")
WF, COM, COM1, BUG2, ALG1, ALG2, IBUG2 = range(len(ALGORITHMS))
LABELS = {
    "wf": "WF",
    "com": "Com",
    "com1": "Com1",
    "bug2": "Bug2",
    "alg1": "Alg1",
    "alg2": "Alg2",
    "ibug2": "I-Bug 2",
}


def label(name: str) -> str:
    """The display name of an algorithm (LABELS), or `name` itself (a controller set beside the zoo)."""
    return LABELS.get(name, name)


# Named corrected variants (never on by default): the option -> its configuration column.
VARIANTS = {
    "corrected-mline": c.CFG_CORRECTED_MLINE,  # Bug2/Alg1: M-line slope from the goal offset alone
    "wrapped-turn": c.CFG_WRAPPED_TURN,  # Alg1/Alg2: ROTATE_180 measures the wrapped heading change
    "wf-rotate-first": c.CFG_WF_ROTATE_FIRST,  # WF: turn to the goal first (the January 2018 code)
}
NOISE_KINDS = {"odometry": c.NOISE_ODOMETRY, "distance": c.NOISE_DISTANCE, "fn": c.NOISE_FN, "fp": c.NOISE_FP}
# Which algorithms read each noise (bug-zoo-facts A1, A5, A7, A8; I-Bug 2's hooks are ours).
NOISE_APPLIES = {
    "odometry": ("wf", "com", "com1", "bug2", "alg1", "alg2", "ibug2"),
    "distance": ("com1", "alg2", "ibug2"),
    "fn": ("alg1", "alg2"),
    "fp": ("alg1", "alg2"),
}


# The shared machine's rules row of each algorithm (machine.py), by id; WF and I-Bug 2 have their own ticks.
RULES = np.zeros((len(ALGORITHMS), machine.N_RULES))
for _name, _module in (("com", com), ("com1", com1), ("bug2", bug2), ("alg1", alg1), ("alg2", alg2)):
    RULES[ALGORITHMS.index(_name)] = _module.RULES


def algorithm_id(name: str) -> int:
    """The id of an algorithm name (ValueError naming the choices)."""
    try:
        return ALGORITHMS.index(name)
    except ValueError:
        raise ValueError(f"unknown bug algorithm {name!r} (choose from {', '.join(ALGORITHMS)})") from None


# The wall follower's class-level distances (bug-zoo-facts A1): before its first reset, and after.
FOLLOWER_AT_START = wfm.WallFollowerParams(distance_m=0.5, corner_cap_m=0.875)
FOLLOWER_AFTER_RESET = wfm.WallFollowerParams(distance_m=0.4, corner_cap_m=0.805)
# How a run meets that state (A1 "distance parameters are stateful"): "batch" = every run of a long batch
# in one process, whose follower was reset long ago (0.4 m throughout, the facts' reading, as I-Bug);
# "fresh-process" = a process started for this run: the controller reads d_ref = 0.5 when it is built and
# the follower keeps 0.5 m / 0.875 m until the run's first leave, 0.4 m / 0.805 m after.
DISTANCES = ("batch", "fresh-process")


@dataclass(frozen=True)
class BugParams:
    """d_ref (the hit threshold is d_ref + 0.1), the follower's distances, and named variants.

    Defaults: the paper-era values of a long batch run (bug-zoo-facts A1: 0.4 m; `distances("batch")`).
    `after_reset`: the follower's distances from its first reset on (None = unchanged).
    """

    wall_distance_m: float = 0.4
    follower: wfm.WallFollowerParams = FOLLOWER_AFTER_RESET
    variants: tuple[str, ...] = ()
    after_reset: wfm.WallFollowerParams | None = None

    @classmethod
    def for_distances(cls, distances: str = "batch", variants: Sequence[str] = ()) -> BugParams:
        """The parameters of a `distances` mode (DISTANCES) with the named variants."""
        if distances == "batch":
            return cls(variants=tuple(variants))
        if distances == "fresh-process":
            return cls(
                wall_distance_m=FOLLOWER_AT_START.distance_m,
                follower=FOLLOWER_AT_START,
                variants=tuple(variants),
                after_reset=FOLLOWER_AFTER_RESET,
            )
        raise ValueError(f"unknown distances mode {distances!r} (choose from {', '.join(DISTANCES)})")

    def row(self) -> np.ndarray:
        """The configuration row of one robot (float64 [N_CFG])."""
        row = np.zeros(c.N_CFG)
        row[c.CFG_D] = self.wall_distance_m
        row[c.CFG_D_WF] = self.follower.distance_m
        row[c.CFG_C90] = self.follower.corner_cap_m
        if self.after_reset is not None:
            row[c.CFG_AFTER_RESET_D_WF] = self.after_reset.distance_m
            row[c.CFG_AFTER_RESET_C90] = self.after_reset.corner_cap_m
        for name in self.variants:
            if name not in VARIANTS:
                raise ValueError(f"unknown bug variant {name!r} (choose from {', '.join(VARIANTS)})")
            row[VARIANTS[name]] = 1.0
        return row


def robot_seed(seed: int, key: str, trial: int = 0) -> int:
    """A robot's 64-bit seed from the run seed, a stable key (the maze's name) and a trial number.

    It depends on nothing else, so a robot draws the same noise whatever else runs in its batch.
    """
    z = (int(seed) * 0x9E3779B97F4A7C15 + zlib.crc32(key.encode()) * 0xBF58476D1CE4E5B9 + int(trial)) & (
        (1 << 64) - 1
    )
    for _ in range(2):  # splitmix64's finaliser, twice
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9 & ((1 << 64) - 1)
        z = (z ^ (z >> 27)) * 0x94D049BB133111EB & ((1 << 64) - 1)
        z ^= z >> 31
    return z


@dataclass
class BugState:
    """Policy state of N robots (plain arrays)."""

    algorithm: np.ndarray  # int64 [N]
    memory: np.ndarray  # float64 [N, common.N_FIELDS]
    follower: np.ndarray  # float64 [N, wall_follower.N_FIELDS]
    hit_points: np.ndarray  # float64 [N, common.MAX_HIT_POINTS, 2]
    config: np.ndarray  # float64 [N, common.N_CFG]
    noise: np.ndarray  # float64 [N, common.N_NOISE]
    seeds: np.ndarray  # uint64 [N]

    def states(self) -> list[str]:
        """The state name per robot (ROTATE_TO_GOAL, FORWARD, WALL_FOLLOWING, ROTATE_180, TURN_COMP)."""
        return [c.STATE_NAMES[int(v)] for v in self.memory[:, c.STATE]]

    def follower_states(self) -> list[str]:
        """The wall follower's state name per robot."""
        return [wfm.STATE_NAMES[int(v)] for v in self.follower[:, wfm.STATE]]


@njit(cache=True)
def bug_batch(
    algorithm: np.ndarray,
    mem: np.ndarray,
    fol: np.ndarray,
    hp: np.ndarray,
    prox: np.ndarray,
    range_cm: np.ndarray,
    bearing: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    done: np.ndarray,
    angles: np.ndarray,
    cfg: np.ndarray,
    noise: np.ndarray,
    seeds: np.ndarray,
    rules: np.ndarray,
    twist_out: np.ndarray,
) -> None:
    """One tick of every robot not done: (v, w) twist units into `twist_out` [N, 2]; done robots (0, 0)."""
    for i in range(mem.shape[0]):
        if done[i]:
            twist_out[i, 0] = 0.0
            twist_out[i, 1] = 0.0
            continue
        a = algorithm[i]
        p, cf, nz, sd = prox[i], cfg[i], noise[i], seeds[i]
        if a == WF:
            v, w = wf.tick(mem, fol, i, p, range_cm[i], bearing[i], yaw[i], cf, nz, sd)
        elif a == IBUG2:
            v, w = ibug2.tick(mem, fol, i, p, range_cm[i], bearing[i], yaw[i], angles, cf, nz, sd)
        else:
            v, w = machine.tick(
                mem, fol, hp, i, p, range_cm[i], bearing[i], x[i], y[i], yaw[i], angles, cf, nz, sd, rules[a]
            )
        twist_out[i, 0] = v
        twist_out[i, 1] = w


@njit(cache=True)
def reset_bug_batch(algorithm: np.ndarray, mem: np.ndarray, fol: np.ndarray, cfg: np.ndarray) -> None:
    """A new episode for every robot (WF may start in FORWARD, the others in ROTATE_TO_GOAL)."""
    for i in range(mem.shape[0]):
        initial = wf.initial_state(cfg[i]) if algorithm[i] == WF else c.ROTATE_TO_GOAL
        c.reset_robot(mem, i, initial)
        for k in range(fol.shape[1]):
            fol[i, k] = 0.0


def _per_robot(value: Any, n: int, width: int, what: str) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 1:
        array = np.broadcast_to(array, (n, width))
    if array.shape != (n, width):
        raise ValueError(f"BugPolicy: {what} must be [{width}] or [{n}, {width}], got shape {array.shape}")
    return np.array(array, dtype=np.float64, order="C")  # a private, writable copy (config rows mutate)


# The observation fields the zoo reads (I-Bug's and the true position, for the Bug2/Alg1 M-line).
OBSERVATION = ("proximity", "range_cm", "bearing", "x", "y", "yaw", "done")


class BugPolicy:
    """The zoo as a footbot_sim BatchedPolicy: reset(n) -> BugState; act(state, obs) -> wheels cm/s.

    `algorithms`: one name for every robot, or one per robot (ALGORITHMS). `noise`: float64 [N_NOISE]
    for every robot or [N, N_NOISE] (columns odometry sigma m, distance sigma m, p_FN, p_FP; see
    `noise_row`), None = noise free. `seeds`: one int per robot (`robot_seed`), or an int from which
    robot k gets `robot_seed(seed, str(k))`. `params`: distances and variants (BugParams), or one per robot.
    """

    episode_settings: Mapping[str, Any] = MappingProxyType({"max_wheel_cm_s": None})

    def __init__(
        self,
        algorithms: str | Sequence[str],
        *,
        noise: Any = None,
        seeds: int | Sequence[int] = 0,
        params: BugParams | Sequence[BugParams] | None = None,
        sensors: Any = None,
    ) -> None:
        sensors = ib.ibug_sensors(sensors, type(self).__name__)
        self.sensors = sensors
        self.algorithms = algorithms
        if isinstance(algorithms, str):
            algorithm_id(algorithms)
        else:
            for name in algorithms:
                algorithm_id(name)
        self.noise = noise
        self.seeds = seeds
        self.params = params if params is not None else BugParams()
        self.last_twist: np.ndarray = np.zeros((0, 2))

    def reset(self, n: int) -> BugState:
        """Fresh memory for n robots (a new episode)."""
        names = [self.algorithms] * n if isinstance(self.algorithms, str) else list(self.algorithms)
        if len(names) != n:
            raise ValueError(f"BugPolicy: {len(names)} algorithms for {n} robots")
        algorithm = np.array([algorithm_id(name) for name in names], dtype=np.int64)
        if isinstance(self.params, BugParams):
            config = _per_robot(self.params.row(), n, c.N_CFG, "params")
        else:
            config = np.array([p.row() for p in self.params], dtype=np.float64).reshape(-1, c.N_CFG)
            if config.shape[0] != n:
                raise ValueError(f"BugPolicy: {config.shape[0]} params for {n} robots")
        noise = _per_robot(np.zeros(c.N_NOISE) if self.noise is None else self.noise, n, c.N_NOISE, "noise")
        if isinstance(self.seeds, int | np.integer):
            seeds = np.array([robot_seed(int(self.seeds), str(k)) for k in range(n)], dtype=np.uint64)
        else:
            seeds = np.array([int(s) & ((1 << 64) - 1) for s in self.seeds], dtype=np.uint64)
            if seeds.shape != (n,):
                raise ValueError(f"BugPolicy: {seeds.size} seeds for {n} robots")
        state = BugState(
            algorithm=algorithm,
            memory=np.zeros((n, c.N_FIELDS)),
            follower=wfm.new_memory(n),
            hit_points=np.zeros((n, c.MAX_HIT_POINTS, 2)),
            config=config,
            noise=noise,
            seeds=seeds,
        )
        reset_bug_batch(state.algorithm, state.memory, state.follower, state.config)
        return state

    def act(self, pstate: BugState, obs: Any) -> tuple[BugState, np.ndarray]:
        """One tick for every robot: (state, wheel speeds float64 [N, 2] in cm/s, not saturated)."""
        n = pstate.memory.shape[0]
        twist = np.zeros((n, 2))
        prox, range_cm, bearing, x, y, yaw, done = ib.observation_arrays(obs, *OBSERVATION)
        bug_batch(
            pstate.algorithm,
            pstate.memory,
            pstate.follower,
            pstate.hit_points,
            prox,
            range_cm,
            bearing,
            x,
            y,
            yaw,
            done,
            NOMINAL_WEDGE_ANGLES,
            pstate.config,
            pstate.noise,
            pstate.seeds,
            RULES,
            twist,
        )
        self.last_twist = twist
        return pstate, ib.twist_to_wheels(twist[:, 0], twist[:, 1])


def noise_row(kind: str | None = None, level: float = 0.0) -> np.ndarray:
    """The noise row of one robot with one noise `kind` (NOISE_KINDS) at `level`, the others 0."""
    row = np.zeros(c.N_NOISE)
    if kind is not None:
        row[NOISE_KINDS[kind]] = level
    return row
