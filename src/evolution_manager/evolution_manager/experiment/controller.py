"""How a genome drives a robot: a `Controller`, by name, beside the experiment that sets the task.

An experiment (`experiment.base.Experiment`) says what is evaluated: its I/O, trials, fitness. A controller
says how a genome becomes a footbot_sim BatchedPolicy on those trials (`make_policy`) and which genome a
run starts from (`start_genome`). The default, `network`, is the experiment's own (`Experiment.make_policy`
and `Experiment.start_genome`: the paper's network I/O for the paper's experiments), so a run that names no
controller is the run it always was. Another controller (another output mapping, a network feeding a
hand-written reflex, ...) is one module defining `CONTROLLER`, a Controller instance with its own `name`;
`neatnav evolve --controller NAME` (RunConfig.controller, Task.controller) runs it.

Controllers by name come from a `experiment.plugins.PluginRegistry`: the built-in `network`, modules named
in `$NEATNAV_CONTROLLERS` (comma-separated `module[:attribute]`, each defining `CONTROLLER` or
`CONTROLLERS`; worker processes inherit the variable) and entry points of group `neatnav.controllers`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.plugins import PluginRegistry

if TYPE_CHECKING:
    from footbot_sim.policy import BatchedPolicy
    from neatgru_controller.genome import Genome

DEFAULT_CONTROLLER = "network"


class Controller:
    """The experiment's own controller (subclass it and override `make_policy` for another one)."""

    name: str = DEFAULT_CONTROLLER
    description: str = "the experiment's network controller (the paper's I/O)"

    def make_policy(
        self, experiment: Experiment, genomes: Sequence[Genome], net_index: np.ndarray
    ) -> BatchedPolicy:
        """The policy of robot r: genome `net_index[r]`, on `experiment`'s sensors (its `io`)."""
        return experiment.make_policy(genomes, net_index)

    def start_genome(self, experiment: Experiment) -> Genome:
        """The genome every run of `experiment` with this controller starts from."""
        return experiment.start_genome()


CONTROLLER = Controller()  # the built-in, as a plugin module offers its own

CONTROLLER_REGISTRY: PluginRegistry[Controller] = PluginRegistry(
    "controller",
    "CONTROLLER",
    ("evolution_manager.experiment.controller",),
    "NEATNAV_CONTROLLERS",
    "neatnav.controllers",
    accepts=lambda value: isinstance(value, Controller),
    name_of=lambda controller: controller.name,
)


def get_controller(controller: str | Controller | None = None) -> Controller:
    """The controller of that name (None: `network`; a Controller is registered and returned);
    ValueError naming the known names otherwise."""
    if isinstance(controller, Controller):
        return CONTROLLER_REGISTRY.register(controller)
    return CONTROLLER_REGISTRY.get(controller or DEFAULT_CONTROLLER)


def controller_names() -> tuple[str, ...]:
    """Every known controller's name (`network` first)."""
    return CONTROLLER_REGISTRY.names()
