"""The compiled population kernel reproduces the reference activation exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from neatgru_controller.batched import compile_networks
from neatgru_controller.formats import read_original
from neatgru_controller.genome import GenomeError
from neatgru_controller.network import Network

BEARING = [f"bearing_neat_gru/g{i}" for i in range(1, 6)] + ["start_genome_bearing"]


def _random_inputs(rng: np.random.Generator, robots: int, n_inputs: int) -> np.ndarray:
    values = rng.random((robots, n_inputs))
    values[:, 0] = 1.0
    if n_inputs > 4:
        values[:, 4:] *= rng.random((robots, n_inputs - 4)) < 0.3  # most rays see nothing
    return values


def _compare(genomes_dir: Path, names: list[str], net_index: list[int], n_inputs: int, ticks: int) -> None:
    genomes = [read_original(genomes_dir / name) for name in names]
    batch = compile_networks(genomes)
    state = batch.new_state(net_index)
    reference = [Network(genomes[g]) for g in net_index]
    rng = np.random.default_rng(20190329)
    for tick in range(ticks):
        if tick == ticks // 2:  # a flush mid-run of some robots only
            state.flush(np.array([0, 2]))
            reference[0].flush()
            reference[2].flush()
        inputs = _random_inputs(rng, len(net_index), n_inputs)
        got = batch.activate(state, inputs)
        want = np.array([net.activate(list(row)) for net, row in zip(reference, inputs, strict=True)])
        np.testing.assert_array_equal(got, want, err_msg=f"tick {tick}")
        assert list(state.passes) == [net.passes_last_step for net in reference]


def test_bearing_genomes_of_different_topologies_match_the_reference(genomes_dir: Path) -> None:
    # 6 topologies, 9 robots; robots 0, 6 and 7 share g1, etc.
    _compare(genomes_dir, BEARING, [0, 1, 2, 3, 4, 5, 0, 0, 3], n_inputs=16, ticks=100)


def test_no_bearing_genome_matches_the_reference(genomes_dir: Path) -> None:
    _compare(genomes_dir, ["no_bearing/g4"], [0, 0, 0], n_inputs=2, ticks=100)


def test_compiled_layout(genomes_dir: Path) -> None:
    g1 = read_original(genomes_dir / "bearing_neat_gru/g1")
    batch = compile_networks([g1, g1])
    assert batch.n_networks == 2 and (batch.n_inputs, batch.n_outputs) == (16, 2)
    assert batch.node_start.tolist() == [0, 37]
    assert len(batch.gru_params) == 14
    enabled = sum(c.enabled for c in g1.connections)
    assert batch.link_start[-1] == 2 * enabled == len(batch.link_source)
    assert batch.node_ids[batch.output_nodes[0]].tolist() == [17, 18]


def test_errors_are_value_errors(genomes_dir: Path) -> None:
    bearing = read_original(genomes_dir / "bearing_neat_gru/g1")
    no_bearing = read_original(genomes_dir / "no_bearing/g4")
    with pytest.raises(GenomeError, match="has 2 inputs / 2 outputs, the batch has 16 / 2"):
        compile_networks([bearing, no_bearing])
    with pytest.raises(ValueError, match="at least one genome"):
        compile_networks([])
    batch = compile_networks([bearing])
    with pytest.raises(ValueError, match="net_index values must lie in 0..0"):
        batch.new_state([0, 1])
    state = batch.new_state([0, 0])
    with pytest.raises(ValueError, match=r"inputs must have shape \(2, 16\)"):
        batch.activate(state, np.zeros((2, 15)))


def test_skipped_robots_keep_their_state_and_output_zero_wheels(genomes_dir: Path) -> None:
    batch = compile_networks([read_original(genomes_dir / "bearing_neat_gru/g1")])
    state, reference = batch.new_state([0, 0]), batch.new_state([0])
    rng = np.random.default_rng(3)
    inputs = [_random_inputs(rng, 2, 16) for _ in range(3)]
    batch.activate(state, inputs[0])
    frozen = state.activation[1].copy()
    out = batch.activate(state, inputs[1], skip=np.array([False, True]))
    assert out[1].tolist() == [0.5, 0.5] and np.array_equal(state.activation[1], frozen)
    for row in inputs[:2]:
        want = batch.activate(reference, row[:1])
    np.testing.assert_array_equal(out[0], want[0])  # the other robot is not affected


def test_saturating_sums_match_and_do_not_raise(genomes_dir: Path) -> None:
    # Huge inputs drive sums far below -144, where exp(-4.92 s) overflows: both must give exactly 0.
    genome = read_original(genomes_dir / "no_bearing/g4")
    batch = compile_networks([genome])
    state, net = batch.new_state([0]), Network(genome)
    for value in (1e3, -1e3, 1e6, 0.5):
        got = batch.activate(state, np.array([[1.0, value]]))
        np.testing.assert_array_equal(got[0], net.activate([1.0, value]))
