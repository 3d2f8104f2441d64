"""The one resolution of a run's settings: defaults < preset < `--config` file < options.

A run's population size, generation count and trials per generation exist both as run options
(`RunConfig.population`, `generations`, `trials`; `neatnav evolve --population …`) and as NEAT keys
(`pop_size`, `num_gens`, `num_trials` in a `[neat]` table or preset). They are aliases, resolved here once:

1. defaults: the experiment's (bearing: 150 genomes, 1000 generations, 10 trials, 300 s; no-bearing: 150,
   5000, 5, 80 s);
2. the preset: `--config NAME`, or the paper's preset for the experiment and method (ap_35, ap_39,
   ap_4_nb, ap_5_nb), whose pop_size / num_gens / num_trials match those defaults;
3. the `--config` file: only the keys it sets (a TOML `[neat]` table; its own `preset = "…"` key, else the
   paper's preset, supplies the rest; an original `.ne` file sets every key);
4. options: the run options that are set (not None), e.g. the command-line flags.
Where no `--config` is given, an experiment whose own generations or trials (`Experiment.generations`,
`trials_per_generation`) differ from its preset's num_gens / num_trials gets its own (not the paper's:
their presets agree with them).

The run directory's `config.toml` then holds the resolved values in both tables (they agree) and a
`[sources]` table naming where each came from. A `--config` key that an option overrides with another value
gives one note (the CLI prints it).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from evolution_manager.experiment.registry import get_experiment
from evolution_manager.run.config import RunConfig

# (run option, its command-line flag, the NEAT key it aliases)
ALIASES = (
    ("population", "--population", "pop_size"),
    ("generations", "--generations", "num_gens"),
    ("trials", "--trials", "num_trials"),
)
MIN_POPULATION = 2


@dataclass
class ResolvedSettings:
    """The outcome of `resolve_settings` (nothing is changed until `apply_settings`)."""

    neat: dict[str, Any]  # every NEAT key, pop_size / num_gens / num_trials equal to the run's values
    run: dict[str, Any]  # population, generations, trials, time_limit_s (s)
    sources: dict[str, str]  # "run.population" / "neat.weight_mut_power" -> where the value came from
    notes: list[str] = field(default_factory=list)  # one line per overridden --config key


def _neat_layers(config: RunConfig) -> tuple[Any, dict[str, str], str | None]:
    """(resolved neat Config, source per key, the explicit --config source or None)."""
    from neatgru_controller.config import (
        PRESETS,
        config_from_mapping,
        config_from_ne,
        neat_table,
        read_config_text,
    )

    default_preset = config.default_preset
    spec = config.neat_config
    keys = list(PRESETS[default_preset].to_dict())
    if not spec or spec in PRESETS:
        preset = spec or default_preset
        label = f"preset {preset}"
        return PRESETS[preset], dict.fromkeys(keys, label), label if spec else None
    path = Path(spec)
    if not path.is_file():
        raise FileNotFoundError(
            f"--config: {spec!r} is neither a preset ({', '.join(sorted(PRESETS))}) nor an existing file"
        )
    if path.suffix == ".ne":
        return config_from_ne(path), dict.fromkeys(keys, str(path)), str(path)
    table = neat_table(read_config_text(path), str(path))
    # Keys the file does not set come from its own `preset` key, else from the run's paper preset.
    neat = config_from_mapping(table, source=f"{path} [neat]", base=PRESETS[default_preset])
    base = table.get("preset", default_preset)
    sources = {key: str(path) if key in table else f"preset {base}" for key in keys}
    return neat, sources, str(path)


def resolve_settings(config: RunConfig) -> ResolvedSettings:
    """Resolve `config`'s NEAT parameters and aliased run options (see the module docstring)."""
    neat_config, neat_sources, explicit = _neat_layers(config)
    neat = neat_config.to_dict()
    run: dict[str, Any] = {}
    sources = {f"neat.{key}": source for key, source in neat_sources.items()}
    notes: list[str] = []
    experiment = get_experiment(config.experiment)
    # The experiment's own defaults where its preset is used as it is (the paper's presets agree with them).
    own = {"generations": experiment.generations, "trials": experiment.trials_per_generation}
    for option, flag, key in ALIASES:
        given = getattr(config, option)
        if given is not None:
            value, source = int(given), f"option {flag}"
            if explicit is not None and neat_sources[key] == explicit and neat[key] != value:
                notes.append(f"{flag} {value} overrides {key} = {neat[key]} from {explicit}")
        elif explicit is None and option in own and own[option] != neat[key]:
            value, source = int(own[option]), f"default of the {experiment.name} experiment"
        else:
            value, source = int(neat[key]), neat_sources[key]
        run[option] = neat[key] = value
        sources[f"run.{option}"] = sources[f"neat.{key}"] = source
    if run["population"] < MIN_POPULATION:
        where = sources["run.population"]
        raise ValueError(
            f"{where}: pop_size / --population = {run['population']}: a population needs at "
            f"least {MIN_POPULATION} genomes"
        )
    if config.time_limit_s is not None:
        run["time_limit_s"], sources["run.time_limit_s"] = float(config.time_limit_s), "option --time-limit-s"
    else:
        run["time_limit_s"] = experiment.time_limit_s
        sources["run.time_limit_s"] = f"default of the {experiment.name} experiment"
    return ResolvedSettings(neat, run, sources, notes)


def apply_settings(config: RunConfig, resolved: ResolvedSettings) -> RunConfig:
    """`config` with the resolved run options, `[neat]` table and sources (a copy: RunConfig is frozen)."""
    return replace(config, **resolved.run, neat=dict(resolved.neat), sources=dict(resolved.sources))
