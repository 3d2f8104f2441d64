"""Crossover produces valid offspring (it is off for NEAT-GRU: mutate_only_prob = 1.0)."""

from __future__ import annotations

import numpy as np
import pytest
from neatgru_controller.config import PRESETS
from neatgru_controller.crossover import mate_multipoint, mate_singlepoint
from neatgru_controller.genome import Genome
from neatgru_controller.innovation import InnovationTracker
from neatgru_controller.mutation import copy_genome, mutate
from neatgru_controller.network import Network
from neatgru_controller.population import Population, start_genome

from neatgru_controller import reproduction

STRUCTURAL = PRESETS["ap_35"].replace(
    mutate_add_node_prob=0.2,
    mutate_add_gru_node_prob=0.2,
    mutate_add_link_prob=0.4,
    mutate_toggle_enable_prob=0.2,
    mutate_gru_link_weights_prob=1.0,
)


def _parents(seed: int) -> tuple[Genome, Genome]:
    """Two relatives: a common ancestor mutated separately, sharing one innovation history."""
    rng = np.random.default_rng(seed)
    ancestor = start_genome(3, 2)
    tracker = InnovationTracker(7, 9)
    for _ in range(10):
        mutate(ancestor, rng, STRUCTURAL, tracker)
        tracker.end_generation()
    mom, dad = copy_genome(ancestor, 1), copy_genome(ancestor, 2)
    for _ in range(15):
        mutate(mom, rng, STRUCTURAL, tracker)
        mutate(dad, rng, STRUCTURAL, tracker)
        tracker.end_generation()
    return mom, dad


def _check_child(child: Genome, mom: Genome, dad: Genome) -> None:
    child.validate("child")
    innovations = [c.innovation for c in child.connections]
    assert innovations == sorted(set(innovations))
    parent_genes = {(c.innovation, c.in_id, c.out_id) for c in mom.connections + dad.connections}
    assert {(c.innovation, c.in_id, c.out_id) for c in child.connections} <= parent_genes
    assert child.input_ids == mom.input_ids and child.output_ids == mom.output_ids
    network = Network(child)
    for _ in range(3):
        assert all(0.0 <= v <= 1.0 for v in network.activate([1.0, 0.2, 0.4, 0.6]))


@pytest.mark.parametrize("seed", range(12))
def test_all_three_crossovers_give_valid_children(seed: int) -> None:
    mom, dad = _parents(seed)
    rng = np.random.default_rng(100 + seed)
    children = [
        mate_multipoint(mom, dad, 7, 2.0, 1.0, rng),
        mate_multipoint(mom, dad, 7, 1.0, 1.0, rng, average=True),
        mate_multipoint(mom, dad, 7, 1.0, 3.0, rng, average=True, interspecies=True),
        mate_singlepoint(mom, dad, 7, rng),
    ]
    for child in children:
        _check_child(child, mom, dad)


def test_multipoint_keeps_only_the_better_parents_disjoint_and_excess_genes() -> None:
    for seed in range(8):
        mom, dad = _parents(seed)
        child = mate_multipoint(mom, dad, 3, 5.0, 1.0, np.random.default_rng(seed))
        mom_innovations = {c.innovation for c in mom.connections}
        assert {c.innovation for c in child.connections} <= mom_innovations
        # Matching genes come from either parent: the weights are one of the two.
        weights = {c.innovation: c.weight for c in child.connections}
        for c in dad.connections:
            if c.innovation in weights:
                assert weights[c.innovation] in (
                    c.weight,
                    next(m.weight for m in mom.connections if m.innovation == c.innovation),
                )


def test_average_crossover_averages_matching_weights() -> None:
    mom, dad = _parents(3)
    child = mate_multipoint(mom, dad, 3, 1.0, 2.0, np.random.default_rng(0), average=True)
    mom_w = {c.innovation: c.weight for c in mom.connections}
    dad_w = {c.innovation: c.weight for c in dad.connections}
    for c in child.connections:
        if c.innovation in mom_w and c.innovation in dad_w:
            assert c.weight == pytest.approx((mom_w[c.innovation] + dad_w[c.innovation]) / 2)


def test_population_never_mates_when_mutate_only_prob_is_one(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args, **kwargs):
        raise AssertionError("crossover must be off")

    monkeypatch.setattr(reproduction, "mate_multipoint", forbidden)
    monkeypatch.setattr(reproduction, "mate_singlepoint", forbidden)
    population = Population(PRESETS["ap_35"].replace(pop_size=40), seed=0, start=start_genome(2, 1))
    for _ in range(5):
        genomes = population.ask()
        population.tell([sum(abs(c.weight) for c in g.connections) for g in genomes])


def test_population_with_crossover_on_stays_valid() -> None:
    config = STRUCTURAL.replace(pop_size=40, mutate_only_prob=0.25, mate_singlepoint_prob=0.2)
    population = Population(config, seed=4, start=start_genome(2, 1))
    for _ in range(8):
        genomes = population.ask()
        for g in genomes:
            g.validate()
        population.tell([1.0 + len(g.connections) + g.connections[0].weight for g in genomes])
    assert len(population.ask()) == 40
