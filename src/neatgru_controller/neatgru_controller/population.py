"""The ask/tell NEAT / NEAT-GRU search, independent of what evaluates the genomes.

    population = Population(config, seed=1, start=start_genome(2, 1))
    for _ in range(100):
        genomes = population.ask()              # read-only: evaluate, don't edit
        population.tell([fitness(g) for g in genomes])

The whole state (genomes, species, innovation counters, the numpy bit-generator state) goes to and from
JSON-serialisable data, so that a run resumed from a checkpoint is bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from neatgru_controller.config import Config, config_from_mapping
from neatgru_controller.formats import genome_from_dict, genome_to_dict
from neatgru_controller.genome import ConnectionGene, Genome, NodeGene, NodeKind, Trait
from neatgru_controller.innovation import InnovationTracker
from neatgru_controller.mutation import copy_genome, randomize_start_weights, randomize_traits
from neatgru_controller.reproduction import epoch
from neatgru_controller.species import Organism, Species, place

STATE_FORMAT = "neatnav-population"
STATE_VERSION = 1


class PopulationStateError(ValueError):
    """A checkpoint that cannot be restored (the message names the field)."""


def start_genome(n_inputs: int, n_outputs: int, genome_id: int = 1) -> Genome:
    """The original start genome (facts §1): bias + n_inputs sensors, each connected to every output.

    Node ids: 1 bias, 2..n_inputs+1 inputs, then the outputs. Gene innovation = source id + (n_inputs+1)·k
    for output k; weight 0, trait 1, feed-forward. Three traits (first parameter 0.1, 0.2, 0.3).
    `start_genome(15, 2)` is the bearing start genome (ids 1..18), `start_genome(1, 2)` the no-bearing one.
    """
    if n_inputs < 0 or n_outputs < 1:
        raise ValueError(f"start genome needs n_inputs >= 0 and n_outputs >= 1, got {n_inputs}, {n_outputs}")
    n_sources = n_inputs + 1
    nodes = [NodeGene(1, NodeKind.BIAS)] + [NodeGene(2 + i, NodeKind.INPUT) for i in range(n_inputs)]
    nodes += [NodeGene(n_sources + 1 + k, NodeKind.OUTPUT) for k in range(n_outputs)]
    connections = [
        ConnectionGene(source + n_sources * k, source, n_sources + 1 + k, 0.0)
        for k in range(n_outputs)
        for source in range(1, n_sources + 1)
    ]
    traits = [Trait(i + 1, [first] + [0.0] * 7) for i, first in enumerate((0.1, 0.2, 0.3))]
    return Genome(genome_id, nodes, connections, traits, {})


class Population:
    """NEAT generations driven by ask() / tell(fitnesses)."""

    def __init__(self, config: Config, seed: int, start: Genome | None = None) -> None:
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.generation = 0
        self.best: Genome | None = None  # all-time best (only a strictly higher fitness replaces it)
        self.best_fitness: float | None = None
        self.best_generation: int | None = None
        self.history: list[dict[str, Any]] = []  # one row of statistics per told generation
        template = start if start is not None else start_genome(15, 2)
        organisms = []
        for index in range(config.pop_size):
            genome = copy_genome(template, index)
            randomize_start_weights(genome, self.rng, config.start_weight_range)
            randomize_traits(genome, self.rng)
            organisms.append(Organism(genome))
        self.tracker = InnovationTracker(
            next_node_id=max(n.id for n in template.nodes) + 1,
            next_innovation=max((c.innovation for c in template.connections), default=0) + 1,
        )
        self._species: list[Species] = []
        self._next_species_id = 1
        for org in organisms:
            self._next_species_id = place(org, self._species, config, self._next_species_id)

    # ------------------------------------------------------------------------------------------- search

    @property
    def organisms(self) -> list[Organism]:
        """Every organism of the current generation, species by species."""
        return [o for s in self._species for o in s.members]

    def ask(self) -> list[Genome]:
        """This generation's genomes, in a fixed order; tell() expects fitnesses in the same order."""
        return [o.genome for o in self.organisms]

    def tell(self, fitnesses: Sequence[float]) -> None:
        """Record this generation's fitnesses (higher is better) and breed the next generation."""
        organisms = self.organisms
        values = [float(f) for f in fitnesses]
        if len(values) != len(organisms):
            raise ValueError(f"tell() got {len(values)} fitnesses for {len(organisms)} genomes")
        bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
        if bad:
            raise ValueError(f"tell(): fitness of genome {bad[0]} is not finite ({values[bad[0]]})")
        for org, value in zip(organisms, values, strict=True):
            org.fitness = value
        best_index = int(np.argmax(values))
        if self.best_fitness is None or values[best_index] > self.best_fitness:
            self.best = copy_genome(organisms[best_index].genome)
            self.best_fitness = values[best_index]
            self.best_generation = self.generation
        self.history.append(
            {
                "generation": self.generation,
                "best": values[best_index],
                "mean": float(np.mean(values)),
                "species": len(self._species),
                "best_ever": self.best_fitness,
            }
        )
        self._species, self._next_species_id = epoch(
            self._species, self._next_species_id, self.rng, self.config, self.tracker
        )
        self.generation += 1

    @property
    def species(self) -> list[dict[str, Any]]:
        """One summary per species (id, size, age, stagnation bookkeeping, best fitness)."""
        return [s.summary() for s in self._species]

    # ------------------------------------------------------------------------------------------- state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically, as JSON-serialisable data."""
        return {
            "format": STATE_FORMAT,
            "version": STATE_VERSION,
            "config": self.config.to_dict(),
            "generation": self.generation,
            "rng": self.rng.bit_generator.state,
            "innovations": self.tracker.state_dict(),
            "next_species_id": self._next_species_id,
            "species": [
                {
                    "id": s.id,
                    "age": s.age,
                    "age_of_last_improvement": s.age_of_last_improvement,
                    "max_fitness_ever": s.max_fitness_ever,
                    "novel": s.novel,
                    "expected_offspring": s.expected_offspring,
                    "members": [genome_to_dict(o.genome) for o in s.members],
                }
                for s in self._species
            ],
            "best": None if self.best is None else genome_to_dict(self.best),
            "best_fitness": self.best_fitness,
            "best_generation": self.best_generation,
            "history": self.history,
        }

    @classmethod
    def from_state(cls, state: dict[str, Any], source: str = "<population state>") -> Population:
        """Rebuild a Population from `state_dict()` output (e.g. after a JSON round trip)."""
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise PopulationStateError(f"{source}: not a {STATE_FORMAT} state (field 'format')")
        if state.get("version") != STATE_VERSION:
            raise PopulationStateError(
                f"{source}: unsupported version {state.get('version')!r} (field 'version')"
            )
        try:
            population = cls.__new__(cls)
            population.config = config_from_mapping(state["config"], source=f"{source} field 'config'")
            population.rng = np.random.default_rng()
            population.rng.bit_generator.state = state["rng"]
            population.generation = int(state["generation"])
            population.tracker = InnovationTracker.from_state(state["innovations"])
            population._next_species_id = int(state["next_species_id"])
            population._species = [
                Species(
                    id=int(s["id"]),
                    age=int(s["age"]),
                    age_of_last_improvement=int(s["age_of_last_improvement"]),
                    max_fitness_ever=float(s["max_fitness_ever"]),
                    novel=bool(s["novel"]),
                    expected_offspring=int(s["expected_offspring"]),
                    members=[
                        Organism(genome_from_dict(g, f"{source} species {s['id']} member {k}"))
                        for k, g in enumerate(s["members"])
                    ],
                )
                for s in state["species"]
            ]
            best = state.get("best")
            population.best = None if best is None else genome_from_dict(best, f"{source} field 'best'")
            population.best_fitness = None if state["best_fitness"] is None else float(state["best_fitness"])
            population.best_generation = state.get("best_generation")
            population.history = list(state.get("history", []))
        except KeyError as exc:
            raise PopulationStateError(f"{source}: missing field {exc.args[0]!r}") from None
        except (TypeError, AttributeError) as exc:
            raise PopulationStateError(f"{source}: malformed state ({exc})") from None
        return population
