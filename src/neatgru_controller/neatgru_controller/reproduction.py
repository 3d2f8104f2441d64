"""One NEAT epoch: fitness sharing, offspring allocation and per-species reproduction (NEAT 1.2.1 + facts §8).

Off, as in the original runs: delta coding, stolen babies (and so super-champion offspring), complexity
regulation, novelty search, Nash averaging.
"""

from __future__ import annotations

import math

import numpy as np

from neatgru_controller.config import Config
from neatgru_controller.crossover import mate_multipoint, mate_singlepoint
from neatgru_controller.genome import Genome
from neatgru_controller.innovation import InnovationTracker
from neatgru_controller.mutation import copy_genome, mutate
from neatgru_controller.species import Organism, Species, compatibility, place


def allocate_offspring(species: list[Species], config: Config) -> None:
    """Share fitness, mark non-parents and set every species' expected_offspring (sums to the population)."""
    for s in species:
        s.adjust_fitness(config)
    organisms = [o for s in species for o in s.members]
    average = sum(o.fitness for o in organisms) / len(organisms)
    for o in organisms:
        # HEAD guard: an organism with (almost) no fitness expects nothing (also avoids 0 / 0).
        o.expected_offspring = o.fitness / average if o.fitness > config.offspring_guard else 0.0
    skim = 0.0
    total = 0
    for s in species:
        skim = s.count_offspring(skim)
        total += s.expected_offspring
    if total < len(organisms):
        # Lost precision: one more baby to the species expecting the most (the last of equals).
        best = species[0]
        for s in species:
            if s.expected_offspring >= best.expected_offspring:
                best = s
        best.expected_offspring += 1
        if total + 1 < len(organisms):
            # The population "died" (e.g. all fitness 0): the best species gets every baby.
            for s in species:
                s.expected_offspring = 0
            best.expected_offspring = len(organisms)


def _choose_dad(
    species: Species, pool: int, sorted_species: list[Species], rng: np.random.Generator, config: Config
) -> tuple[Organism, bool]:
    if rng.random() > config.interspecies_mate_rate:
        return species.members[int(rng.integers(pool + 1))], False
    other = species
    for _ in range(5):  # give up after 5 tries to find another species
        # Tends towards better species (sorted best first).
        pick = min(1.0, rng.standard_normal() / 4.0)
        index = max(0, math.floor(pick * (len(sorted_species) - 1.0) + 0.5))
        other = sorted_species[index]
        if other is not species:
            break
    return other.members[0], True


def reproduce_species(
    species: Species,
    all_species: list[Species],
    sorted_species: list[Species],
    next_species_id: int,
    rng: np.random.Generator,
    config: Config,
    tracker: InnovationTracker,
) -> int:
    """Make species.expected_offspring babies and place each in a species. Returns the next species id."""
    if species.expected_offspring <= 0:
        return next_species_id
    pool = len(species.members) - 1  # survivors only; babies are appended after them
    champion = species.members[0]
    champion_done = False
    for count in range(species.expected_offspring):
        if not champion_done and species.expected_offspring >= config.champion_clone_min_offspring:
            genome = copy_genome(champion.genome, count)  # elitism: the champion survives unchanged
            champion_done = True
        elif rng.random() < config.mutate_only_prob or pool == 0:
            genome = copy_genome(species.members[int(rng.integers(pool + 1))].genome, count)
            mutate(genome, rng, config, tracker)
        else:
            mom = species.members[int(rng.integers(pool + 1))]
            dad, outside = _choose_dad(species, pool, sorted_species, rng, config)
            genome = _mate(mom, dad, count, outside, rng, config)
            if (
                rng.random() > config.mate_only_prob
                or dad.genome.id == mom.genome.id
                or compatibility(dad.genome, mom.genome, config) == 0.0
            ):
                mutate(genome, rng, config, tracker)
        next_species_id = place(Organism(genome), all_species, config, next_species_id)
    return next_species_id


def _mate(
    mom: Organism, dad: Organism, count: int, outside: bool, rng: np.random.Generator, config: Config
) -> Genome:
    if rng.random() < config.mate_multipoint_prob:
        return mate_multipoint(mom.genome, dad.genome, count, mom.orig_fitness, dad.orig_fitness, rng)
    share = config.mate_multipoint_avg_prob / (config.mate_multipoint_avg_prob + config.mate_singlepoint_prob)
    if rng.random() < share:
        return mate_multipoint(
            mom.genome,
            dad.genome,
            count,
            mom.orig_fitness,
            dad.orig_fitness,
            rng,
            average=True,
            interspecies=outside,
        )
    return mate_singlepoint(mom.genome, dad.genome, count, rng)


def epoch(
    species: list[Species],
    next_species_id: int,
    rng: np.random.Generator,
    config: Config,
    tracker: InnovationTracker,
) -> tuple[list[Species], int]:
    """Turn the evaluated generation (organisms' `fitness` set) into the next one.

    Returns the surviving species (members = the new babies, genome ids renumbered 0..N-1) and the next
    free species id. Species order is kept; new species are appended.
    """
    allocate_offspring(species, config)
    sorted_species = sorted(species, key=lambda s: s.members[0].orig_fitness, reverse=True)
    # The old generation, kept referenced so that no id() is reused by a baby while we use the set.
    old_generation = [o for s in species for o in s.members]
    old = {id(o) for o in old_generation}
    for s in species:
        s.members = [o for o in s.members if not o.eliminate]
    for s in list(species):  # new species appended during reproduction expect no babies themselves
        next_species_id = reproduce_species(s, species, sorted_species, next_species_id, rng, config, tracker)
    survivors: list[Species] = []
    number = 0
    for s in species:
        s.members = [o for o in s.members if id(o) not in old]
        if not s.members:
            continue
        if s.novel:
            s.novel = False
        else:
            s.age += 1
        for o in s.members:
            o.genome.id = number
            number += 1
        survivors.append(s)
    tracker.end_generation()
    return survivors, next_species_id
