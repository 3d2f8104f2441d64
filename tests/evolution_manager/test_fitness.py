"""Fitness functions and trial aggregation (facts §7)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from evolution_manager.experiment.fitness import (
    NO_BEARING_L_M,
    aggregate_trials,
    bearing_fitness,
    no_bearing_fitness,
)
from footbot_sim.metrics import traj_astar_ratio


def test_the_fitness_trajectory_ratio_adds_one_metre() -> None:
    assert traj_astar_ratio(np.array([9.0]), np.array([5.0]))[0] == pytest.approx(2.0)
    # f1 of a clean success is 1/sqrt(T) with that same ratio
    assert bearing_fitness(np.array([True]), np.array([False]), np.array([9.0]), np.array([5.0]))[0] == (
        pytest.approx(1 / math.sqrt(2.0))
    )


def test_bearing_fitness_success_failure_and_crash() -> None:
    success = np.array([True, False, True, True])
    collided = np.array([False, False, True, False])
    path = np.array([15.0, 3.0, 15.0, 3.0])
    astar = np.array([4.0, 4.0, 4.0, 4.0])
    got = bearing_fitness(success, collided, path, astar)
    assert got[0] == pytest.approx(1.0 / math.sqrt(4.0))
    assert got[1] == 0.0
    assert got[2] == pytest.approx(0.5 / 10.0)
    # A path shorter than A* gives T < 1 and a fitness above 1 (the original does not clamp it above).
    assert got[3] == pytest.approx(1.0 / math.sqrt(1.0))


def test_no_bearing_fitness_constant_and_crash() -> None:
    assert abs(NO_BEARING_L_M - 19.799) < 1e-3
    got = no_bearing_fitness(np.array([0.3, 0.3, 7.0]), np.array([False, True, False]))
    assert got[0] == pytest.approx((NO_BEARING_L_M - 0.3) ** 3)
    assert got[1] == pytest.approx(((NO_BEARING_L_M - 0.3) / 10.0) ** 3)
    assert got[2] == pytest.approx((NO_BEARING_L_M - 7.0) ** 3)


def test_aggregate_mean_and_median_even_count() -> None:
    trials = np.array([[0.0, 1.0, 2.0, 10.0], [1.0, 1.0, 1.0, 1.0]])
    np.testing.assert_allclose(aggregate_trials(trials, "mean"), [3.25, 1.0])
    np.testing.assert_allclose(aggregate_trials(trials, "median"), [1.5, 1.0])


def test_aggregate_rejects_unknown_and_bad_shape() -> None:
    with pytest.raises(ValueError, match="unknown value 'max'"):
        aggregate_trials(np.ones((2, 3)), "max")
    with pytest.raises(ValueError, match="shape"):
        aggregate_trials(np.ones(3), "mean")
