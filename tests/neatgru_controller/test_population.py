"""The ask/tell Population: initial population, generations, best, checkpoints (bit-identical resume)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from neatgru_controller.config import PRESETS
from neatgru_controller.formats import genome_to_dict
from neatgru_controller.genome import Genome
from neatgru_controller.population import Population, PopulationStateError, start_genome

CONFIG = PRESETS["ap_35"].replace(
    pop_size=60, mutate_add_node_prob=0.05, mutate_add_gru_node_prob=0.05, mutate_add_link_prob=0.1
)


def toy_fitness(genome: Genome) -> float:
    """Deterministic and evaluator-free: rewards structure and a positive first weight."""
    enabled = [c for c in genome.connections if c.enabled]
    return 1.0 + 0.1 * len(genome.nodes) + max(0.0, enabled[0].weight if enabled else 0.0)


def _run(population: Population, generations: int) -> None:
    for _ in range(generations):
        population.tell([toy_fitness(g) for g in population.ask()])


def test_initial_population() -> None:
    population = Population(PRESETS["ap_35"], seed=3)
    genomes = population.ask()
    assert len(genomes) == 150 and population.generation == 0
    assert len(population.species) == 1  # identical topology: one species
    weights = np.array([[c.weight for c in g.connections] for g in genomes])
    assert weights.shape == (150, 32) and -1 < weights.min() < -0.9 and 0.9 < weights.max() < 1
    assert len({g.id for g in genomes}) == 150
    assert all(c.mutation_num == c.weight for g in genomes for c in g.connections)
    assert population.tracker.next_node_id == 19 and population.tracker.next_innovation == 33


def test_generations_keep_size_and_advance() -> None:
    population = Population(CONFIG, seed=1, start=start_genome(2, 1))
    _run(population, 10)
    genomes = population.ask()
    assert population.generation == 10 and len(genomes) == 60
    assert [g.id for g in genomes] == list(range(60))
    assert sum(s["size"] for s in population.species) == 60
    assert population.best is not None and population.best_fitness == max(
        h["best"] for h in population.history
    )
    assert population.best_fitness >= toy_fitness(population.best) - 1e-12
    assert any(len(g.nodes) > 4 for g in genomes)  # structure grew
    for g in genomes:
        g.validate()


def test_best_is_replaced_only_by_a_strictly_higher_fitness() -> None:
    population = Population(CONFIG.replace(pop_size=20), seed=2, start=start_genome(2, 1))
    population.tell([5.0] + [1.0] * 19)
    first = population.best
    population.tell([5.0] * 20)
    assert population.best is first and population.best_generation == 0
    population.tell([6.0] + [1.0] * 19)
    assert population.best is not first and population.best_fitness == 6.0 and population.best_generation == 2


def test_same_seed_same_run_other_seed_differs() -> None:
    runs = []
    for seed in (7, 7, 8):
        population = Population(CONFIG, seed=seed, start=start_genome(2, 1))
        _run(population, 6)
        runs.append(json.dumps(population.state_dict()))
    assert runs[0] == runs[1] and runs[0] != runs[2]


def test_resume_from_json_is_bit_identical() -> None:
    straight = Population(CONFIG, seed=11, start=start_genome(3, 2))
    _run(straight, 10)

    first_half = Population(CONFIG, seed=11, start=start_genome(3, 2))
    _run(first_half, 5)
    text = json.dumps(first_half.state_dict())  # the checkpoint is plain JSON text
    resumed = Population.from_state(json.loads(text))
    assert json.dumps(resumed.state_dict()) == text
    _run(resumed, 5)

    assert json.dumps(resumed.state_dict()) == json.dumps(straight.state_dict())
    assert [genome_to_dict(g) for g in resumed.ask()] == [genome_to_dict(g) for g in straight.ask()]


def test_tell_rejects_bad_fitnesses() -> None:
    population = Population(CONFIG.replace(pop_size=10), seed=0, start=start_genome(2, 1))
    with pytest.raises(ValueError, match="9 fitnesses for 10 genomes"):
        population.tell([1.0] * 9)
    with pytest.raises(ValueError, match="genome 3 is not finite"):
        population.tell([1.0, 1.0, 1.0, float("nan")] + [1.0] * 6)
    assert population.generation == 0


def test_all_zero_fitness_does_not_crash() -> None:
    population = Population(CONFIG.replace(pop_size=30), seed=0, start=start_genome(2, 1))
    for _ in range(3):
        population.tell([0.0] * len(population.ask()))
    assert len(population.ask()) == 30


@pytest.mark.parametrize(
    ("mangle", "fragment"),
    [
        (lambda s: {**s, "format": "other"}, "field 'format'"),
        (lambda s: {**s, "version": 99}, "field 'version'"),
        (lambda s: {k: v for k, v in s.items() if k != "innovations"}, "missing field 'innovations'"),
        (lambda s: {**s, "config": {**s["config"], "pop_size": "x"}}, "'pop_size'"),
    ],
)
def test_bad_state_is_a_clear_error(mangle, fragment: str) -> None:
    state = Population(CONFIG.replace(pop_size=10), seed=0, start=start_genome(2, 1)).state_dict()
    with pytest.raises(ValueError, match="checkpoint.json") as info:
        Population.from_state(mangle(state), source="checkpoint.json")
    assert fragment in str(info.value)
    assert isinstance(info.value, (PopulationStateError, ValueError))
