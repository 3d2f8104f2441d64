"""Speciation (NEAT 1.2.1 style, facts §8): compatibility distance, species and fitness sharing.

δ = c_d·D + c_e·E + c_m·W̄ with RAW disjoint/excess counts (no division by genome size); a genome joins the
first species whose representative (its first member) is closer than compat_threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from neatgru_controller.config import Config
from neatgru_controller.genome import Genome


@dataclass
class Organism:
    """A genome with its fitness bookkeeping for one generation (the genome is not edited once placed)."""

    genome: Genome
    fitness: float = 0.0  # adjusted (shared) fitness after adjust_fitness
    orig_fitness: float = 0.0  # the fitness the evaluator reported
    expected_offspring: float = 0.0
    eliminate: bool = False
    _genes: GeneIndex | None = field(default=None, repr=False, compare=False)

    @property
    def genes(self) -> GeneIndex:
        """The genome's GeneIndex, built on first use and cached (the genome does not change once placed)."""
        if self._genes is None:
            self._genes = GeneIndex.of(self.genome)
        return self._genes


@dataclass(frozen=True)
class GeneIndex:
    """innovation -> mutation_num of a genome, and its last innovation (what compatibility needs)."""

    mutation_nums: dict[int, float]
    last: float

    @classmethod
    def of(cls, genome: Genome) -> GeneIndex:
        """The index of `genome`'s connection genes (`last` = -inf when it has none)."""
        nums = {g.innovation: g.mutation_num for g in genome.connections}
        return cls(nums, max(nums, default=-math.inf))


def compatibility(a: Genome | GeneIndex, b: Genome | GeneIndex, config: Config) -> float:
    """δ between two genomes: c_d·disjoint + c_e·excess (raw counts) + c_m·mean |Δ mutation_num|."""
    ia = a if isinstance(a, GeneIndex) else GeneIndex.of(a)
    ib = b if isinstance(b, GeneIndex) else GeneIndex.of(b)
    genes_a, genes_b = ia.mutation_nums, ib.mutation_nums
    matching = genes_a.keys() & genes_b.keys()
    # Excess = genes beyond the other genome's last innovation; the rest of the non-matching are disjoint.
    if ia.last > ib.last:
        excess = sum(1 for i in genes_a if i > ib.last)
    else:
        excess = sum(1 for i in genes_b if i > ia.last)
    disjoint = len(genes_a) + len(genes_b) - 2 * len(matching) - excess
    distance = config.disjoint_coeff * disjoint + config.excess_coeff * excess
    if config.mutdiff_coeff and matching:
        # (The original divides by the matching count even when it is 0, giving NaN; we skip the term then.)
        mean_diff = sum(abs(genes_a[i] - genes_b[i]) for i in matching) / len(matching)
        distance += config.mutdiff_coeff * mean_diff
    return float(distance)


@dataclass
class Species:
    """A species; `members[0]` is its representative for compatibility tests."""

    id: int
    age: int = 1
    age_of_last_improvement: int = 0
    max_fitness_ever: float = 0.0
    novel: bool = True
    expected_offspring: int = 0
    members: list[Organism] = field(default_factory=list)

    def adjust_fitness(self, config: Config) -> None:
        """Stagnation penalty, young-species boost, sharing f/|S|; sort; mark the non-parents for death."""
        age_debt = (self.age - self.age_of_last_improvement + 1) - config.dropoff_age
        if age_debt == 0:
            age_debt = 1  # so that the penalty starts after dropoff_age - 1 stagnant generations
        size = len(self.members)
        for org in self.members:
            org.orig_fitness = org.fitness
            fitness = org.fitness
            if age_debt >= 1:
                fitness *= config.stagnation_penalty
            if self.age <= 10:
                fitness *= config.age_significance
            if fitness < 0.0:
                fitness = 0.0001
            org.fitness = fitness / size
            org.eliminate = False
        # Stable sort (the original's std::sort is not; ties keep their order here).
        self.members.sort(key=lambda o: o.fitness, reverse=True)
        if self.members[0].orig_fitness > self.max_fitness_ever:
            self.age_of_last_improvement = self.age
            self.max_fitness_ever = self.members[0].orig_fitness
        n_parents = math.floor(config.survival_thresh * size + 1.0)
        for org in self.members[n_parents:]:
            org.eliminate = True

    def count_offspring(self, skim: float) -> float:
        """Sum the members' expected offspring with fractional skimming; returns the carried skim."""
        self.expected_offspring = 0
        for org in self.members:
            whole = math.floor(org.expected_offspring)
            self.expected_offspring += whole
            skim += math.fmod(org.expected_offspring, 1.0)
            if skim > 1.0:
                extra = math.floor(skim)
                self.expected_offspring += extra
                skim -= extra
        return skim

    def summary(self) -> dict[str, Any]:
        """The species' row for the generation statistics (id, size, ages, fitnesses, expected offspring)."""
        best = max((o.orig_fitness for o in self.members), default=0.0)
        return {
            "id": self.id,
            "size": len(self.members),
            "age": self.age,
            "age_of_last_improvement": self.age_of_last_improvement,
            "max_fitness_ever": self.max_fitness_ever,
            "best_fitness": best,
            "expected_offspring": self.expected_offspring,
        }


def place(org: Organism, species: list[Species], config: Config, next_id: int) -> int:
    """Put `org` in the first compatible species or a new one (appended). Returns the next free species id."""
    for candidate in species:
        if candidate.members and (
            compatibility(org.genes, candidate.members[0].genes, config) < config.compat_threshold
        ):
            candidate.members.append(org)
            return next_id
    species.append(Species(id=next_id, members=[org]))
    return next_id + 1
