"""The paper's no-bearing experiment (facts §4, §7): reach the goal of the empty 10 m arena from its range.

Every generation runs the same trials: the arena's start position at the yaws 0, π/2, π, 3π/2, 5π/4, 80 s
each, with the goal range as the only input; fitness f2 = (L − d)³, L = 19.799 m, (L − d)/10 cubed
after a crash. `neatnav evaluate` runs the five trials and adds the fitness to each genome's summary.
"""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np
from neatgru_controller.task_io import NO_BEARING as NO_BEARING_IO

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.fitness import no_bearing_fitness
from evolution_manager.experiment.trials import Outcomes, TrialRecipe, TrialSet

if TYPE_CHECKING:
    from footbot_sim.environment import Environment

NO_BEARING_TICKS = 800  # 80 s
NO_BEARING_YAWS = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2, 5 * math.pi / 4)  # facts §4, runs use 5
NO_BEARING_ARENA_M = 10.0


@lru_cache(maxsize=8)
def arena_trials(n_trials: int) -> TrialSet:
    """`n_trials` starts in the 10 m arena, cycling through NO_BEARING_YAWS (the same every generation)."""
    from footbot_sim.environment import empty_arena

    arena = empty_arena(NO_BEARING_ARENA_M)
    x, y, _ = arena.start
    yaws = [NO_BEARING_YAWS[t % len(NO_BEARING_YAWS)] for t in range(n_trials)]
    return TrialSet(
        environments=[arena],
        world_index=np.zeros(n_trials, dtype=np.int32),
        start=np.array([(x, y, yaw) for yaw in yaws], dtype=np.float64),
        astar_m=np.full(n_trials, np.nan),
    )


def no_bearing_environments() -> list[Environment]:
    """The no-bearing trials as environments: the 10 m arena, one per start yaw (named yaw_<degrees>)."""
    from footbot_sim.environment import empty_arena

    arena = empty_arena(NO_BEARING_ARENA_M)
    x, y, _ = arena.start
    return [
        dataclasses.replace(arena, start=(x, y, yaw), name=f"yaw_{round(math.degrees(yaw))}")
        for yaw in NO_BEARING_YAWS
    ]


class ArenaExperiment(Experiment):
    """Fixed starts in the empty arena; fitness from the final distance to the goal (f2)."""

    def trials(self, task: TrialRecipe, generation: int, *, with_astar: bool = True) -> TrialSet:
        """The same arena trials every generation (no A*: the arena has none)."""
        return arena_trials(task.n_trials)

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        """f2 per trial (facts §7)."""
        return no_bearing_fitness(outcomes.final_distance_m, outcomes.collided)

    def evaluation_environments(self) -> list[Environment]:
        """The empty 10 m arena at its five start yaws."""
        return no_bearing_environments()

    def evaluation_summary(self, final_distance_m: np.ndarray, collided: np.ndarray) -> dict[str, Any]:
        """f2 per trial and its mean, under `no_bearing_fitness`."""
        fitness = no_bearing_fitness(np.asarray(final_distance_m, dtype=np.float64), collided)
        key = str(self.summary_fitness)
        return {key: [float(f) for f in fitness], f"{key}_mean": float(np.mean(fitness))}


EXPERIMENT = ArenaExperiment(
    name="no-bearing",
    io=NO_BEARING_IO,
    description="goal range only, the empty 10 m arena",
    trials_per_generation=len(NO_BEARING_YAWS),
    time_limit_ticks=NO_BEARING_TICKS,
    generations=5000,
    presets={"neat-gru": "ap_4_nb", "neat": "ap_5_nb"},
    fitness_units="fitness ((L − d)³, m³)",
    trials_description="the 5 start headings of the 10 m arena",
    summary_fitness="no_bearing_fitness",
)
