"""Extending a campaign: more runs (seeds) and/or more generations, everything else unchanged.

A run extended to N generations is identical to a run that asked for N from the start (see
`loop.resume_run(generations=...)`), so an extended campaign equals one asked at its new size.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any


def extended_spec(existing: Any, asked: Any, path: Path) -> tuple[Any, str]:
    """The campaign `asked` when it only extends `existing` (a CampaignSpec), with what grows.

    A generation count left unset in `asked` keeps the existing one. Anything else that differs, fewer
    runs or fewer generations raise ValueError naming `path` and the difference.
    """
    old_template, new_template = dict(existing.template), dict(asked.template)
    # 0 (or absent) = the NEAT config's num_gens: "not asked"
    old_gens = old_template.pop("generations", None) or None
    new_gens = new_template.pop("generations", None) or old_gens
    differences = [
        f"{name} {a!r} -> {b!r}"
        for name, a, b in (
            ("experiment", existing.experiment, asked.experiment),
            ("methods", list(existing.methods), list(asked.methods)),
            ("first seed", existing.first_seed, asked.first_seed),
        )
        if a != b
    ]
    differences += [
        f"{key} {old_template.get(key)!r} -> {new_template.get(key)!r}"
        for key in sorted(set(old_template) | set(new_template))
        if old_template.get(key) != new_template.get(key)
    ]
    if differences:
        raise ValueError(f"{path}: holds another campaign ({'; '.join(differences)}); use another --out")
    if asked.runs < existing.runs:
        raise ValueError(
            f"{path}: the campaign has {existing.runs} runs per method; --runs {asked.runs} "
            "cannot remove runs"
        )
    if old_gens is not None and new_gens is not None and new_gens < old_gens:
        raise ValueError(
            f"{path}: the campaign has {old_gens} generations; --generations {new_gens} "
            "cannot shorten its runs"
        )
    changes = []
    if asked.runs > existing.runs:
        changes.append(f"runs per method {existing.runs} -> {asked.runs}")
    if new_gens != old_gens:
        changes.append(f"generations {old_gens} -> {new_gens}")
    template = dict(existing.template)
    if new_gens is not None:  # else the runs keep their NEAT config's count
        template["generations"] = new_gens
    return replace(existing, runs=asked.runs, template=template), ", ".join(changes)
