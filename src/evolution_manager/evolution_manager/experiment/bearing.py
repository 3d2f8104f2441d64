"""The paper's bearing experiment (facts §4, §7): maze navigation with the goal's range and bearing.

Each generation runs `trials` fresh generated 14 m mazes (seeds from the run seed, the generation and the
trial), 300 s each, with the EVOLVED_12 rays; fitness f1 = 1/sqrt(traj/A*) on success, /10 after a
crash. Runs are tested on the kim209 test mazes.
"""

from __future__ import annotations

import numpy as np
from neatgru_controller.task_io import BEARING as BEARING_IO

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.fitness import bearing_fitness
from evolution_manager.experiment.trials import Outcomes, TrialRecipe, TrialSet, trial_seed

BEARING_TRIALS = 10
BEARING_TICKS = 3000  # 300 s at 10 Hz


class MazeExperiment(Experiment):
    """Fresh generated mazes every generation; fitness from the path against A* (f1)."""

    def trials(self, task: TrialRecipe, generation: int, *, with_astar: bool = True) -> TrialSet:
        """`task.n_trials` mazes generated from (seed, generation, trial); A* only `with_astar`."""
        from footbot_sim.astar import astar_original_m
        from footbot_sim.environment import generate_environment

        envs = [generate_environment(trial_seed(task.seed, generation, t)) for t in range(task.n_trials)]
        # Only the original convention is needed (the fitness and the test metrics use it).
        if with_astar:
            astar = np.array([astar_original_m(env) for env in envs], dtype=np.float64)
        else:
            astar = np.full(task.n_trials, np.nan)
        return TrialSet(
            environments=envs,
            world_index=np.arange(task.n_trials, dtype=np.int32),
            start=np.array([env.start for env in envs], dtype=np.float64),
            astar_m=astar,
        )

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        """f1 per trial (facts §7)."""
        return bearing_fitness(
            outcomes.success, outcomes.collided, outcomes.path_length_m, trials.astar_m[None, :]
        )


EXPERIMENT = MazeExperiment(
    name="bearing",
    io=BEARING_IO,
    description="maze navigation",
    trials_per_generation=BEARING_TRIALS,
    time_limit_ticks=BEARING_TICKS,
    generations=1000,
    presets={"neat-gru": "ap_35", "neat": "ap_39"},
    test_set=True,
    fitness_units="fitness (1/√(traj/A*), trial mean; dimensionless)",
    trials_description="fresh generated 14 m mazes",
)
