"""Small fakes of the search and the simulator, to test the run machinery on its own.

`ToyPopulation` is a seeded truncation-selection GA over real `Genome` objects; `ToyTask` scores a
genome from its weights and the generation's trials (no simulator). Both are deterministic, so the run
loop, checkpoints, resume and the evaluator backends can be checked for exact reproducibility.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from evolution_manager.experiment.tasks import Outcomes, Task, TrialSet
from evolution_manager.run.config import RunConfig
from evolution_manager.run.genome_codec import genome_from_dict, genome_to_dict
from evolution_manager.run.loop import Hooks
from neatgru_controller.genome import ConnectionGene, Genome, NodeGene, NodeKind


def toy_genome(genome_id: int, w: tuple[float, float]) -> Genome:
    nodes = [NodeGene(1, NodeKind.BIAS), NodeGene(2, NodeKind.INPUT), NodeGene(3, NodeKind.OUTPUT)]
    conns = [ConnectionGene(1, 1, 3, float(w[0])), ConnectionGene(2, 2, 3, float(w[1]))]
    return Genome(id=genome_id, nodes=nodes, connections=conns)


class ToyPopulation:
    def __init__(self, size: int, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.next_id = 1
        self.genomes = [self._new(self.rng.uniform(-1, 1, 2)) for _ in range(size)]
        self.species = [0]

    def _new(self, w: np.ndarray) -> Genome:
        genome = toy_genome(self.next_id, (float(w[0]), float(w[1])))
        self.next_id += 1
        return genome

    def ask(self) -> list[Genome]:
        return list(self.genomes)

    def tell(self, fitness: np.ndarray) -> None:
        order = np.argsort(-np.asarray(fitness), kind="stable")
        parents = [self.genomes[i] for i in order[: max(1, len(order) // 2)]]
        children = []
        for k in range(len(self.genomes)):
            w = np.array([c.weight for c in parents[k % len(parents)].connections])
            children.append(self._new(w + self.rng.normal(0, 0.1, 2)))
        self.genomes = children

    def state_dict(self) -> dict[str, Any]:
        return {
            "rng": self.rng.bit_generator.state,
            "next_id": self.next_id,
            "genomes": [genome_to_dict(g) for g in self.genomes],
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> ToyPopulation:
        pop = cls.__new__(cls)
        pop.rng = np.random.default_rng()
        pop.rng.bit_generator.state = state["rng"]
        pop.next_id = int(state["next_id"])
        pop.genomes = [genome_from_dict(g) for g in state["genomes"]]
        pop.species = [0]
        return pop


@dataclass(frozen=True)
class ToyTask(Task):
    """Target weights change with the generation's trials; crashing = a too large weight."""

    raw_environments = True
    rebuilds_trials = False  # keeps the inline path of the work items under test

    def trials(self, generation: int, *, with_astar: bool = True) -> TrialSet:
        rng = np.random.default_rng([self.seed, generation])
        targets = rng.uniform(-0.5, 0.5, (self.n_trials, 2))
        if self.extra.get("sleep_s"):
            time.sleep(float(self.extra["sleep_s"]))  # keeps a generation long enough to be killed in
        return TrialSet(
            environments=[{"target": t.tolist()} for t in targets],
            world_index=np.arange(self.n_trials, dtype=np.int32),
            start=np.zeros((self.n_trials, 3)),
            astar_m=np.full(self.n_trials, 2.0),
        )

    def _simulate_batch(
        self, genomes: list[Any], trials: TrialSet, radius_m: float, limit_ticks: int, record: bool
    ) -> Outcomes:
        w = np.array([[c.weight for c in g.connections] for g in genomes]).reshape(len(genomes), 1, 2)
        targets = np.array([e["target"] for e in trials.environments])[None, :, :]
        distance = np.sqrt(((w - targets) ** 2).sum(axis=2))
        collided = np.broadcast_to(np.abs(w).max(axis=2) > 2.0, distance.shape).copy()
        return Outcomes(
            success=distance < radius_m,
            collided=collided,
            steps=np.full(distance.shape, 10, dtype=np.int32),
            path_length_m=1.0 + distance,
            final_distance_m=distance,
        )


def toy_hooks(sleep_s: float = 0.0) -> Hooks:
    def make_task(config: RunConfig) -> ToyTask:
        return ToyTask(
            experiment="bearing",
            seed=config.seed,
            n_trials=config.trials or 3,
            time_limit_ticks=10,
            success_radius_m=0.3,
            aggregation=config.aggregation,
            extra={"sleep_s": sleep_s},
        )

    return Hooks(
        new_population=lambda c: ToyPopulation(c.population, c.seed),
        restore_population=lambda c, s: ToyPopulation.from_state(s),
        make_task=make_task,
        resolve=lambda c: replace(c, neat={"toy": True}),
    )


def toy_config(**changes: Any) -> RunConfig:
    values: dict[str, Any] = dict(
        experiment="bearing",
        method="neat-gru",
        seed=3,
        generations=12,
        population=8,
        checkpoint_every=4,
        test_envs="none",
        trials=3,
    )
    values.update(changes)
    return RunConfig(**values)
