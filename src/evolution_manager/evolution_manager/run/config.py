"""The resolved configuration of one run (`RUN/config.toml`) and its digest.

`[run]` holds the run options, `[neat]` the resolved NEAT parameters. The digest covers everything that
changes results; `backend` and `workers` are left out on purpose (results do not depend on them, so a run
may be resumed on another backend), and so is `generations` (so a finished run may be extended).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w

from evolution_manager.experiment.bounds import MAX_TIME_LIMIT_S
from evolution_manager.run.atomic import atomic_write_text

METHODS = ("neat", "neat-gru")
# Left out of the digest: results do not depend on them (backend, workers), or a run may be extended
# (generations: nothing before the last generation depends on the count; `evolve --resume --generations`).
NOT_IN_DIGEST = ("backend", "workers", "generations")
# Written to config.toml (and so in the digest) only when set to another value: the files and digests of
# runs made before the option existed stay as they were.
OMITTED_WHEN_DEFAULT = {"objective": "fitness", "controller": "network"}


def option(
    doc: str,
    default: Any = dataclasses.MISSING,
    *,
    check: Callable[[Any], bool] | None = None,
    expected: str = "",
    choices: Callable[[], tuple[str, ...]] | None = None,
    unset: Any = None,
) -> Any:
    """A RunConfig field with its metadata (as neat-python's ConfigParameter): `doc` (one line), its
    range (`check`, stated as `expected`) or its `choices` (the names it may take, read when checked:
    registries load plugins), and `unset`, the value that stands for None in config.toml and
    campaign.toml (TOML has no null). None values are not checked."""
    metadata = {"doc": doc, "check": check, "expected": expected, "choices": choices, "unset": unset}
    if default is dataclasses.MISSING:
        return field(metadata=metadata)
    return field(default=default, metadata=metadata)


def _registered(module: str, function: str) -> Callable[[], tuple[str, ...]]:
    """The names of a registry, imported when first asked (`module.function()`)."""

    def names() -> tuple[str, ...]:
        return tuple(getattr(importlib.import_module(module), function)())

    return names


def _backends() -> dict[str, str]:
    from evolution_manager.evaluation.evaluator import BACKENDS

    return BACKENDS


def _aggregations() -> tuple[str, ...]:
    from evolution_manager.experiment.fitness import AGGREGATIONS

    return tuple(AGGREGATIONS)


@dataclass(frozen=True)
class RunConfig:
    """One run's options (`[run]`), resolved NEAT parameters (`[neat]`) and their sources.

    Frozen: change a copy (`dataclasses.replace`). None = unset: generations, population and trials come
    from the NEAT config and the time limit from the experiment, resolved once at start (run.settings);
    `config.toml` then holds the resolved values.
    """

    experiment: str = option(
        "the experiment (experiment.registry)",
        choices=_registered("evolution_manager.experiment.registry", "experiment_names"),
    )
    method: str = option("the search: neat or neat-gru", choices=lambda: METHODS)
    seed: int = option("the run seed: every random draw of the run derives from it")
    generations: int | None = option(
        "generations (None: the NEAT config's num_gens)",
        None,
        check=lambda v: v >= 1,
        expected=">= 1",
        unset=0,
    )
    population: int | None = option(
        "genomes per generation (None: the NEAT config's pop_size)",
        None,
        check=lambda v: v >= 2,
        expected=">= 2",
        unset=0,
    )
    neat_config: str | None = option(
        "NEAT preset name or file (None: the experiment's preset for the method)", None, unset=""
    )
    backend: str = option(
        "evaluation backend (evaluation.evaluator.BACKENDS)", "inprocess", choices=lambda: tuple(_backends())
    )
    workers: int | None = option(
        "worker processes / nodes (None: all cores)", None, check=lambda v: v >= 1, expected=">= 1", unset=0
    )
    aggregation: str = option(
        "how a genome's trial fitnesses combine", "mean", choices=lambda: tuple(_aggregations())
    )
    trials: int | None = option(
        "trials per generation (None: the NEAT config's num_trials)",
        None,
        check=lambda v: v >= 1,
        expected=">= 1",
        unset=0,
    )
    time_limit_s: float | None = option(
        "training episode limit in s (None: the experiment's)",
        None,
        check=lambda v: 0 < v <= MAX_TIME_LIMIT_S,
        expected=f"in (0, {MAX_TIME_LIMIT_S:g}] s",
        unset=0.0,
    )
    checkpoint_every: int = option(
        "generations between checkpoints", 10, check=lambda v: v >= 1, expected=">= 1"
    )
    test_every: int = option(
        "generations between test evaluations", 25, check=lambda v: v >= 1, expected=">= 1"
    )
    test_envs: str = option(
        'test environments ("": ../shared/datasets/kim209/envs; "none": no test evaluations)', ""
    )
    test_limit: int | None = option(
        "test environments used (None: every one)", None, check=lambda v: v >= 1, expected=">= 1", unset=0
    )
    objective: str = option(
        "what the search maximises (evaluation.objective)",
        "fitness",
        choices=_registered("evolution_manager.evaluation.objective", "objective_names"),
    )
    controller: str = option(
        "how a genome drives a robot (experiment.controller)",
        "network",
        choices=_registered("evolution_manager.experiment.controller", "controller_names"),
    )
    neat: dict[str, Any] = field(default_factory=dict)  # resolved NEAT parameters (filled at start)
    sources: dict[str, str] = field(default_factory=dict)  # where each resolved value came from

    @classmethod
    def from_fields(cls, **values: Any) -> RunConfig:
        """A config from its file form (config.toml's `[run]`, a campaign template): each field's `unset`
        value (0, "") read as None."""
        decoded = {key: _decode(key, value) for key, value in values.items()}
        return cls(**decoded)

    def file_fields(self) -> dict[str, Any]:
        """The `[run]` fields in their file form (None written as the field's `unset` value)."""
        return {
            f.name: f.metadata["unset"] if getattr(self, f.name) is None else getattr(self, f.name)
            for f in fields(self)
            if f.name not in ("neat", "sources")
        }

    def validate(self, source: str = "config") -> RunConfig:
        """Check every option against its metadata (`choices`, `check`); returns self, or ValueError
        naming `source` and the field."""
        for f in fields(self):
            value, meta = getattr(self, f.name), f.metadata
            if value is None or not meta:
                continue
            choices = meta["choices"]() if meta["choices"] is not None else None
            if choices is not None and value not in choices:
                raise ValueError(
                    f"{source}: field {f.name!r} = {value!r}, expected one of {', '.join(choices)}"
                )
            if meta["check"] is not None and not meta["check"](value):
                raise ValueError(f"{source}: field {f.name!r} = {value!r}, expected {meta['expected']}")
        return self

    @property
    def planned_generations(self) -> int:
        """The generation count once resolved (ValueError before `run.settings` has resolved it)."""
        if self.generations is None:
            raise ValueError(
                "config: field 'generations' is not resolved yet (run.settings.resolve_settings)"
            )
        return self.generations

    @property
    def tests_wanted(self) -> bool:
        """False when `test_envs` is "none" (no test evaluations, whatever the experiment)."""
        return self.test_envs.lower() != "none"

    @property
    def preset(self) -> str:
        """The NEAT preset name or file: `neat_config`, or the experiment's preset for the method."""
        return self.neat_config or self.default_preset

    @property
    def default_preset(self) -> str:
        """The experiment's NEAT preset for the run's method (the paper's: ap_35, ap_39, ap_4_nb, ap_5_nb)."""
        from evolution_manager.experiment.registry import get_experiment

        return get_experiment(self.experiment).preset(self.method)

    def to_toml_dict(self) -> dict[str, Any]:
        """The `[run]`, `[neat]` (and `[sources]` when known) tables of `config.toml`."""
        run = {
            k: v
            for k, v in self.file_fields().items()
            if k not in OMITTED_WHEN_DEFAULT or v != OMITTED_WHEN_DEFAULT[k]
        }
        sources = {"sources": dict(self.sources)} if self.sources else {}
        return {"run": run, "neat": dict(self.neat), **sources}

    def digest(self) -> str:
        """sha256 hex digest of everything that changes results (not NOT_IN_DIGEST nor the sources)."""
        data = self.to_toml_dict()
        data.pop("sources", None)  # provenance only: results do not depend on it
        for key in NOT_IN_DIGEST:
            data["run"].pop(key, None)
        data["neat"].pop("num_gens", None)  # the NEAT alias of generations
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()

    def save(self, path: Path) -> None:
        """Write the config as TOML to `path`, atomically (None values left out: TOML has no null)."""
        atomic_write_text(path, tomli_w.dumps(_toml_safe(self.to_toml_dict())))

    @classmethod
    def load(cls, path: Path) -> RunConfig:
        """Read and validate a `config.toml`; FileNotFoundError or ValueError naming the file and field."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: run configuration not found (is this a neatnav run directory?)")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ValueError(f"{path}: malformed TOML ({exc})") from None
        run = data.get("run")
        if not isinstance(run, dict):
            raise ValueError(f"{path}: table [run] is missing")
        for key in run:
            if key not in _FIELD_TYPES:
                raise ValueError(f"{path}: [run] field {key!r} is unknown")
        for key in ("experiment", "method", "seed", "generations"):
            if key not in run:
                raise ValueError(f"{path}: [run] field {key!r} is missing")
        values: dict[str, Any] = {}
        for key, value in run.items():
            kind = _FIELD_TYPES[key]
            if kind is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise ValueError(f"{path}: [run] field {key!r} = {value!r} must be {kind.__name__}")
            values[key] = value
        sources = data.get("sources", {})
        if not isinstance(sources, dict):
            raise ValueError(f"{path}: [sources] must be a table")
        config = cls.from_fields(**values, neat=dict(data.get("neat", {})), sources=dict(sources))
        return config.validate(str(path))


# The `[run]` fields and their file types, from the annotations (what `RunConfig.load` accepts).
_TYPES: dict[str, type] = {"str": str, "int": int, "float": float}
_FIELD_TYPES: dict[str, type] = {
    f.name: _TYPES[str(f.type).removesuffix(" | None")]
    for f in fields(RunConfig)
    if f.name not in ("neat", "sources")
}


def _decode(key: str, value: Any) -> Any:
    """A field's file value: its `unset` value (0, "") is None."""
    meta = _FIELD_META.get(key)
    unset = meta.get("unset") if meta is not None else None
    if unset is not None and value == unset and not isinstance(value, bool):
        return None
    return value


_FIELD_META: dict[str, Mapping[str, Any]] = {f.name: f.metadata for f in fields(RunConfig)}


def _toml_safe(node: Any) -> Any:
    """TOML has no null: drop None values; tuples become lists."""
    if isinstance(node, dict):
        return {str(k): _toml_safe(v) for k, v in node.items() if v is not None}
    if isinstance(node, list | tuple):
        return [_toml_safe(v) for v in node]
    return node
