"""The one place that talks to neatgru_controller's search (Population, NEAT configs).

Keeping these calls together means a change in the search package's API touches one small module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from evolution_manager.run.config import RunConfig

if TYPE_CHECKING:
    from neatgru_controller.config import Config


def resolve_run_settings(config: RunConfig) -> RunConfig:
    """The run resolved: its NEAT parameters (a preset name, a TOML file or an original .ne file) and its
    population, generations, trials and time limit, with their sources (defaults < preset < --config
    file < options; see evolution_manager.run.settings), in a copy of `config`.
    """
    from evolution_manager.run.settings import apply_settings, resolve_settings

    return apply_settings(config, resolve_settings(config))


def new_population(config: RunConfig) -> Any:
    """A fresh Population of the run's `[neat]` parameters and seed, from the start genome of the run's
    controller on its experiment (the experiment's own by default)."""
    from neatgru_controller.population import Population

    from evolution_manager.experiment.controller import get_controller
    from evolution_manager.experiment.registry import get_experiment

    # Facts §1: bias + 15 sensors (bearing) or bias + range (no-bearing), each to the 2 wheels.
    start = get_controller(config.controller).start_genome(get_experiment(config.experiment))
    return Population(_neat_from_dict(config.neat), int(config.seed), start=start)


def restore_population(config: RunConfig, state: dict[str, Any]) -> Any:
    """The Population of a checkpoint's `state` (errors name the run's method)."""
    from neatgru_controller.population import Population

    return Population.from_state(state, source=f"checkpoint of the {config.method} run")


def population_state(population: Any) -> dict[str, Any]:
    """The Population's JSON-ready state (genomes, species, counters, RNG) for a checkpoint."""
    return population.state_dict()


def species_count(population: object) -> int:
    """Number of species in `population` (0 when it reports none)."""
    for name in ("species_count", "n_species"):
        value = getattr(population, name, None)
        if value is not None:
            return int(value() if callable(value) else value)
    species = getattr(population, "species", None)
    return len(species) if species is not None else 0


def _neat_from_dict(data: dict[str, Any]) -> Config:
    from neatgru_controller.config import config_from_mapping

    return config_from_mapping(data, source="config.toml [neat]")
