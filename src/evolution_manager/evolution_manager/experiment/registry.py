"""The experiments by name: the paper's two, plus any that a plugin module adds.

An experiment module defines a module-level `EXPERIMENT` (an `experiment.base.Experiment`, or a list of
them as `EXPERIMENTS`). The registry imports, on first use (`experiment.plugins.PluginRegistry`):
1. the built-in modules (`BUILTIN_MODULES`: bearing, no-bearing);
2. the modules named in `$NEATNAV_EXPERIMENTS` (comma-separated `module` or `module:attribute`);
3. the entry points of group `neatnav.experiments` of the installed distributions.
`register_experiment(experiment)` adds one from code (a test, a notebook). Registering an experiment also
registers its controller I/O with `neatgru_controller.task_io`, so that `task_io(name)` (the genome
controller node, `neatnav launch`) knows it. Worker processes inherit the environment, so an experiment
named in `$NEATNAV_EXPERIMENTS` is known to the `processes` and `ros` backends' workers as well.
"""

from __future__ import annotations

from neatgru_controller.task_io import register_task_io

from evolution_manager.experiment.base import Experiment
from evolution_manager.experiment.plugins import PluginRegistry

BUILTIN_MODULES = ("evolution_manager.experiment.bearing", "evolution_manager.experiment.no_bearing")
# What a caller that names no experiment gets (an empty `experiment` of the manager's Evaluate service).
DEFAULT_EXPERIMENT = "bearing"
PLUGIN_ENV = "NEATNAV_EXPERIMENTS"
ENTRY_POINT_GROUP = "neatnav.experiments"

EXPERIMENT_REGISTRY: PluginRegistry[Experiment] = PluginRegistry(
    "experiment",
    "EXPERIMENT",
    BUILTIN_MODULES,
    PLUGIN_ENV,
    ENTRY_POINT_GROUP,
    accepts=lambda value: isinstance(value, Experiment),
    name_of=lambda experiment: experiment.name,
    on_register=lambda experiment: register_task_io(experiment.io),  # task_io(name) knows it too
)


def register_experiment(experiment: Experiment) -> Experiment:
    """Add `experiment` under its name (again with the same object is a no-op; another one with a taken
    name is a ValueError). Returns it, so a module may write `EXPERIMENT = register_experiment(...)`."""
    return EXPERIMENT_REGISTRY.register(experiment)


def get_experiment(experiment: str | Experiment) -> Experiment:
    """The experiment of that name (an Experiment is registered and returned); ValueError naming the
    known names otherwise."""
    if isinstance(experiment, Experiment):
        return register_experiment(experiment)
    return EXPERIMENT_REGISTRY.get(experiment)


def experiment_names() -> tuple[str, ...]:
    """Every known experiment's name (the built-ins first, then plugins in load order)."""
    return EXPERIMENT_REGISTRY.names()


def experiments() -> tuple[Experiment, ...]:
    """Every known experiment."""
    return EXPERIMENT_REGISTRY.values()
