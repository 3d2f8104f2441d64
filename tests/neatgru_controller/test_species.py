"""Speciation and offspring allocation (facts §8, NEAT 1.2.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from neatgru_controller.config import PRESETS
from neatgru_controller.genome import ConnectionGene, Genome
from neatgru_controller.innovation import InnovationTracker
from neatgru_controller.mutation import copy_genome
from neatgru_controller.population import start_genome
from neatgru_controller.reproduction import allocate_offspring, reproduce_species
from neatgru_controller.species import Organism, Species, compatibility, place

CONFIG = PRESETS["ap_35"]  # c_d = 1, c_e = 2, threshold 3


def _with_innovations(innovations: list[int], mutation_num: float = 0.0) -> Genome:
    genome = start_genome(1, 1)
    genome.connections = [ConnectionGene(i, 1, 3, 0.5, mutation_num=mutation_num) for i in innovations]
    return genome


def test_compatibility_uses_raw_disjoint_and_excess_counts() -> None:
    a = _with_innovations([1, 2, 3, 5, 8, 9])
    b = _with_innovations([1, 2, 4, 5, 6])
    # Disjoint: 3, 4 (a) and 6 (b) -> 3 ; excess: 8, 9 -> 2.
    assert compatibility(a, b, CONFIG) == pytest.approx(1.0 * 3 + 2.0 * 2)
    assert compatibility(b, a, CONFIG) == compatibility(a, b, CONFIG)
    nb = PRESETS["ap_4_nb"]
    assert compatibility(a, b, nb) == pytest.approx(1.25 * 3 + 1.25 * 2)
    assert compatibility(a, copy_genome(a), CONFIG) == 0.0


def test_mutdiff_term_is_the_mean_difference_of_matching_genes() -> None:
    a = _with_innovations([1, 2, 3], mutation_num=1.0)
    b = _with_innovations([1, 2], mutation_num=-0.5)
    config = CONFIG.replace(mutdiff_coeff=0.4)
    assert compatibility(a, b, config) == pytest.approx(2.0 * 1 + 0.4 * 1.5)
    assert compatibility(a, b, CONFIG) == pytest.approx(2.0)  # coefficient 0 by default


def test_place_joins_first_compatible_species_else_new() -> None:
    species: list[Species] = []
    next_id = 1
    base = _with_innovations([1, 2, 3])
    for innovations in ([1, 2, 3], [1, 2, 3, 4], [1, 2, 3, 4, 5], [1, 2]):
        next_id = place(Organism(_with_innovations(innovations)), species, CONFIG, next_id)
    # δ(base, +4) = 2 < 3 joins; δ(base, +4 +5) = 4 -> new species; [1, 2] vs base: excess 1 -> 2 joins.
    assert [len(s.members) for s in species] == [3, 1]
    assert [s.id for s in species] == [1, 2] and next_id == 3
    assert compatibility(base, species[1].members[0].genome, CONFIG) >= CONFIG.compat_threshold


def _species(fitnesses: list[float], **fields) -> Species:
    return Species(id=1, members=[Organism(start_genome(1, 1), fitness=f) for f in fitnesses], **fields)


def test_sharing_survival_and_sorting() -> None:
    s = _species([1.0, 4.0, 3.0, 2.0, 5.0])
    s.adjust_fitness(CONFIG)
    assert [o.orig_fitness for o in s.members] == [5.0, 4.0, 3.0, 2.0, 1.0]
    assert [o.fitness for o in s.members] == pytest.approx([1.0, 0.8, 0.6, 0.4, 0.2])  # f / |S|
    # floor(0.55 * 5 + 1) = 3 parents survive.
    assert [o.eliminate for o in s.members] == [False, False, False, True, True]
    assert s.max_fitness_ever == 5.0 and s.age_of_last_improvement == 1


def test_negative_fitness_is_floored() -> None:
    s = _species([-3.0, 1.0])
    s.adjust_fitness(CONFIG)
    assert s.members[1].fitness == pytest.approx(0.0001 / 2)


@pytest.mark.parametrize(("stagnant", "penalised"), [(22, False), (23, False), (24, True), (30, True)])
def test_stagnation_penalty_after_dropoff_minus_one_generations(stagnant: int, penalised: bool) -> None:
    s = _species([2.0, 2.0], age=10 + stagnant, age_of_last_improvement=10, max_fitness_ever=9.0)
    s.adjust_fitness(CONFIG)
    expected = 2.0 / 2 * (0.01 if penalised else 1.0)
    assert s.members[0].fitness == pytest.approx(expected)


def test_fractional_skimming() -> None:
    s = _species([1.0, 1.0, 1.0])
    for o, e in zip(s.members, (1.4, 0.4, 0.4), strict=True):
        o.expected_offspring = e
    skim = s.count_offspring(0.0)
    # 1 + 0 + 0 whole; fractions 0.4 + 0.4 + 0.4 = 1.2 > 1 -> one more; skim 0.2 carried.
    assert s.expected_offspring == 2 and skim == pytest.approx(0.2)


def _population_species(fitness_by_species: list[list[float]]) -> list[Species]:
    return [
        Species(id=i + 1, members=[Organism(start_genome(1, 1), fitness=f) for f in fs])
        for i, fs in enumerate(fitness_by_species)
    ]


def test_allocation_sums_to_population_size() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        sizes = rng.integers(1, 20, size=rng.integers(1, 8))
        species = _population_species([list(rng.random(n) * 10) for n in sizes])
        allocate_offspring(species, CONFIG)
        assert sum(s.expected_offspring for s in species) == sum(sizes)


def test_allocation_is_proportional_to_shared_fitness() -> None:
    species = _population_species([[3.0] * 10, [1.0] * 10])
    allocate_offspring(species, CONFIG)
    assert [s.expected_offspring for s in species] == [15, 5]


def test_all_zero_fitness_gives_every_baby_to_one_species() -> None:
    species = _population_species([[0.0] * 4, [0.0] * 6])
    allocate_offspring(species, CONFIG)
    assert sorted(s.expected_offspring for s in species) == [0, 10]


def test_guard_gives_no_offspring_to_near_zero_fitness() -> None:
    species = _population_species([[1.0] * 5, [1e-5] * 5])  # shared 2e-6 > 1e-6 guard would not apply
    allocate_offspring(species, CONFIG.replace(offspring_guard=1e-5))
    assert [s.expected_offspring for s in species] == [10, 0]


def test_champion_is_cloned_when_two_or_more_babies() -> None:
    rng = np.random.default_rng(1)
    members = []
    for k in range(4):
        genome = start_genome(2, 1)
        genome.connections[0].weight = float(k)
        members.append(Organism(genome, fitness=float(k)))
    species = [Species(id=1, members=members)]
    allocate_offspring(species, CONFIG)
    species[0].members = [o for o in species[0].members if not o.eliminate]
    champion = species[0].members[0].genome
    assert species[0].expected_offspring == 4
    tracker = InnovationTracker(10, 10)
    reproduce_species(species[0], species, species, 2, rng, CONFIG, tracker)
    babies = [o for s in species for o in s.members if all(o is not m for m in members)]
    assert len(babies) == 4
    assert math.isclose(champion.connections[0].weight, 3.0)
    # The first baby is the unchanged champion (elitism).
    assert [c.weight for c in babies[0].genome.connections] == [c.weight for c in champion.connections]


def test_single_baby_species_does_not_clone() -> None:
    """With one expected baby (< 2) the baby is a mutated copy of a survivor, never the bare clone path."""
    config = CONFIG.replace(mutate_link_weights_prob=1.0, mutate_gene_rate_prob=1.0, link_severe_prob=1.0)
    members = [Organism(start_genome(2, 1), fitness=1.0)]
    species = [Species(id=1, members=members, expected_offspring=1)]
    changed = 0
    for seed in range(20):
        species = [Species(id=1, members=list(members), expected_offspring=1)]
        reproduce_species(
            species[0], species, species, 2, np.random.default_rng(seed), config, InnovationTracker(9, 9)
        )
        baby = next(o for s in species for o in s.members if o is not members[0])
        changed += [c.weight for c in baby.genome.connections] != [0.0, 0.0, 0.0]
    assert changed >= 18
