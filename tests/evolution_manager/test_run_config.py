"""RunConfig (issue 18, item 6): frozen, None for unset, field metadata, files as older runs wrote them."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest
from evolution_manager.run.config import RunConfig
from evolution_manager.run.loop import extend_generations

# config.toml [run] as runs wrote it before the Optional fields: 0 and "" stood for "unset".
LEGACY_RUN = """[run]
experiment = "bearing"
method = "neat-gru"
seed = 4
generations = 30
population = 0
neat_config = ""
backend = "inprocess"
workers = 0
aggregation = "mean"
trials = 0
time_limit_s = 0.0
checkpoint_every = 10
test_every = 25
test_envs = "none"
test_limit = 0

[neat]
pop_size = 150
"""


def test_a_legacy_config_reads_unset_as_none_and_writes_the_same_file(tmp_path: Path) -> None:
    path = tmp_path / "config.toml"
    path.write_text(LEGACY_RUN)
    config = RunConfig.load(path)
    unset = ("population", "neat_config", "workers", "trials", "time_limit_s", "test_limit")
    assert all(getattr(config, name) is None for name in unset) and config.generations == 30
    assert config.to_toml_dict()["run"] == tomllib.loads(LEGACY_RUN)["run"]  # hence the same digest
    config.save(tmp_path / "again.toml")
    assert (tmp_path / "again.toml").read_text() == LEGACY_RUN
    assert RunConfig.load(tmp_path / "again.toml").digest() == config.digest()


def test_config_is_frozen_and_changed_by_copy() -> None:
    sources = {"run.generations": "x"}
    config = RunConfig("bearing", "neat", 1, generations=5, neat={"num_gens": 5}, sources=sources)
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.generations = 6  # type: ignore[misc]
    longer = extend_generations(config, 9)
    assert (longer.generations, longer.neat["num_gens"]) == (9, 9)
    assert (config.generations, config.neat["num_gens"]) == (5, 5)  # the original is unchanged
    assert longer.sources["run.generations"] == "option --generations (extension of the run)"
    assert config.sources["run.generations"] == "x"


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"generations": 0}, r"field 'generations' = 0, expected >= 1"),
        ({"population": 1}, r"field 'population' = 1, expected >= 2"),
        ({"time_limit_s": 4000.0}, r"field 'time_limit_s' = 4000.0, expected in \(0, 3600\] s"),
        ({"method": "cma-es"}, r"field 'method' = 'cma-es', expected one of neat, neat-gru"),
        ({"controller": "joystick"}, r"field 'controller' = 'joystick', expected one of network"),
        ({"backend": "gpu"}, r"field 'backend' = 'gpu', expected one of inprocess, processes, ros, ray"),
    ],
)
def test_validation_comes_from_the_field_metadata(changes: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=f"^here: {message}"):
        RunConfig(**{"experiment": "bearing", "method": "neat", "seed": 1, **changes}).validate("here")


def test_every_run_option_documents_itself() -> None:
    options = [f for f in dataclasses.fields(RunConfig) if f.name not in ("neat", "sources")]
    assert all(f.metadata["doc"] for f in options)
    # the fields that may be unset say how a file writes them (TOML has no null)
    optional = {f.name: f.metadata["unset"] for f in options if "None" in str(f.type)}
    assert optional == {
        "generations": 0,
        "population": 0,
        "neat_config": "",
        "workers": 0,
        "trials": 0,
        "time_limit_s": 0.0,
        "test_limit": 0,
    }
    with pytest.raises(ValueError, match="'generations' is not resolved yet"):
        _ = RunConfig("bearing", "neat", 1).planned_generations
