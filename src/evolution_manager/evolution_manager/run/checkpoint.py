"""Checkpoints: JSON (+ an optional NPZ for arrays), written atomically, no pickle.

Layout: `RUN/checkpoints/gen_<GGGGGG>.json` and, when the state holds numpy arrays,
`gen_<GGGGGG>.npz` next to it (written first, so a JSON file always has its arrays). The JSON is
```
{"format": "neatnav-checkpoint", "version": 1, "generation": G, "config_digest": "<sha256 of config.toml>",
 "state": {...}}
```
where `state` is any JSON tree; an array inside it is replaced by `{"__ndarray__": "<key>"}` and stored
under that key in the NPZ (loaded with allow_pickle=False). Only the newest `KEEP` checkpoints stay.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.run.atomic import atomic_write_bytes, atomic_write_json

FORMAT = "neatnav-checkpoint"
VERSION = 1
KEEP = 2
_NAME = re.compile(r"^gen_(\d{6,})\.json$")


class CheckpointError(ValueError):
    """A corrupt or incompatible checkpoint (the message names the file and the problem)."""


def checkpoint_dir(run_dir: Path) -> Path:
    """The run's checkpoints/ directory."""
    return Path(run_dir) / "checkpoints"


def save_checkpoint(run_dir: Path, generation: int, config_digest: str, state: dict[str, Any]) -> Path:
    """Write checkpoints/gen_GGGGGG.json (+ .npz for arrays) atomically; prune to the newest KEEP."""
    directory = checkpoint_dir(run_dir)
    directory.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    tree = _extract_arrays(state, arrays)
    stem = f"gen_{generation:06d}"
    if arrays:
        buffer = io.BytesIO()
        named: dict[str, Any] = dict(arrays)  # numpy's annotation reads **kwargs as its own keywords
        np.savez(buffer, **named)
        atomic_write_bytes(directory / f"{stem}.npz", buffer.getvalue())
    path = directory / f"{stem}.json"
    atomic_write_json(
        path,
        {
            "format": FORMAT,
            "version": VERSION,
            "generation": int(generation),
            "config_digest": config_digest,
            "state": tree,
        },
    )
    _prune(directory)
    return path


def list_checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """(generation, path) of every checkpoint, oldest first."""
    directory = checkpoint_dir(run_dir)
    if not directory.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in directory.iterdir() if (m := _NAME.match(p.name))]
    return sorted(found)


def load_latest_checkpoint(run_dir: Path, config_digest: str) -> tuple[int, dict[str, Any]] | None:
    """The newest checkpoint, validated against the run's config; None when there is none yet."""
    found = list_checkpoints(run_dir)
    if not found:
        return None
    generation, path = found[-1]
    return generation, load_checkpoint(path, config_digest)


def load_checkpoint(path: Path, config_digest: str) -> dict[str, Any]:
    """The state saved in a checkpoint file (CheckpointError naming the file on any problem)."""
    try:
        payload = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint ({exc})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: field 'format' is not {FORMAT!r}")
    if payload.get("version") != VERSION:
        raise CheckpointError(
            f"{path}: field 'version' is {payload.get('version')!r}, this neatnav reads {VERSION}"
        )
    if payload.get("config_digest") != config_digest:
        raise CheckpointError(
            f"{path}: field 'config_digest' does not match config.toml (the run configuration was changed)"
        )
    if not isinstance(payload.get("state"), dict):
        raise CheckpointError(f"{path}: field 'state' is missing")
    npz = Path(path).with_suffix(".npz")
    arrays: dict[str, np.ndarray] = {}
    if npz.exists():
        try:
            with np.load(npz, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as exc:
            raise CheckpointError(f"{npz}: unreadable checkpoint arrays ({exc})") from None
    return _restore_arrays(payload["state"], arrays, npz)


def _extract_arrays(node: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(node, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = node
        return {"__ndarray__": key}
    if isinstance(node, dict):
        return {str(k): _extract_arrays(v, arrays) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [_extract_arrays(v, arrays) for v in node]
    if isinstance(node, np.generic):
        return node.item()
    return node


def _restore_arrays(node: Any, arrays: dict[str, np.ndarray], npz: Path) -> Any:
    if isinstance(node, dict):
        if set(node) == {"__ndarray__"}:
            key = node["__ndarray__"]
            if key not in arrays:
                raise CheckpointError(f"{npz}: array {key!r} referenced by the checkpoint is missing")
            return arrays[key]
        return {k: _restore_arrays(v, arrays, npz) for k, v in node.items()}
    if isinstance(node, list):
        return [_restore_arrays(v, arrays, npz) for v in node]
    return node


def _prune(directory: Path) -> None:
    found = sorted((int(m.group(1)), p) for p in directory.iterdir() if (m := _NAME.match(p.name)))
    for _, path in found[:-KEEP]:
        path.with_suffix(".npz").unlink(missing_ok=True)
        path.unlink(missing_ok=True)
