"""The zoo's noise models (bug-zoo-facts A1, A5, A7): counter-based draws, the odometry step and
goal-distance sigmas, false negatives per hit and false positives per tick; determinism under a seed and
independence from the batch's composition."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bugbot import GOAL_BEARING0, Bot, facing_goal
from footbot_sim.envset import load_environment_set
from ibug_controller.bugs import common as c
from ibug_controller.bugs.policy import noise_row, robot_seed
from ibug_controller.bugs.runner import NoiseSweep, parse_noise, run_bugs

SEED = np.uint64(robot_seed(11, "rand_env_1"))


def test_uniform_and_normal_draws_have_the_right_moments_and_independent_streams() -> None:
    u = np.array([c.uniform(SEED, t, c.STREAM_FN) for t in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0
    assert u.mean() == pytest.approx(0.5, abs=0.01) and u.var() == pytest.approx(1 / 12, abs=0.003)
    z = np.array([c.normal(SEED, t, c.STREAM_ODOMETRY) for t in range(20000)])
    assert z.mean() == pytest.approx(0.0, abs=0.03) and z.std() == pytest.approx(1.0, abs=0.03)
    other = np.array([c.normal(SEED, t, c.STREAM_DISTANCE) for t in range(20000)])
    assert abs(np.corrcoef(z, other)[0, 1]) < 0.03
    assert abs(np.corrcoef(z[1:], z[:-1])[0, 1]) < 0.03  # successive ticks
    again = np.array([c.normal(SEED, t, c.STREAM_ODOMETRY) for t in range(100)])
    assert np.array_equal(again, z[:100])  # a pure function of (seed, tick, stream)
    assert robot_seed(11, "rand_env_1") != robot_seed(11, "rand_env_2") != robot_seed(12, "rand_env_1")


def test_odometry_sigma_is_the_per_tick_step_deviation() -> None:
    sigma = 0.1
    bot = facing_goal("com", noise=noise_row("odometry", sigma))
    positions = []
    for _ in range(3000):  # FORWARD in free space: v = 1 every tick
        bot.tick(yaw=GOAL_BEARING0)
        positions.append(bot.odometry())
    steps = np.diff(np.array(positions), axis=0) @ np.array(
        [math.cos(GOAL_BEARING0), math.sin(GOAL_BEARING0)]
    )
    assert steps.mean() == pytest.approx(0.035, abs=0.006)  # mean 0.035 v
    assert steps.std() == pytest.approx(sigma, rel=0.05)
    assert np.allclose(
        np.diff(np.array(positions), axis=0) @ np.array([-1, 1]) / math.sqrt(2), 0.0, atol=1e-12
    )


def test_goal_distance_sigma_perturbs_rho_only() -> None:
    sigma = 0.5
    noisy = facing_goal("com1", noise=noise_row("distance", sigma))
    clean = facing_goal("com1")
    errors = []
    for _ in range(2000):
        noisy.tick(yaw=GOAL_BEARING0)
        clean.tick(yaw=GOAL_BEARING0)
        assert noisy.odometry() == clean.odometry() and noisy.mem[c.BETA] == clean.mem[c.BETA]
        errors.append(noisy.mem[c.RHO] - clean.mem[c.RHO])
    assert np.mean(errors) == pytest.approx(0.0, abs=0.04) and np.std(errors) == pytest.approx(
        sigma, rel=0.06
    )


def test_false_negative_is_drawn_per_hit_and_false_positive_per_tick() -> None:
    mem = np.zeros((1, c.N_FIELDS))
    hp = np.zeros((1, c.MAX_HIT_POINTS, 2))
    noise = noise_row("fn", 0.3) + noise_row("fp", 0.2)
    misses, positives = [], []
    for t in range(10000):
        mem[0, c.TICK] = t
        c.draw_false_negative(mem, 0, noise, SEED)
        misses.append(mem[0, c.FN_MISS])
        positives.append(c.recognised(mem, hp, 0, noise, SEED))  # no stored point: only false positives
    assert np.mean(misses) == pytest.approx(0.3, abs=0.015)
    assert np.mean(positives) == pytest.approx(0.2, abs=0.015)
    hp[0, 0] = (0.2, -0.3)  # a true match: recognised unless this hit's draw missed it
    mem[0, c.N_HIT_POINTS] = 1
    mem[0, c.FN_MISS] = 1.0
    assert not c.recognised(mem, hp, 0, noise_row("fn", 0.3), SEED)
    mem[0, c.FN_MISS] = 0.0
    assert c.recognised(mem, hp, 0, noise_row("fn", 0.3), SEED)


def test_noise_free_draws_nothing() -> None:
    a, b = Bot("alg2", seed=1), Bot("alg2", seed=2)
    for _ in range(50):
        assert a.tick(yaw=0.3) == b.tick(yaw=0.3)
    assert np.array_equal(a.mem, b.mem)


def _key(row: dict) -> tuple:
    return row["algorithm"], row["noise"], row["level"], row["env"]


def test_results_are_deterministic_and_independent_of_the_batch(kim209_dir, kim209_astar) -> None:
    envs = load_environment_set([str(kim209_dir / f"rand_env_{k}.png") for k in (1, 2, 3)])
    sweep = NoiseSweep("odometry", (0.1,))
    kw = {"time_limit_ticks": 400, "record_trajectories": False}
    first = run_bugs(envs, ["com", "alg2"], [sweep], seed=5, astar_lengths_m=kim209_astar[:3], **kw)
    again = run_bugs(envs, ["com", "alg2"], [sweep], seed=5, astar_lengths_m=kim209_astar[:3], **kw)
    assert first.rows == again.rows
    # Another batch: other algorithms beside it, the mazes in another order, a fault-free sweep added.
    other = run_bugs(
        [envs[2], envs[0]],
        ["alg2", "bug2"],
        [NoiseSweep("fn", (0.5,)), sweep],
        seed=5,
        astar_lengths_m=[kim209_astar[2], kim209_astar[0]],
        **kw,
    )
    by_key = {_key(r): r for r in first.rows}
    shared = [r for r in other.rows if _key(r) in by_key]
    assert len(shared) == 4  # alg2 noise free and at sigma 0.1, on two mazes
    assert all(r == by_key[_key(r)] for r in shared)
    reseeded = run_bugs(envs, ["com", "alg2"], [sweep], seed=6, astar_lengths_m=kim209_astar[:3], **kw)
    noisy = [(a, b) for a, b in zip(first.rows, reseeded.rows, strict=True) if a["noise"] == "odometry"]
    assert any(a["path_m"] != b["path_m"] or a["final_distance_m"] != b["final_distance_m"] for a, b in noisy)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gps:0.1", "unknown noise kind 'gps'"),
        ("odometry:-0.1", "sigma -0.1 is negative"),
        ("fn:1.5", "probability 1.5 outside [0, 1]"),
        ("fp:-0.01", "probability -0.01 outside [0, 1]"),
        ("distance:abc", "level 'abc' is not a number"),
        ("odometry", "expected KIND:LEVEL"),
    ],
)
def test_bad_noise_is_refused(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_noise(text)


def test_noise_parses() -> None:
    assert parse_noise("odometry:0.05,0.10,0.15,0.20") == NoiseSweep("odometry", (0.05, 0.1, 0.15, 0.2))
    assert parse_noise("fn:0,1").algorithms == ("alg1", "alg2")


class _Recorder:
    """A stand-in controller that records the goal range it is shown and stands still."""

    episode_settings = {"max_wheel_cm_s": None}

    def __init__(self) -> None:
        self.seen: list[np.ndarray] = []

    def reset(self, n: int) -> int:
        return n

    def act(self, pstate: int, obs) -> tuple[int, np.ndarray]:
        self.seen.append(np.array(obs.range_cm))
        return pstate, np.zeros((pstate, 2))


def test_range_noise_on_any_controller_is_the_zoos_distance_noise() -> None:
    from ibug_controller.bugs.range_noise import RangeNoisePolicy

    sigma = 0.5
    inner = _Recorder()
    policy = RangeNoisePolicy(inner, [0.0, sigma], [int(SEED), int(SEED)])
    noisy_bot = facing_goal("com1", noise=noise_row("distance", sigma), seed=int(SEED))
    clean_bot = facing_goal("com1", seed=int(SEED))
    state = policy.reset(2)
    zoo_errors = []
    for _ in range(2):  # the two ticks facing_goal already made
        state, _ = policy.act(state, _obs(2, 800.0))
    for _ in range(1500):
        state, _ = policy.act(state, _obs(2, 800.0))
        noisy_bot.tick(yaw=GOAL_BEARING0)
        clean_bot.tick(yaw=GOAL_BEARING0)
        zoo_errors.append(noisy_bot.mem[c.RHO] - clean_bot.mem[c.RHO])
    seen = np.array(inner.seen)
    assert np.all(seen[:, 0] == 800.0)  # sigma 0: the observation untouched, bit for bit
    errors_m = (seen[2:, 1] - 800.0) / 100.0
    assert errors_m == pytest.approx(np.array(zoo_errors), abs=1e-9)  # the same draws as Com1's rho
    assert errors_m.std() == pytest.approx(sigma, rel=0.06) and abs(errors_m.mean()) < 0.04
    assert dict(policy.episode_settings) == {"max_wheel_cm_s": None}
    with pytest.raises(ValueError, match="every sigma must be a finite number >= 0"):
        RangeNoisePolicy(inner, [-0.1], [1])


def _obs(n: int, range_cm: float):
    from bugbot import Obs

    zeros = np.zeros(n)
    return Obs(np.zeros((n, 24)), np.full(n, range_cm), zeros, zeros, zeros, zeros, zeros > 0, zeros > 0)
