"""GenomePolicy: the controller's sensor -> input and output -> wheel mapping (facts §3), episode resets."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.engine import EpisodeParams, Observation, reset, step
from footbot_sim.environment import empty_arena
from footbot_sim.sensors import EVOLVED_12, RANGE_ONLY
from footbot_sim.world import WorldBatch
from neatgru_controller.batched import compile_networks
from neatgru_controller.formats import read_original
from neatgru_controller.network import Network
from neatgru_controller.policy import GenomePolicy, bearing_inputs, network_inputs


def _obs(range_cm: list[float], bearing: list[float], proximity: np.ndarray) -> Observation:
    n = len(range_cm)
    zeros = np.zeros(n)
    flags = np.zeros(n, dtype=bool)
    return Observation(proximity, np.array(range_cm), np.array(bearing), zeros, zeros, zeros, flags, flags)


def test_bearing_inputs_follow_the_controller() -> None:
    # debug0 row 1 of the original: beta = +45 deg gives right 0.125, left 0.875.
    right, left = bearing_inputs(np.array([math.pi / 4, -math.pi / 4, 0.0, math.pi, -math.pi]))
    np.testing.assert_allclose(right, [0.125, 0.875, 0.0, 0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose(left, [0.875, 0.125, 1.0, 0.5, 0.5], atol=1e-15)


def test_network_inputs_bearing_task() -> None:
    proximity = np.zeros((2, 12))
    proximity[0, 3] = 0.025  # 2.5 cm from the ray start: input 0.75
    proximity[1, 11] = 0.1
    obs = _obs([1343.5, 2000.0], [math.pi / 4, -math.pi / 2], proximity)
    values = network_inputs(obs, "bearing", 16)
    assert values[:, 0].tolist() == [1.0, 1.0]
    assert values[0, 1] == pytest.approx(1343.5 / 1350) and values[1, 1] == 1.0  # saturates beyond 13.5 m
    assert values[1, 2:4].tolist() == [0.75, 0.25]
    assert values[0, 4 + 3] == pytest.approx(0.75) and values[1, 4 + 11] == pytest.approx(0.0)
    assert np.count_nonzero(values[:, 4:]) == 1  # 0 m (nothing seen) and a reading at full length give 0


def test_network_inputs_no_bearing_task_and_shape_errors() -> None:
    obs = _obs([675.0], [1.0], np.zeros((1, 0)))
    assert network_inputs(obs, "no-bearing", 2).tolist() == [[1.0, 0.5]]
    with pytest.raises(ValueError, match="take 12 proximity rays"):
        network_inputs(_obs([675.0], [1.0], np.zeros((1, 24))), "bearing", 16)


def test_policy_outputs_map_to_wheels_and_reset_flushes(genomes_dir: Path) -> None:
    genomes = [read_original(genomes_dir / f"bearing_neat_gru/g{i}") for i in (1, 2)]
    policy = GenomePolicy(compile_networks(genomes), [0, 1, 0], experiment="bearing")
    rng = np.random.default_rng(7)
    observations = []
    for _ in range(30):
        proximity = rng.random((3, 12)) * 0.1 * (rng.random((3, 12)) < 0.3)
        bearing = list(rng.uniform(-math.pi, math.pi, 3))
        observations.append(_obs(list(rng.random(3) * 2000), bearing, proximity))

    def episode() -> list[np.ndarray]:
        pstate = policy.reset(3)
        commands = []
        for obs in observations:
            pstate, wheels = policy.act(pstate, obs)
            commands.append(wheels)
        return commands

    first = episode()
    reference = [Network(genomes[g]) for g in (0, 1, 0)]
    for obs, wheels in zip(observations, first, strict=True):
        inputs = network_inputs(obs, "bearing", 16)
        for r, net in enumerate(reference):
            o = net.activate(list(inputs[r]))
            assert wheels[r].tolist() == [-34.35 + 68.7 * o[0], -34.35 + 68.7 * o[1]]
    second = episode()  # reset flushes: a second episode repeats the first
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.all(np.abs(np.array(first)) <= 34.35)


def test_policy_rejects_mismatched_tasks(genomes_dir: Path) -> None:
    bearing = compile_networks([read_original(genomes_dir / "bearing_neat_gru/g1")])
    no_bearing = compile_networks([read_original(genomes_dir / "no_bearing/g4")])
    with pytest.raises(ValueError, match="no-bearing networks take 2 inputs"):
        GenomePolicy(bearing, [0], "no-bearing")
    with pytest.raises(ValueError, match="bearing networks need more than 4 inputs"):
        GenomePolicy(no_bearing, [0], "bearing")
    with pytest.raises(ValueError, match="experiment: unknown value"):
        GenomePolicy(bearing, [0], "maze")
    with pytest.raises(ValueError, match="built for 1 robots"):
        GenomePolicy(bearing, [0], "bearing").reset(2)


@pytest.mark.parametrize(
    ("name", "sensors", "task_io"),
    [
        ("bearing_neat_gru/g1", EVOLVED_12, "bearing"),
        ("no_bearing/g4", RANGE_ONLY, "no-bearing"),
    ],
)
def test_policy_drives_the_engine(genomes_dir: Path, name: str, sensors, task_io: str) -> None:
    worlds = WorldBatch.from_environments([empty_arena()])
    policy = GenomePolicy.from_genomes([read_original(genomes_dir / name)], [0, 0], task_io)
    start = np.array([[-2.5, -2.5, 0.0], [-2.5, -2.5, math.pi / 2]])
    state, obs = reset(worlds, sensors, np.zeros(2, dtype=np.int32), start)
    pstate = policy.reset(2)
    params = EpisodeParams(time_limit_ticks=50)
    cmd = np.zeros((2, 2))
    for _ in range(50):
        state, obs = step(worlds, sensors, params, state, cmd)
        pstate, cmd = policy.act(pstate, obs)
        assert cmd.shape == (2, 2) and np.all(np.isfinite(cmd))
    assert np.all(state.path_length > 0.05)  # the evolved controllers move


def test_done_robots_are_skipped_and_get_zero_wheels(genomes_dir: Path) -> None:
    policy = GenomePolicy.from_genomes([read_original(genomes_dir / "no_bearing/g4")], [0, 0], "no-bearing")
    pstate = policy.reset(2)
    obs = _obs([500.0, 500.0], [0.0, 0.0], np.zeros((2, 0)))
    obs = obs._replace(done=np.array([False, True]))
    pstate, wheels = policy.act(pstate, obs)
    assert wheels[1].tolist() == [0.0, 0.0] and pstate.count[1].sum() == 0
    assert wheels[0].tolist() != [0.0, 0.0] and pstate.count[0].sum() > 0
