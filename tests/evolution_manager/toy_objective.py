"""A toy objective, defined in this one module (issue 18's check of the Objective API): a novelty bonus.

A genome's behaviour is its mean final distance to the goal; the archive keeps the best genome's
behaviour of every generation, and the score is the fitness plus the distance of the behaviour to the
nearest archived one. The archive is state carried across generations (saved in checkpoints).
`NEATNAV_OBJECTIVES=toy_objective` (this directory on the path) makes `--objective novelty` known.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from evolution_manager.evaluation.evaluator import Evaluation
from evolution_manager.evaluation.objective import Objective


class Novelty(Objective):
    name = "novelty"

    def __init__(self) -> None:
        self.archive: list[float] = []

    def scores(self, evaluation: Evaluation, genomes: Sequence[Any], generation: int) -> np.ndarray:
        behaviour = evaluation.outcomes.final_distance_m.mean(axis=1)
        if self.archive:
            bonus = np.abs(behaviour[:, None] - np.array(self.archive)[None, :]).min(axis=1)
        else:
            bonus = np.zeros_like(behaviour)
        scores = evaluation.fitness + bonus
        self.archive.append(float(behaviour[int(np.argmax(scores))]))
        return scores

    def state_dict(self) -> dict[str, Any]:
        return {"archive": list(self.archive)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.archive = [float(v) for v in state.get("archive", [])]


OBJECTIVE = Novelty
