"""A toy experiment, defined in this one module and nowhere else (issue 18's check of the Experiment API).

Its own controller I/O (bias, goal range, heading: 3 inputs, no rays), its own controller (`ToyPolicy`,
the networks fed those inputs), its own trials (the 10 m arena from two headings, 3 s), fitness (metres
gained towards the goal, /10 after a crash) and start genome (the default: bias + 2 inputs -> 2 wheels).
`NEATNAV_EXPERIMENTS=toy_experiment` (with this directory on the path) makes `neatnav evolve
--experiment toy` run it; `EXPERIMENT` is what the registry reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.trials import Outcomes, TrialRecipe, TrialSet
from neatgru_controller.task_io import TaskIO

TOY_IO = TaskIO("toy", "range_only", 3)  # bias, range / 10 m, yaw / pi
START_DISTANCE_M = math.hypot(4.0 + 2.5, 4.0 + 2.5)  # the arena's start to its goal


class ToyPolicy:
    """Genome networks fed (1, range / 10 m, yaw / pi): a controller of this experiment's own."""

    def __init__(self, genomes: Sequence[Any], net_index: np.ndarray) -> None:
        from neatgru_controller.batched import compile_networks

        self.batch = compile_networks(list(genomes))
        self.net_index = np.ascontiguousarray(net_index, dtype=np.int32)

    def reset(self, n: int) -> Any:
        return self.batch.new_state(self.net_index)

    def act(self, pstate: Any, obs: Any) -> tuple[Any, np.ndarray]:
        from neatgru_controller.policy import wheel_speeds

        inputs = np.column_stack(
            [np.ones(len(obs.range_cm)), np.minimum(obs.range_cm / 1000.0, 1.0), obs.yaw / math.pi]
        )
        outputs = self.batch.activate(pstate, inputs, skip=np.asarray(obs.done, dtype=bool))
        return pstate, wheel_speeds(outputs)


class ToyExperiment(Experiment):
    def trials(self, task: TrialRecipe, generation: int, *, with_astar: bool = True) -> TrialSet:
        from footbot_sim.environment import empty_arena

        arena = empty_arena(10.0)
        x, y, _ = arena.start
        yaws = [(0.25 + 0.5 * t) * math.pi for t in range(task.n_trials)]
        return TrialSet(
            environments=[arena],
            world_index=np.zeros(task.n_trials, dtype=np.int32),
            start=np.array([(x, y, yaw) for yaw in yaws]),
            astar_m=np.full(task.n_trials, np.nan),
        )

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        gained = START_DISTANCE_M - outcomes.final_distance_m
        return np.where(outcomes.collided, gained / 10.0, gained)

    def make_policy(self, genomes: Sequence[Any], net_index: np.ndarray) -> ToyPolicy:
        return ToyPolicy(genomes, net_index)


EXPERIMENT = ToyExperiment(
    name="toy",
    io=TOY_IO,
    description="a toy: drive towards the arena's goal",
    trials_per_generation=2,
    time_limit_ticks=30,
    generations=3,
    presets={"neat": "ap_5_nb", "neat-gru": "ap_4_nb"},
    fitness_units="metres gained",
    trials_description="the 10 m arena from 2 headings",
)
