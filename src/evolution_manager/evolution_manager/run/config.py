"""The resolved configuration of one run (`RUN/config.toml`) and its digest.

`[run]` holds the run options, `[neat]` the resolved NEAT parameters. The digest covers everything that
changes results; `backend` and `workers` are left out on purpose (results do not depend on them, so a run
may be resumed on another backend), and so is `generations` (so a finished run may be extended).
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w

from evolution_manager.run.atomic import atomic_write_text

METHODS = ("neat", "neat-gru")
# Left out of the digest: results do not depend on them (backend, workers), or a run may be extended
# (generations: nothing before the last generation depends on the count; `evolve --resume --generations`).
NOT_IN_DIGEST = ("backend", "workers", "generations")
# Written to config.toml (and so in the digest) only when set to another value: the files and digests of
# runs made before the option existed stay as they were.
OMITTED_WHEN_DEFAULT = {"objective": "fitness"}


@dataclass
class RunConfig:
    """One run's options (`[run]`), resolved NEAT parameters (`[neat]`) and their sources."""

    experiment: str
    method: str
    seed: int
    # 0 = from the NEAT config (num_gens / pop_size), resolved once at start (run.settings)
    generations: int = 0
    population: int = 0
    neat_config: str = ""  # preset name or file; "" = the paper's preset for experiment/method
    backend: str = "inprocess"
    workers: int = 0  # 0 = all cores
    aggregation: str = "mean"
    trials: int = 0  # 0 = from the NEAT config (num_trials; the experiment default 10 / 5)
    time_limit_s: float = 0.0  # 0 = the experiment default (300 / 80)
    checkpoint_every: int = 10
    test_every: int = 25
    test_envs: str = ""  # "" = ../shared/datasets/kim209/envs; "none" = no test evaluations
    test_limit: int = 0  # 0 = every test environment
    objective: str = "fitness"  # what the search maximises (evaluation.objective): the task's fitness
    neat: dict[str, Any] = field(default_factory=dict)  # resolved NEAT parameters (filled at start)
    sources: dict[str, str] = field(default_factory=dict)  # where each resolved value came from

    def validate(self, source: str = "config") -> RunConfig:
        """Check every option; returns self, or ValueError naming `source` and the field."""
        from evolution_manager.evaluation.evaluator import BACKENDS
        from evolution_manager.evaluation.objective import objective_names
        from evolution_manager.experiment.bounds import MAX_TIME_LIMIT_S
        from evolution_manager.experiment.fitness import AGGREGATIONS
        from evolution_manager.experiment.registry import experiment_names

        experiments, objectives = experiment_names(), objective_names()
        checks = [
            ("experiment", self.experiment in experiments, f"one of {', '.join(experiments)}"),
            ("objective", self.objective in objectives, f"one of {', '.join(objectives)}"),
            ("method", self.method in METHODS, f"one of {', '.join(METHODS)}"),
            ("backend", self.backend in BACKENDS, f"one of {', '.join(BACKENDS)}"),
            ("aggregation", self.aggregation in AGGREGATIONS, f"one of {', '.join(AGGREGATIONS)}"),
            ("generations", self.generations >= 0, ">= 1 (0 = from the NEAT config)"),
            ("population", self.population == 0 or self.population >= 2, ">= 2 (0 = from the NEAT config)"),
            ("checkpoint_every", self.checkpoint_every >= 1, ">= 1"),
            ("test_every", self.test_every >= 1, ">= 1"),
            ("trials", self.trials >= 0, ">= 0"),
            ("time_limit_s", 0 <= self.time_limit_s <= MAX_TIME_LIMIT_S, f"in 0..{MAX_TIME_LIMIT_S:g} s"),
            ("workers", self.workers >= 0, ">= 0"),
            ("test_limit", self.test_limit >= 0, ">= 0"),
        ]
        for name, ok, expected in checks:
            if not ok:
                raise ValueError(f"{source}: field {name!r} = {getattr(self, name)!r}, expected {expected}")
        return self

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
            for k, v in asdict(self).items()
            if k not in ("neat", "sources")
            and (k not in OMITTED_WHEN_DEFAULT or v != OMITTED_WHEN_DEFAULT[k])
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
        return cls(**values, neat=dict(data.get("neat", {})), sources=dict(sources)).validate(str(path))


# The `[run]` fields and their types, from the annotations (what `RunConfig.load` accepts).
_TYPES: dict[str, type] = {"str": str, "int": int, "float": float}
_FIELD_TYPES: dict[str, type] = {
    f.name: _TYPES[str(f.type)] for f in fields(RunConfig) if f.name not in ("neat", "sources")
}


def _toml_safe(node: Any) -> Any:
    """TOML has no null: drop None values; tuples become lists."""
    if isinstance(node, dict):
        return {str(k): _toml_safe(v) for k, v in node.items() if v is not None}
    if isinstance(node, list | tuple):
        return [_toml_safe(v) for v in node]
    return node
