"""A toy controller, defined in this one module (issue 18's check of the Controller API): steer and drive.

The genome's network reads the experiment's own inputs (`network_inputs` of its I/O), but its two outputs
are (forward, turn) instead of (left, right): the wheels get forward -/+ turn. It is not a GenomePolicy,
so the whole-episode kernel leaves it to the per-tick driver. `NEATNAV_CONTROLLERS=toy_controller`
(this directory on the path) makes `neatnav evolve --controller steer` run it on any experiment.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.controller import Controller


class SteerPolicy:
    """Robot r runs network `net_index[r]`; outputs (forward, turn) in [-1, 1] -> wheel speeds in cm/s."""

    def __init__(self, genomes: Sequence[Any], net_index: np.ndarray, experiment: Experiment) -> None:
        from neatgru_controller.batched import compile_networks

        self.batch = compile_networks(list(genomes))
        self.net_index = np.ascontiguousarray(net_index, dtype=np.int32)
        self.io = experiment.io

    def reset(self, n: int) -> Any:
        return self.batch.new_state(self.net_index)

    def act(self, pstate: Any, obs: Any) -> tuple[Any, np.ndarray]:
        from footbot_sim.constants import MAX_WHEEL_CM_S
        from neatgru_controller.policy import network_inputs

        inputs = network_inputs(obs, self.io, self.batch.n_inputs)
        outputs = self.batch.activate(pstate, inputs, skip=np.asarray(obs.done, dtype=bool))
        forward, turn = 2.0 * outputs[:, 0] - 1.0, 2.0 * outputs[:, 1] - 1.0  # sigmoid outputs -> [-1, 1]
        wheels = np.column_stack([forward - turn, forward + turn])
        return pstate, MAX_WHEEL_CM_S * np.clip(wheels, -1.0, 1.0)


class SteerController(Controller):
    name = "steer"
    description = "network outputs as (forward, turn)"

    def make_policy(self, experiment: Experiment, genomes: Sequence[Any], net_index: np.ndarray) -> Any:
        return SteerPolicy(genomes, net_index, experiment)


CONTROLLER = SteerController()
