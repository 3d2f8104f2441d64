"""The compiled input mapping (`network_inputs`) equals the numpy definition bit for bit, edge values too."""

from __future__ import annotations

import math

import numpy as np
import pytest
from footbot_sim.engine import Observation
from neatgru_controller.policy import network_inputs, network_inputs_reference


def _obs(range_cm: np.ndarray, bearing: np.ndarray, proximity: np.ndarray) -> Observation:
    zeros = np.zeros(range_cm.shape[0])
    flags = np.zeros(range_cm.shape[0], dtype=bool)
    return Observation(proximity, range_cm, bearing, zeros, zeros, zeros, flags, flags)


def _edge_and_random_obs(n_rays: int) -> Observation:
    rng = np.random.default_rng(7)
    edges_range = [0.0, 1350.0, 1350.0000000000002, 1349.9999999999998, 5000.0, math.nan, 1e-300]
    edges_bearing = [0.0, -0.0, math.pi, -math.pi, 1e-17, -1e-17, math.nan]
    n = 200
    range_cm = np.concatenate([edges_range, rng.uniform(0.0, 3000.0, n)])
    bearing = np.concatenate([edges_bearing, rng.uniform(-math.pi, math.pi, n)])
    proximity = rng.uniform(0.0, 0.1, (range_cm.size, n_rays))
    proximity[rng.random(proximity.shape) < 0.5] = 0.0  # "nothing seen" is the common reading
    proximity[0, :] = [0.1, -0.0, 5e-324] + [0.0] * (n_rays - 3)
    return _obs(range_cm, bearing, proximity)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.mark.parametrize(("task_io", "n_inputs", "n_rays"), [("bearing", 16, 12), ("no-bearing", 2, 0)])
def test_kernel_inputs_equal_the_numpy_definition(task_io: str, n_inputs: int, n_rays: int) -> None:
    obs = _edge_and_random_obs(max(n_rays, 3))
    if task_io == "no-bearing":
        obs = obs._replace(proximity=np.zeros((obs.range_cm.size, 0)))
    values = network_inputs(obs, task_io, n_inputs)
    reference = network_inputs_reference(obs, task_io, n_inputs)
    assert _same_bits(values, reference)
    assert np.isnan(values[5, 1]) and values[2, 1] == 1.0 and values[1, 1] == 1.0


def test_kernel_inputs_accept_strided_and_integer_readings() -> None:
    obs = _edge_and_random_obs(24)
    strided = obs._replace(proximity=obs.proximity[:, ::2], range_cm=np.round(obs.range_cm))
    strided = strided._replace(range_cm=np.nan_to_num(strided.range_cm).astype(np.int64))
    reference = network_inputs_reference(strided, "bearing", 16)
    assert _same_bits(network_inputs(strided, "bearing", 16), reference)


def test_kernel_inputs_check_the_ray_count() -> None:
    obs = _edge_and_random_obs(24)
    with pytest.raises(ValueError, match="take 12 proximity rays"):
        network_inputs(obs, "bearing", 16)
