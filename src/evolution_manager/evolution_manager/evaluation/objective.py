"""What the search maximises: an `Objective`, computed from an `Evaluation` after the backend returns it.

The default objective, `fitness`, is the task's own aggregated fitness (the paper's f1 / f2). Another
objective (novelty search, a size penalty, several fitness terms combined) turns an Evaluation (its
fitness, per-trial fitness and outcomes: successes, final distances, trajectories) and the genomes into
the values the search is told; backends never see it, so every backend serves every objective. An
objective may keep state across generations (a novelty archive): `state_dict()` is saved in each
checkpoint and `load_state_dict()` restores it on resume, so a resumed run stays identical.

Objectives by name (`neatnav evolve --objective NAME`, RunConfig.objective) come from a
`experiment.plugins.PluginRegistry`: the built-in `fitness`, modules named in `$NEATNAV_OBJECTIVES`
(each defining `OBJECTIVE`, an Objective subclass, or `OBJECTIVES`) and entry points of group
`neatnav.objectives`. Each run makes its own instance (`make_objective(name)`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.evaluation.evaluator import Evaluation
from evolution_manager.experiment.plugins import PluginRegistry

DEFAULT_OBJECTIVE = "fitness"


class Objective:
    """The task's fitness, as it is (subclass it and override `scores` for another objective)."""

    name: ClassVar[str] = DEFAULT_OBJECTIVE

    def scores(self, evaluation: Evaluation, genomes: Sequence[Genome], generation: int) -> np.ndarray:
        """float64 [n_genomes], higher is better: what the search is told for this generation."""
        return np.asarray(evaluation.fitness, dtype=np.float64)

    def state_dict(self) -> dict[str, Any]:
        """JSON-able state carried across generations (saved in checkpoints; empty: none)."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict()`'s value (on resume)."""
        return None


OBJECTIVE = Objective  # the built-in, as a plugin module offers its own

OBJECTIVE_REGISTRY: PluginRegistry[type[Objective]] = PluginRegistry(
    "objective",
    "OBJECTIVE",
    ("evolution_manager.evaluation.objective",),
    "NEATNAV_OBJECTIVES",
    "neatnav.objectives",
    accepts=lambda value: isinstance(value, type) and issubclass(value, Objective),
    name_of=lambda cls: cls.name,
)


def objective_names() -> tuple[str, ...]:
    """Every known objective's name (`fitness` first)."""
    return OBJECTIVE_REGISTRY.names()


def make_objective(name: str | None = None) -> Objective:
    """A new instance of the objective `name` (None: the task's fitness); ValueError for an unknown name."""
    return OBJECTIVE_REGISTRY.get(name or DEFAULT_OBJECTIVE)()
