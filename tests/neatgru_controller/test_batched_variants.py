"""The serial and the threaded builds of the network kernel give bit-identical results."""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
import pytest
from neatgru_controller.formats import read_original

from neatgru_controller import batched

NAMES = [f"bearing_neat_gru/g{i}" for i in range(1, 6)] + ["start_genome_bearing"]


def test_serial_and_threaded_kernels_agree_bit_for_bit(
    genomes_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    genomes = [read_original(genomes_dir / name) for name in NAMES]
    net = batched.compile_networks(genomes)
    robots = 2 * batched.PARALLEL_MIN_ROBOTS + 5  # above the threshold, and a partial last chunk
    rng = np.random.default_rng(7)
    net_index = rng.integers(0, len(genomes), robots)
    states = {True: net.new_state(net_index), False: net.new_state(net_index)}  # keyed by "threaded"
    for tick in range(40):
        inputs = rng.random((robots, 16)) * (rng.random((robots, 16)) < 0.4)
        inputs[:, 0] = 1.0
        skip = rng.random(robots) < 0.1
        if tick == 20:  # a flush of some robots mid-run
            flushed = rng.random(robots) < 0.3
            for state in states.values():
                state.flush(flushed)
        outputs = {}
        for threaded, state in states.items():
            monkeypatch.setattr(batched, "_threaded", lambda n, threaded=threaded: threaded)
            outputs[threaded] = net.activate(state, inputs, skip)
        np.testing.assert_array_equal(outputs[True], outputs[False], err_msg=f"tick {tick}")
        for field in ("act", "count", "active", "passes", "settled"):
            np.testing.assert_array_equal(getattr(states[True], field), getattr(states[False], field))
    # Every robot starts (and restarts after a flush) on the general path; the settled path ran too:
    assert states[False].settled.any()


def test_kernel_choice_follows_batch_size_and_threads() -> None:
    small, big = batched.PARALLEL_MIN_ROBOTS - 1, batched.PARALLEL_MIN_ROBOTS
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert not batched._threaded(big)  # one thread: the pool would only add its wake-up cost
        if numba.config.NUMBA_NUM_THREADS > 1:
            numba.set_num_threads(2)
            assert batched._threaded(big)
            assert not batched._threaded(small)
    finally:
        numba.set_num_threads(before)
