"""Mutation operators (facts §8) and the start genome (facts §1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from neatgru_controller.config import PRESETS
from neatgru_controller.formats import read_original
from neatgru_controller.genome import ConnectionGene, Genome, GruParams, NodeGene, NodeKind
from neatgru_controller.innovation import InnovationTracker
from neatgru_controller.mutation import (
    _reaches_forward,
    copy_genome,
    mutate,
    mutate_add_link,
    mutate_add_node,
    mutate_gene_reenable,
    mutate_gru_weights,
    mutate_link_weights,
    mutate_toggle_enable,
    randomize_start_weights,
)
from neatgru_controller.network import Network
from neatgru_controller.population import start_genome


def _tracker(genome: Genome) -> InnovationTracker:
    return InnovationTracker(
        max(n.id for n in genome.nodes) + 1, max(c.innovation for c in genome.connections) + 1
    )


def _gene_tuple(c: ConnectionGene) -> tuple:
    return (c.innovation, c.in_id, c.out_id, c.weight, c.enabled, c.recurrent, c.trait_id, c.mutation_num)


def test_bearing_start_genome_equals_the_original(genomes_dir: Path) -> None:
    original = read_original(genomes_dir / "start_genome_bearing")
    ours = start_genome(15, 2)
    assert [(n.id, n.kind, n.trait_id) for n in ours.nodes] == [
        (n.id, n.kind, n.trait_id) for n in original.nodes
    ]
    assert [_gene_tuple(c) for c in ours.connections] == [_gene_tuple(c) for c in original.connections]
    assert [(t.id, t.params) for t in ours.traits] == [(t.id, t.params) for t in original.traits]
    assert [n.id for n in ours.nodes] == list(range(1, 19))
    assert [c.innovation for c in ours.connections if c.out_id == 17] == list(range(1, 17))


def test_no_bearing_and_generic_start_genomes() -> None:
    nb = start_genome(1, 2)
    assert [(n.id, n.kind) for n in nb.nodes] == [
        (1, NodeKind.BIAS),
        (2, NodeKind.INPUT),
        (3, NodeKind.OUTPUT),
        (4, NodeKind.OUTPUT),
    ]
    assert [(c.innovation, c.in_id, c.out_id) for c in nb.connections] == [
        (1, 1, 3),
        (2, 2, 3),
        (3, 1, 4),
        (4, 2, 4),
    ]
    xor = start_genome(2, 1)
    assert xor.input_ids == [1, 2, 3] and xor.output_ids == [4]
    assert [(c.innovation, c.in_id, c.out_id) for c in xor.connections] == [(1, 1, 4), (2, 2, 4), (3, 3, 4)]


def _chain_genome(n_genes: int, weight: float) -> Genome:
    """Bias + n inputs -> one output (n_genes genes), all weights `weight`."""
    genome = start_genome(n_genes - 1, 1)
    for c in genome.connections:
        c.weight = weight
    return genome


def _replaced_and_perturbed(
    severe_prob: float, n_genes: int, calls: int = 400
) -> tuple[np.ndarray, np.ndarray]:
    """Per-gene frequencies of replacement (|w| <= power) and perturbation (w near 100) over many calls."""
    rng = np.random.default_rng(5)
    replaced = np.zeros(n_genes)
    perturbed = np.zeros(n_genes)
    for _ in range(calls):
        genome = _chain_genome(n_genes, 100.0)
        mutate_link_weights(genome, rng, power=1.0, rate=0.1, severe_prob=severe_prob, cap=1000.0)
        w = np.array([c.weight for c in genome.connections])
        replaced += np.abs(w) <= 1.0
        perturbed += (np.abs(w - 100.0) <= 1.0) & (w != 100.0)
    return replaced / calls, perturbed / calls


def test_link_weight_thresholds_normal_severe_and_tail() -> None:
    # Normal call, rate q = 0.1: perturb when u > 0.9; replace when 0.8 < u <= 0.9 half of the time.
    replaced, perturbed = _replaced_and_perturbed(severe_prob=0.0, n_genes=5)
    assert perturbed.mean() == pytest.approx(0.10, abs=0.02)
    assert replaced.mean() == pytest.approx(0.05, abs=0.015)
    # Severe call: thresholds (0.3, 0.1).
    replaced, perturbed = _replaced_and_perturbed(severe_prob=1.0, n_genes=5)
    assert perturbed.mean() == pytest.approx(0.70, abs=0.03)
    assert replaced.mean() == pytest.approx(0.20, abs=0.03)
    # Genomes with >= 10 genes: genes past 80% use (0.5, 0.3) in normal calls.
    replaced, perturbed = _replaced_and_perturbed(severe_prob=0.0, n_genes=20)
    tail = np.arange(20) > 16
    assert perturbed[tail].mean() == pytest.approx(0.5, abs=0.05)
    assert replaced[tail].mean() == pytest.approx(0.2, abs=0.05)
    assert perturbed[~tail].mean() == pytest.approx(0.10, abs=0.03)


def test_link_weights_clamped_and_mutation_num_is_weight() -> None:
    rng = np.random.default_rng(1)
    genome = _chain_genome(12, 7.9)
    for _ in range(50):
        mutate_link_weights(genome, rng, power=5.0, rate=1.0)
        assert all(-8.0 <= c.weight <= 8.0 for c in genome.connections)
        assert all(c.mutation_num == c.weight for c in genome.connections)
    assert any(abs(c.weight) == 8.0 for c in genome.connections)


def test_start_weights_uniform() -> None:
    genome = _chain_genome(2000, 0.0)
    randomize_start_weights(genome, np.random.default_rng(2), 1.0)
    w = np.array([c.weight for c in genome.connections])
    assert -1 < w.min() < -0.95 and 0.95 < w.max() < 1 and abs(w.mean()) < 0.05
    assert all(c.mutation_num == c.weight for c in genome.connections)


def test_add_node_splits_a_gene_and_reuses_within_a_generation() -> None:
    rng = np.random.default_rng(3)
    base = start_genome(2, 1)
    tracker = _tracker(base)
    a, b = copy_genome(base), copy_genome(base)
    # Force the same split: only gene 2 (input 2 -> output 4) is eligible.
    for genome in (a, b):
        for c in genome.connections:
            c.enabled = c.innovation == 2
    assert mutate_add_node(a, rng, tracker)
    assert mutate_add_node(b, rng, tracker, gru=True)  # neuron and GRU splits share the list
    for genome in (a, b):
        old = next(c for c in genome.connections if c.innovation == 2)
        assert not old.enabled
        new_in, new_out = (c for c in genome.connections if c.innovation in (4, 5))
        assert (new_in.in_id, new_in.out_id, new_in.weight) == (2, 5, 1.0)
        assert (new_out.in_id, new_out.out_id, new_out.weight) == (5, 4, old.weight)
        assert [n.id for n in genome.nodes] == [1, 2, 3, 4, 5]
        genome.validate()
    assert a.node(5).kind is NodeKind.HIDDEN
    gru = b.node(5).gru
    assert b.node(5).kind is NodeKind.GRU and gru is not None
    assert (gru.b, gru.b_u, gru.b_r, gru.w, gru.w_r, gru.w_u) == (0.0,) * 6
    assert gru.U == gru.U_r == gru.U_u == [0.0]
    tracker.end_generation()
    c = copy_genome(base)
    for g in c.connections:
        g.enabled = g.innovation == 2
    assert mutate_add_node(c, rng, tracker)
    assert c.nodes[-1].id == 6 and sorted(g.innovation for g in c.connections)[-2:] == [6, 7]


def test_add_node_never_splits_bias_or_disabled_genes() -> None:
    genome = start_genome(2, 1)
    for c in genome.connections:
        c.enabled = c.in_id == 1  # only the bias gene is enabled
    assert not mutate_add_node(genome, np.random.default_rng(0), _tracker(genome))
    assert len(genome.nodes) == 4


def _gru_genome() -> Genome:
    """bias, 2 inputs -> GRU 5 -> output 4, plus input 3 -> output 4."""
    gru = GruParams(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, [1.0, 2.0], [3.0, 4.0], [5.0, 6.0])
    nodes = [NodeGene(1, NodeKind.BIAS), NodeGene(2, NodeKind.INPUT), NodeGene(3, NodeKind.INPUT)]
    nodes += [NodeGene(4, NodeKind.OUTPUT), NodeGene(5, NodeKind.GRU, 0, gru)]
    connections = [
        ConnectionGene(1, 2, 5, 1.0),
        ConnectionGene(2, 3, 5, 1.0),
        ConnectionGene(3, 5, 4, 0.5),
        ConnectionGene(4, 3, 4, 0.7),
    ]
    genome = Genome(0, nodes, connections, start_genome(1, 1).traits, {})
    genome.validate()
    return genome


def test_split_into_a_gru_appends_a_zero_slot() -> None:
    genome = _gru_genome()
    for c in genome.connections:
        c.enabled = c.innovation == 1  # split 2 -> GRU 5
    assert mutate_add_node(genome, np.random.default_rng(0), _tracker(genome))
    gru = genome.node(5).gru
    assert gru.U == [1.0, 2.0, 0.0] and gru.U_r == [3.0, 4.0, 0.0] and gru.U_u == [5.0, 6.0, 0.0]
    genome.validate()


def test_add_link_into_gru_appends_slot_and_reuses_innovation() -> None:
    found = 0
    for seed in range(200):
        genome = _gru_genome()
        genome.connections.pop(0)  # input 2 -> GRU 5 is missing again
        genome.node(5).gru.U.pop(0), genome.node(5).gru.U_r.pop(0), genome.node(5).gru.U_u.pop(0)
        tracker = _tracker(genome)
        twin = copy_genome(genome)
        rng = np.random.default_rng(seed)
        if not mutate_add_link(genome, rng, tracker, recur_only_prob=0.0):
            continue
        new = next(c for c in genome.connections if c.innovation == 5)
        if (new.in_id, new.out_id) != (2, 5):
            continue
        found += 1
        # The new gene's slot is the last one (slot order = gene order = innovation order here).
        assert genome.node(5).gru.U == [2.0, 0.0] and genome.node(5).gru.U_u == [6.0, 0.0]
        assert -1 < new.weight < 1 and new.mutation_num == new.weight and not new.recurrent
        genome.validate()
        # The same link in another genome this generation gets the same innovation and weight.
        for retry in range(500):
            other = copy_genome(twin)
            if mutate_add_link(other, np.random.default_rng(10_000 + retry), tracker, recur_only_prob=0.0):
                match = [c for c in other.connections if (c.in_id, c.out_id) == (2, 5)]
                if match:
                    assert (match[0].innovation, match[0].weight, match[0].mutation_num) == (
                        5,
                        new.weight,
                        0.0,
                    )
                    break
        else:
            pytest.fail("no second 2 -> 5 link found")
    assert found > 0


def test_add_link_modes_and_recurrence_test() -> None:
    genome = _gru_genome()
    assert _reaches_forward(genome, 4, 2)  # 2 feeds 4: a link 4 -> 2 would be recurrent
    assert not _reaches_forward(genome, 2, 4)
    for seed in range(60):
        rng = np.random.default_rng(seed)
        g = start_genome(2, 1)
        mutate_add_node(g, rng, _tracker(g))
        tracker = _tracker(g)
        for want in (True, False):
            h = copy_genome(g)
            if mutate_add_link(h, rng, tracker, recur_only_prob=1.0 if want else 0.0):
                new = max(h.connections, key=lambda c: c.innovation)
                assert new.recurrent == want
                if not want:  # a feed-forward link never closes a feed-forward cycle, never leaves the output
                    assert h.node(new.in_id).kind is not NodeKind.OUTPUT
                    assert not _reaches_forward(g, new.in_id, new.out_id)
                assert not h.node(new.out_id).is_sensor
                h.validate()


def test_gru_self_loop_is_never_added() -> None:
    for seed in range(300):
        genome = _gru_genome()
        mutate_add_link(genome, np.random.default_rng(seed), _tracker(genome), recur_only_prob=1.0)
        assert not any(c.in_id == c.out_id == 5 for c in genome.connections)


def test_toggle_and_reenable() -> None:
    genome = _gru_genome()
    # Gene 3 (GRU 5 -> 4) is the only gene leaving node 5: it is never disabled.
    for seed in range(100):
        g = copy_genome(genome)
        mutate_toggle_enable(g, np.random.default_rng(seed))
        assert next(c for c in g.connections if c.innovation == 3).enabled
    genome.connections[1].enabled = False
    genome.connections[3].enabled = False
    mutate_gene_reenable(genome)
    assert [c.enabled for c in genome.connections] == [True, True, True, False]
    re_enabled = 0
    for seed in range(50):
        g = copy_genome(genome)
        mutate_toggle_enable(g, np.random.default_rng(seed))
        re_enabled += g.connections[3].enabled
    assert 0 < re_enabled < 50  # the toggle picks a random gene; a disabled pick is enabled


def test_gru_weights_mutate_one_gru_and_clamp() -> None:
    genome = _gru_genome()
    second = copy_genome(genome).node(5)
    second.id = 6
    genome.nodes.append(second)
    genome.connections.append(ConnectionGene(5, 2, 6, 1.0))
    genome.connections.append(ConnectionGene(6, 3, 6, 1.0))
    genome.connections.append(ConnectionGene(7, 6, 4, 1.0))
    genome.validate()
    rng = np.random.default_rng(4)
    changed_both = False
    for _ in range(100):
        before = copy_genome(genome)
        mutate_gru_weights(genome, rng, power=20.0, rate=0.5)
        diffs = [genome.node(i).gru != before.node(i).gru for i in (5, 6)]
        changed_both |= all(diffs)
        for i in (5, 6):
            p = genome.node(i).gru
            values = [p.b, p.b_u, p.b_r, p.w, p.w_r, p.w_u, *p.U, *p.U_r, *p.U_u]
            assert all(-8.0 <= v <= 8.0 for v in values) and len(p.U) == len(p.U_r) == len(p.U_u) == 2
        assert [c.weight for c in genome.connections] == [c.weight for c in before.connections]
    assert not changed_both


def test_mutation_chain_branches() -> None:
    rng = np.random.default_rng(0)
    genome = start_genome(2, 1)
    tracker = _tracker(genome)
    config = PRESETS["ap_35"]
    assert mutate(copy_genome(genome), rng, config.replace(mutate_add_node_prob=1.0), tracker) == "add_node"
    gru_only = config.replace(mutate_add_node_prob=0.0, mutate_add_gru_node_prob=1.0)
    assert mutate(copy_genome(genome), rng, gru_only, tracker) == "add_gru"
    only_weights = config.replace(
        mutate_add_node_prob=0.0,
        mutate_add_gru_node_prob=0.0,
        mutate_add_link_prob=0.0,
        mutate_link_weights_prob=1.0,
        mutate_gene_rate_prob=1.0,
    )
    g = copy_genome(genome)
    assert mutate(g, rng, only_weights, tracker) == "weights"
    assert [c.weight for c in g.connections] != [c.weight for c in genome.connections]
    assert len(g.nodes) == len(genome.nodes) and len(g.connections) == len(genome.connections)


def test_random_mutations_keep_genomes_valid_and_runnable() -> None:
    config = PRESETS["ap_35"].replace(
        mutate_add_node_prob=0.15,
        mutate_add_gru_node_prob=0.15,
        mutate_add_link_prob=0.4,
        mutate_toggle_enable_prob=0.3,
        mutate_gru_link_weights_prob=1.0,
    )
    rng = np.random.default_rng(11)
    genome = start_genome(3, 2)
    tracker = _tracker(genome)
    for step in range(300):
        mutate(genome, rng, config, tracker)
        genome.validate(f"step {step}")
        assert [c.innovation for c in genome.connections] == sorted(
            {c.innovation for c in genome.connections}
        )
        assert [n.id for n in genome.nodes] == sorted({n.id for n in genome.nodes})
        tracker.end_generation()  # one mutation per genome per generation, as in a run
    assert genome.gru_nodes and len(genome.nodes) > 10
    network = Network(genome)
    out = [network.activate([1.0, 0.5, 0.2, 0.9]) for _ in range(5)]
    assert all(0.0 <= v <= 1.0 for row in out for v in row)
