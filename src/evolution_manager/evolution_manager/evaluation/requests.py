"""What a service caller may ask the manager node, checked before anything runs (docs/interfaces.md, "Trust
model"). Any peer on the DDS domain can call the services, so nothing here trusts the request:

- genomes come as content (original text or neatnav JSON in the request), or as paths that must lie
  under the node's `genome_root` directory (no root: paths are refused); an error names the entry and
  what is wrong, never a byte of a file it read;
- every number is finite and within `experiment.bounds`;
- `start_run` writes only under the node's `runs_root`: `run_dir` is one relative path below it, and
  `args` are the evolve options of `START_RUN_OPTIONS` (no --out, --resume, --config FILE, --ray-address).

Pure functions (no rclpy): the node, the tests and the fuzz target call the same code.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from neatgru_controller.formats import MAX_GENOME_BYTES, genome_from_dict, load_genome, parse_original
from neatgru_controller.genome import Genome

from evolution_manager.experiment.bounds import (
    MAX_GENERATION,
    MAX_GENOMES,
    MAX_SEED,
    MAX_TRIALS,
    BoundsError,
    check_int,
    check_time_limit_s,
)


class RequestError(ValueError):
    """A request refused (the message names the field; it never quotes a file the node read)."""


@dataclass(frozen=True)
class EvaluateRequest:
    """A checked Evaluate request."""

    genomes: list[Genome]
    experiment: str
    seed: int
    generation: int
    trials: int | None  # None = the experiment's default
    time_limit_s: float | None  # None = the experiment's default


def _is_content(entry: str) -> bool:
    head = entry.lstrip()[:16]
    return head.startswith("{") or head.startswith("genomestart")


def genome_from_entry(entry: Any, index: int, genome_root: str) -> Genome:
    """One `genomes[i]` entry: genome text or JSON, or a path under `genome_root` (see the module)."""
    name = f"genomes[{index}]"
    if not isinstance(entry, str):
        raise RequestError(f"{name}: expected a string, got {type(entry).__name__}")
    if len(entry.encode("utf-8", "surrogateescape")) > MAX_GENOME_BYTES:
        raise RequestError(f"{name}: larger than the {MAX_GENOME_BYTES}-byte limit for a genome")
    if _is_content(entry):
        try:
            if entry.lstrip().startswith("{"):
                return genome_from_dict(json.loads(entry), name)
            return parse_original(entry, name)
        except RecursionError:
            raise RequestError(f"{name}: invalid genome JSON (nested too deeply)") from None
        except ValueError as exc:  # the caller's own text: its problem may be named
            raise RequestError(f"{exc!s:.300}") from None
    path = _under_root(entry, genome_root, name)
    try:
        return load_genome(path)
    except (ValueError, OSError, RecursionError) as exc:
        # Never the reader's message: it may quote the file (a content oracle for any peer).
        raise RequestError(
            f"{name}: {entry!r:.200} is not a readable genome file ({type(exc).__name__})"
        ) from None


def _under_root(entry: str, genome_root: str, name: str) -> Path:
    if not genome_root:
        raise RequestError(
            f"{name}: genome paths are refused (the node has no genome_root parameter); send the genome "
            "text or JSON itself"
        )
    root = Path(genome_root).resolve()
    candidate = Path(entry)
    path = (candidate if candidate.is_absolute() else root / candidate).resolve()
    if not path.is_relative_to(root) or not path.is_file():
        raise RequestError(f"{name}: {entry!r:.200} is not a genome file under the node's genome_root")
    return path


def check_evaluate(
    genomes: Any,
    experiment: Any,
    seed: Any,
    generation: Any,
    trials: Any,
    time_limit_s: Any,
    genome_root: str,
) -> EvaluateRequest:
    """Every field of an Evaluate request (RequestError naming the first bad one)."""
    from evolution_manager.experiment.registry import DEFAULT_EXPERIMENT, experiment_names

    entries = [g for g in list(genomes) if g != ""]
    if not entries:
        raise RequestError("genomes: lists no genome")
    if len(entries) > MAX_GENOMES:
        raise RequestError(f"genomes: {len(entries)} genomes, at most {MAX_GENOMES} per request")
    experiment = experiment or DEFAULT_EXPERIMENT
    known = experiment_names()
    if experiment not in known:
        raise RequestError(f"experiment: expected one of {', '.join(known)}, got {experiment!r:.80}")
    try:
        seed = check_int("seed", seed, 0, MAX_SEED)
        generation = check_int("generation", generation, 0, MAX_GENERATION)
        n_trials = check_int("trials", trials, 0, MAX_TRIALS)
        limit = check_time_limit_s("time_limit_s", time_limit_s, zero_is_default=True)
    except BoundsError as exc:
        raise RequestError(str(exc)) from None
    loaded = [genome_from_entry(entry, i, genome_root) for i, entry in enumerate(entries)]
    return EvaluateRequest(loaded, experiment, seed, generation, n_trials or None, limit or None)


# evolve options a start_run caller may give: option -> value pattern (None: a flag without a value).
_NUMBER = r"[0-9]{1,10}"
START_RUN_OPTIONS: dict[str, str | None] = {
    "--experiment": r"[a-z][a-z0-9_-]{0,40}",
    "--method": r"[a-z][a-z0-9_-]{0,40}",
    "--seed": _NUMBER,
    "--generations": _NUMBER,
    "--population": _NUMBER,
    "--trials": _NUMBER,
    "--time-limit-s": r"[0-9]{1,6}(\.[0-9]{1,6})?",
    "--aggregation": r"mean|median",
    "--checkpoint-every": _NUMBER,
    "--test-every": _NUMBER,
    "--test-limit": _NUMBER,
    "--test-envs": r"none",  # test mazes other than the default would be a path outside the root
    "--config": r"[A-Za-z0-9_]{1,40}",  # a preset name, never a file
    "--backend": r"inprocess|processes|ros",  # not ray: --ray-address would reach another host
    "--workers": _NUMBER,
    "--quiet": None,
}


def check_start_run(run_dir: Any, args: Any, runs_root: str) -> tuple[Path, list[str]]:
    """The run directory (under `runs_root`) and the evolve arguments of a StartRun request."""
    if not runs_root:
        raise RequestError("start_run: refused (the node has no runs_root parameter)")
    if not isinstance(run_dir, str) or not run_dir:
        raise RequestError("run_dir: empty")
    relative = Path(run_dir)
    if (
        relative.is_absolute()
        or ".." in relative.parts
        or not re.fullmatch(r"[A-Za-z0-9_./-]{1,200}", run_dir)
    ):
        raise RequestError(
            f"run_dir: {run_dir!r:.200} must be a relative path under the node's runs_root (letters, digits, "
            "'_', '-', '.', '/'; no '..')"
        )
    root = Path(runs_root).resolve()
    target = (root / relative).resolve()
    if not target.is_relative_to(root) or target == root:
        raise RequestError(f"run_dir: {run_dir!r:.200} leaves the node's runs_root")
    return target, _evolve_args(list(args))


def _evolve_args(args: list[Any]) -> list[str]:
    out: list[str] = []
    items = iter(args)
    for option in items:
        if not isinstance(option, str) or option not in START_RUN_OPTIONS:
            allowed = ", ".join(START_RUN_OPTIONS)
            raise RequestError(f"args: {option!r:.80} is not an allowed evolve option ({allowed})")
        pattern = START_RUN_OPTIONS[option]
        if pattern is None:
            out.append(option)
            continue
        value = next(items, None)
        if not isinstance(value, str) or not re.fullmatch(pattern, value):
            raise RequestError(f"args: {option} needs a value matching {pattern!r}, got {value!r:.80}")
        out.append(f"{option}={value}")
    return out
