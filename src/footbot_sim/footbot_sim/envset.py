"""Environment sets as the CLIs name them: `--envs DIR_OR_FILE ...` or `--generate N --seed S`.

`neatnav ibug` and `neatnav evaluate` both resolve their environments here, so that the same arguments give
the same environments in the same order (per_env.csv rows line up between I-Bug and a genome). Only the
standard library is imported at module level: the CLIs import this before parsing arguments.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ENV_SUFFIXES = (".png", ".json")


def _natural_key(path: Path) -> list[Any]:
    # rand_env_2 before rand_env_10, so per_env.csv follows the original numbering
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def environment_files(items: Sequence[str | Path]) -> list[Path]:
    """Expand directories to their PNG/JSON files (natural order); files are kept as given."""
    files: list[Path] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            found = sorted((p for p in path.iterdir() if p.suffix.lower() in ENV_SUFFIXES), key=_natural_key)
            if not found:
                raise FileNotFoundError(f"{path}: directory has no .png or .json environment files")
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"{path}: no such environment file or directory")
    return files


def read_astar_file(path: Path, n: int) -> list[float]:
    """The first n A* lengths (m) of a file with one number per line (blank lines skipped)."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such A* lengths file")
    values: list[float] = []
    for line_no, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            value = float(line)
        except ValueError:
            raise ValueError(f"{path}: line {line_no}: not a number: {line.strip()!r}") from None
        if not value > 0:
            raise ValueError(f"{path}: line {line_no}: A* length must be > 0, got {value}")
        values.append(value)
    if len(values) < n:
        raise ValueError(f"{path}: {len(values)} A* lengths for {n} environments")
    return values[:n]


def load_environment_set(
    envs: Sequence[str | Path] | None, generate: int | None = None, seed: int = 0
) -> list[Any]:
    """`generate` environments from our generator (env i uses seed + i) if given, else the `envs` files."""
    from footbot_sim.environment import generate_environment, load_environment

    if generate is not None:
        if generate < 1:
            raise ValueError(f"--generate: need at least 1 environment, got {generate}")
        return [generate_environment(seed + i) for i in range(generate)]
    if not envs:
        raise ValueError("--envs: no environment files or directories given")
    return [load_environment(path) for path in environment_files(envs)]
