"""The rows a run reports, as typed records: `GenerationRow` (generations.csv) and `TestRow` (test_evals.csv).

Each field is one column, in file order; its metadata says where else it goes:
- `log`: the field is in the run log's summary message (runlog.mcap; `required` ones always are);
- `api`: the field is in the rows of `evolution_manager.api.evolve` (`api.ROW_KEYS`);
- `timing`: the field is a wall-clock measurement (not reproduced by a resume; FITNESS_COLUMNS are the
  others).
The CSV columns, the run log's JSON schemas and the API keys all come from these classes. A row reads as
a mapping of column -> value (`row["best"]`, `dict(row)`), which is what reporters receive.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

_JSON_TYPES = {"int": "integer", "float": "number", "str": "string"}


def column(*, log: bool = False, api: bool = False, timing: bool = False, required: bool = False) -> Any:
    """A row field with its metadata (see the module docstring)."""
    return field(metadata={"log": log or required, "api": api, "timing": timing, "required": required})


class Row(Mapping[str, Any]):
    """A dataclass row that reads as a mapping of its columns."""

    title: ClassVar[str]  # the run log schema's title

    @classmethod
    def columns(cls) -> list[str]:
        """Every column, in file order."""
        return [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]

    @classmethod
    def columns_where(cls, flag: str) -> tuple[str, ...]:
        """The columns whose metadata sets `flag` (log, api, timing, required), in file order."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.metadata.get(flag))  # type: ignore[arg-type]

    @classmethod
    def log_schema(cls) -> dict[str, Any]:
        """The JSON schema of the row's run log message (the `log` columns)."""
        fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        properties = {
            name: {"type": _JSON_TYPES[str(fields[name].type)]} for name in cls.columns_where("log")
        }
        return {
            "title": cls.title,
            "type": "object",
            "properties": properties,
            "required": list(cls.columns_where("required")),
        }

    def log_message(self) -> dict[str, Any]:
        """The row's run log message (its `log` columns)."""
        return {name: self[name] for name in self.columns_where("log")}

    def __getitem__(self, key: str) -> Any:
        if key not in self.columns():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self.columns())

    def __len__(self) -> int:
        return len(self.columns())


@dataclass(frozen=True)
class GenerationRow(Row):
    """One generation of a run (generations.csv): fitness columns first, then timing."""

    title: ClassVar[str] = "neatnav.Generation"

    generation: int = column(required=True, api=True)
    best: float = column(required=True, api=True)
    mean: float = column(required=True, api=True)
    median: float = column(api=True)
    min: float = column(api=True)
    best_genome_id: int = column(api=True)
    max_successes: int = column()
    mean_successes: float = column()
    solved: int = column()  # 1 when a genome reached the goal in every trial of the generation
    species: int = column(log=True, api=True)
    mean_nodes: float = column(log=True)
    mean_hidden_nodes: float = column()
    mean_gru_nodes: float = column(log=True)
    mean_connections: float = column()
    eval_s: float = column(log=True, api=True, timing=True)
    robot_steps: int = column(timing=True)
    robot_steps_per_s: float = column(log=True, api=True, timing=True)
    generation_s: float = column(api=True, timing=True)


@dataclass(frozen=True)
class TestRow(Row):
    """One genome tested on the test set (test_evals.csv)."""

    __test__ = False  # not a pytest test class
    title: ClassVar[str] = "neatnav.TestEval"

    generation: int = column(required=True)
    label: str = column(required=True)
    source_generation: int = column()
    rank: int = column()
    genome_id: int = column()
    train_fitness: float = column()
    finishes: int = column()
    n_envs: int = column()
    success_rate: float = column(log=True)
    traj_astar_mean: float = column(log=True)
    traj_astar_median: float = column(log=True)
    mean_fitness: float = column()
    crashes: int = column()
    genome_file: str = column()


GENERATION_COLUMNS = GenerationRow.columns()
FITNESS_COLUMNS = [c for c in GENERATION_COLUMNS if c not in GenerationRow.columns_where("timing")]
TEST_COLUMNS = TestRow.columns()
