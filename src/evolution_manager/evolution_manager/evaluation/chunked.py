"""The public base of the chunked backends (processes, ROS 2 workers, Ray): genome slices as work items.

`ChunkedEvaluator(workers)` splits a run's genomes into contiguous slices (`split_evenly`), sends one
work item per slice (evaluation.work) through `_submit`, the one method a backend implements, and joins
the replies in order. A generation whose task rebuilds its trials sends only the generation number; this
process builds its own copy (with the A* lengths scoring needs) while the workers simulate.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.evaluation.evaluator import TASK_OPTIONS, Evaluator, InProcessEvaluator
from evolution_manager.evaluation.work import decode_outcomes, encode_trial_source, work_item
from evolution_manager.experiment.tasks import Outcomes, SimOptions, Task, TrialSet


def split_evenly(n_items: int, n_parts: int) -> list[tuple[int, int]]:
    """Contiguous [start, stop) slices, sizes differing by at most one, no empty slice."""
    n_parts = max(1, min(n_parts, n_items))
    bounds = np.linspace(0, n_items, n_parts + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


class ChunkedEvaluator(Evaluator):
    """The backends that ship work items (evaluation.work) to workers: a subclass implements `_submit`.

    A run's genomes are split into `workers` contiguous slices, one work item each, all sharing one
    encoded trial source; a generation's trials travel as their recipe when the task rebuilds them.
    """

    def __init__(self, workers: int) -> None:
        super().__init__()
        self.workers = max(1, int(workers))

    def _start_generation(
        self, genomes: Sequence[Genome], task: Task, generation: int
    ) -> tuple[Callable[[], Outcomes], TrialSet]:
        if not task.rebuilds_trials or not genomes:
            return super()._start_generation(genomes, task, generation)
        # The workers rebuild the generation's mazes from its number; this process builds its own copy
        # (with the A* lengths that scoring needs) while they simulate.
        outcomes_of = self._start(genomes, task, encode_trial_source(generation), TASK_OPTIONS)
        return outcomes_of, task.trials(generation)

    def _run(self, genomes: Sequence[Genome], task: Task, trials: TrialSet, options: SimOptions) -> Outcomes:
        if not genomes:
            return InProcessEvaluator().run([], task, trials)
        return self._start(genomes, task, encode_trial_source(trials), options)()

    def _start(
        self, genomes: Sequence[Genome], task: Task, source: dict[str, Any], options: SimOptions
    ) -> Callable[[], Outcomes]:
        # The trial source is encoded once: every worker runs the same trials.
        slices = split_evenly(len(genomes), self.workers)
        requests = [work_item(task, source, genomes[a:b], options) for a, b in slices]
        replies_of = self._submit(requests)
        return lambda: Outcomes.concatenate([decode_outcomes(reply) for reply in replies_of()])

    @abstractmethod
    def _submit(self, requests: list[dict[str, Any]]) -> Callable[[], list[dict[str, Any]]]:
        """Send the work items; a call that returns their replies in request order (waiting for them)."""
