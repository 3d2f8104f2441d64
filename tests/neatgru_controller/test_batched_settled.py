"""The kernel's settled path (fixed active flags) keeps the whole state equal to the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from neatgru_controller.batched import compile_networks
from neatgru_controller.formats import read_original
from neatgru_controller.genome import ConnectionGene, Genome, GruParams, NodeGene, NodeKind
from neatgru_controller.network import MAX_PASSES, Network


def _genome(nodes: list[NodeGene], genes: list[tuple[int, int, float, bool]]) -> Genome:
    connections = [
        ConnectionGene(innovation=i + 1, in_id=a, out_id=b, weight=w, enabled=on)
        for i, (a, b, w, on) in enumerate(genes)
    ]
    return Genome(id=7, nodes=nodes, connections=connections)


def _dead_branch_genome() -> Genome:
    """Output 3 sees input 2, hidden 5 and GRU 6; output 4 only hidden 5, which has no links: never active.

    GRU 6 has no incoming links either: it is never active, yet its h changes every pass.
    """
    gru = GruParams(b=0.3, b_u=-0.2, b_r=0.1, w=0.9, w_r=-0.4, w_u=0.5, U=[], U_r=[], U_u=[])
    nodes = [
        NodeGene(1, NodeKind.BIAS),
        NodeGene(2, NodeKind.INPUT),
        NodeGene(3, NodeKind.OUTPUT),
        NodeGene(4, NodeKind.OUTPUT),
        NodeGene(5, NodeKind.HIDDEN),
        NodeGene(6, NodeKind.GRU, gru=gru),
    ]
    return _genome(nodes, [(2, 3, 1.5, True), (5, 3, 2.0, True), (6, 3, -3.0, True), (5, 4, 1.0, True)])


def _assert_same_state(batch_state: object, robot: int, net: Network) -> None:
    n = len(net.nodes)
    np.testing.assert_array_equal(batch_state.activation[robot, :n], net.a)
    np.testing.assert_array_equal(batch_state.count[robot, :n], net.c)
    out = [net.a[i] if net.c[i] > 0 else 0.0 for i in range(n)]
    np.testing.assert_array_equal(batch_state.out[robot, :n], out)
    assert batch_state.passes[robot] == net.passes_last_step


def _run(genomes: list[Genome], net_index: list[int], inputs: np.ndarray, flush_at: int) -> object:
    batch = compile_networks(genomes)
    state = batch.new_state(net_index)
    reference = [Network(genomes[g]) for g in net_index]
    for tick, row in enumerate(inputs):
        if tick == flush_at:
            state.flush(np.array([0]))
            reference[0].flush()
            assert not state.settled[0]
        got = batch.activate(state, row)
        want = [net.activate(list(x)) for net, x in zip(reference, row, strict=True)]
        np.testing.assert_array_equal(got, want, err_msg=f"tick {tick}")
        for robot, net in enumerate(reference):
            _assert_same_state(state, robot, net)
    return state


def test_never_active_nodes_and_an_output_that_never_fires() -> None:
    genome = _dead_branch_genome()
    rng = np.random.default_rng(11)
    inputs = rng.random((12, 2, 2))
    inputs[:, :, 0] = 1.0
    inputs[3:6, 1, 1] = 0.0  # exactly-zero sums take the kernel's sigmoid / tanh shortcuts
    state = _run([genome], [0, 0], inputs, flush_at=7)
    assert state.settled.all()
    assert state.passes.tolist() == [MAX_PASSES, MAX_PASSES]  # output 4 is never active


def test_shared_genomes_settle_and_keep_every_node_equal(genomes_dir: Path) -> None:
    names = ["bearing_neat_gru/g2", "no_bearing/g4"]  # no_bearing/g4 has a never-active hidden node
    for name, n_inputs in zip(names, (16, 2), strict=True):
        genome = read_original(genomes_dir / name)
        rng = np.random.default_rng(5)
        inputs = rng.random((30, 3, n_inputs))
        inputs[:, :, 0] = 1.0
        if n_inputs > 4:
            inputs[:, :, 4:] *= rng.random((30, 3, n_inputs - 4)) < 0.3
        state = _run([genome], [0, 0, 0], inputs, flush_at=20)
        assert state.settled.all(), name
