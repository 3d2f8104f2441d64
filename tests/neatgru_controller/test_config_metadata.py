"""The NEAT config's keys carry their doc and range as field metadata (issue 18): DOCS, the range checks
and the TOML comments all come from it."""

from __future__ import annotations

import dataclasses

import pytest
from neatgru_controller.config import DOCS, RANGES, Config, ConfigError, config_from_mapping, param


def test_every_key_has_a_doc_and_a_range_and_the_checks_follow_them() -> None:
    fields = dataclasses.fields(Config)
    assert all(f.metadata["doc"] and f.metadata["range"] in RANGES for f in fields)
    assert {f.name: f.metadata["doc"] for f in fields} == DOCS
    ranges = {f.name: f.metadata["range"] for f in fields}
    assert ranges["mutate_add_link_prob"] == "probability" and ranges["pop_size"] == "positive"
    assert ranges["age_significance"] == "any" and ranges["weight_cap"] == "non-negative"
    with pytest.raises(ConfigError, match="probability and must lie in"):
        config_from_mapping({"mutate_add_link_prob": 1.5})
    with pytest.raises(ConfigError, match="must be >= 1"):
        config_from_mapping({"pop_size": 0})
    assert config_from_mapping({"age_significance": -1.0}).age_significance == -1.0
    with pytest.raises(ValueError, match="range 'odd'"):
        param(1.0, "doc", range="odd")
    toml = Config().to_toml()
    assert f"# {DOCS['pop_size']}\npop_size = 150\n" in toml
