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
import math
import re
from collections.abc import Callable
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


class ConfigChangedError(CheckpointError):
    """A checkpoint of another configuration: config.toml was changed since it was written."""


def checkpoint_dir(run_dir: Path) -> Path:
    """The run's checkpoints/ directory."""
    return Path(run_dir) / "checkpoints"


def save_checkpoint(run_dir: Path, generation: int, config_digest: str, state: dict[str, Any]) -> Path:
    """Write checkpoints/gen_GGGGGG.json (+ .npz for arrays) atomically; prune to the newest KEEP."""
    directory = checkpoint_dir(run_dir)
    if directory.exists() and not directory.is_dir():
        raise CheckpointError(f"{directory}: exists but is not a directory (remove it)")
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
    """(generation, path) of every checkpoint, oldest first (CheckpointError when checkpoints/ is not a
    directory)."""
    directory = checkpoint_dir(run_dir)
    if directory.exists() and not directory.is_dir():
        raise CheckpointError(f"{directory}: exists but is not a directory (remove it)")
    if not directory.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in directory.iterdir() if (m := _NAME.match(p.name))]
    return sorted(found)


def load_latest_checkpoint(
    run_dir: Path, config_digest: str, say: Callable[[str], None] | None = None
) -> tuple[int, dict[str, Any]] | None:
    """The newest readable checkpoint, validated against the run's config; None when there is none yet.

    A damaged newest checkpoint (truncated by a full disk, edited) falls back to the older kept one,
    which `say` reports; when every kept checkpoint is damaged the newest one's error is raised.
    """
    found = list_checkpoints(run_dir)
    if not found:
        return None
    errors: list[CheckpointError] = []
    for generation, path in reversed(found):
        try:
            state = load_checkpoint(path, config_digest, generation)
        except ConfigChangedError:
            raise  # a changed configuration is no damage: an older checkpoint would not match either
        except CheckpointError as exc:
            errors.append(exc)
            continue
        if errors and say is not None:
            say(f"{errors[0]}; resuming from the older checkpoint {path.name} instead")
        return generation, state
    raise errors[0]


def _parse_json(path: Path) -> Any:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint ({exc})") from None
    except RecursionError:  # e.g. 100k nested '[': not a checkpoint neatnav wrote
        raise CheckpointError(f"{path}: unreadable checkpoint (nested too deeply)") from None


def load_checkpoint(path: Path, config_digest: str, generation: int | None = None) -> dict[str, Any]:
    """The state saved in a checkpoint file (CheckpointError naming the file on any problem).

    `generation` (the number in the file name): the file's own `generation` field must equal it.
    """
    payload = _parse_json(path)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: field 'format' is not {FORMAT!r}")
    if payload.get("version") != VERSION:
        raise CheckpointError(
            f"{path}: field 'version' is {payload.get('version')!r}, this neatnav reads {VERSION}"
        )
    if payload.get("config_digest") != config_digest:
        raise ConfigChangedError(
            f"{path}: field 'config_digest' does not match config.toml (the run configuration was changed)"
        )
    if generation is not None and not _is_int(payload.get("generation"), generation):
        raise CheckpointError(
            f"{path}: field 'generation' is {payload.get('generation')!r}, the file name says {generation}"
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


def _is_int(value: Any, expected: int | None = None) -> bool:
    """An int (not a bool), equal to `expected` when given."""
    ok = isinstance(value, int) and not isinstance(value, bool)
    return ok and (expected is None or value == expected)


def _is_count(value: Any, low: int, high: int) -> bool:
    return _is_int(value) and low <= value <= high


def _is_finite(value: Any) -> bool:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    return ok and math.isfinite(value)


def check_loop_state(loop: Any, generation: int, planned: int, where: str) -> None:
    """The checkpoint's `state.loop` against the checkpoint's generation and the run's planned count
    (CheckpointError naming `where` and the field): the loop resumes only from a state it could have
    written itself."""

    def bad(name: str, expected: str) -> CheckpointError:
        value = loop.get(name) if isinstance(loop, dict) else loop
        return CheckpointError(f"{where}: field 'loop.{name}' = {value!r:.80}, expected {expected}")

    if not isinstance(loop, dict):
        raise CheckpointError(f"{where}: field 'loop' is not an object")
    if not _is_int(loop.get("generation"), generation):
        raise bad("generation", f"{generation} (the checkpoint's generation)")
    if generation > planned:
        raise CheckpointError(
            f"{where}: the checkpoint is at generation {generation}, but config.toml plans {planned} "
            "(a run cannot be shortened; restore [run] generations)"
        )
    if not (_is_finite(loop.get("elapsed_s", 0.0)) and loop.get("elapsed_s", 0.0) >= 0):
        raise bad("elapsed_s", "a finite number >= 0")
    tested = loop.get("tested_best_generation")
    if tested is not None and not _is_count(tested, 1, generation):
        raise bad("tested_best_generation", f"null or a generation 1..{generation}")
    best = loop.get("best")
    if best is not None and not (
        isinstance(best, list)
        and len(best) == 3
        and _is_count(best[0], 1, generation)
        and _is_finite(best[1])
        and isinstance(best[2], dict)
    ):
        raise bad("best", f"null or [generation 1..{generation}, fitness, genome]")
    tops = loop.get("recent_tops", [])

    def entry_ok(e: Any) -> bool:
        return (
            isinstance(e, list)
            and len(e) == 4
            and _is_count(e[0], 1, generation)
            and _is_count(e[1], 1, 10**9)
            and _is_finite(e[2])
            and isinstance(e[3], dict)
        )

    if not (isinstance(tops, list) and all(isinstance(t, list) and all(map(entry_ok, t)) for t in tops)):
        raise bad("recent_tops", "lists of [generation, rank, fitness, genome]")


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
