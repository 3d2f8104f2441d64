"""Checkpoint format: JSON + NPZ round trip, pruning, and clear errors on bad files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.run.checkpoint import (
    CheckpointError,
    list_checkpoints,
    load_latest_checkpoint,
    save_checkpoint,
)


def _state() -> dict:
    rng = np.random.default_rng(7)
    rng.random(3)
    return {"rng": rng.bit_generator.state, "weights": np.arange(6.0).reshape(2, 3), "values": [0.1, 1 / 3]}


def test_roundtrip_restores_arrays_floats_and_rng(tmp_path: Path) -> None:
    state = _state()
    save_checkpoint(tmp_path, 5, "abc", state)
    generation, loaded = load_latest_checkpoint(tmp_path, "abc")
    assert generation == 5
    np.testing.assert_array_equal(loaded["weights"], state["weights"])
    assert loaded["values"] == [0.1, 1 / 3]
    restored = np.random.default_rng()
    restored.bit_generator.state = loaded["rng"]
    original = np.random.default_rng(7)
    original.random(3)
    assert restored.random() == original.random()


def test_keeps_only_the_newest_two(tmp_path: Path) -> None:
    for gen in (2, 4, 6):
        save_checkpoint(tmp_path, gen, "d", {"x": np.zeros(1)})
    assert [g for g, _ in list_checkpoints(tmp_path)] == [4, 6]
    assert not (tmp_path / "checkpoints" / "gen_000002.npz").exists()
    assert not any(p.name.startswith(".") for p in (tmp_path / "checkpoints").iterdir())


def test_no_checkpoint_is_none(tmp_path: Path) -> None:
    assert load_latest_checkpoint(tmp_path, "d") is None


def test_corrupt_and_incompatible_checkpoints_raise(tmp_path: Path) -> None:
    path = save_checkpoint(tmp_path, 3, "d", {"x": 1})
    with pytest.raises(CheckpointError, match="config_digest"):
        load_latest_checkpoint(tmp_path, "other")
    path.write_text(path.read_text()[:20])
    with pytest.raises(CheckpointError, match="gen_000003.json: unreadable"):
        load_latest_checkpoint(tmp_path, "d")
    bad = {"format": "neatnav-checkpoint", "version": 99, "config_digest": "d", "state": {}}
    path.write_text(json.dumps(bad))
    with pytest.raises(CheckpointError, match="version"):
        load_latest_checkpoint(tmp_path, "d")
