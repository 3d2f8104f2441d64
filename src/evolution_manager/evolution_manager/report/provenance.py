"""What produced a report: the neatnav version, the command lines of the campaigns and runs, their config."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

from evolution_manager.report.discovery import RunData
from evolution_manager.run.campaign import CampaignSpec

# `neatnav campaign` option -> the RunConfig field it sets (same order as `neatnav campaign --help`).
CAMPAIGN_OPTIONS = (
    ("--generations", "generations"),
    ("--population", "population"),
    ("--aggregation", "aggregation"),
    ("--trials", "trials"),
    ("--time-limit", "time_limit_s"),
    ("--checkpoint-every", "checkpoint_every"),
    ("--test-every", "test_every"),
    ("--test-envs", "test_envs"),
    ("--test-limit", "test_limit"),
)


def version() -> str:
    """'neatnav 0.1.0 (git abc1234)' when the code (src/) is the commit's, else the tree hash of the code.

    A report is usually committed together with the code that made it, so at writing time the code is
    not committed yet. The stamp then gives the git tree hash of src/ as it is on disk (tracked and
    untracked files that git does not ignore): `git rev-parse COMMIT:src` prints the same hash for the
    commit that holds this code, whichever it is.
    """
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as package_version

    try:
        text = f"neatnav {package_version('evolution_manager')}"
    except PackageNotFoundError:
        text = "neatnav (version unknown: not installed)"
    repo = Path(__file__).resolve().parents[4]
    try:
        commit = _git(repo, "rev-parse", "--short", "HEAD")
        committed = _git(repo, "rev-parse", "HEAD:src")
        listed = _git(repo, "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--", "src")
    except (OSError, subprocess.SubprocessError):
        return text
    on_disk = source_tree_hash(repo, "src", [name for name in listed.split("\0") if name])
    if on_disk == committed:
        return f"{text} (git {commit}, src/ tree {on_disk[:10]})"
    return (
        f"{text} (code: src/ tree {on_disk[:10]}, on top of git {commit}; `git rev-parse COMMIT:src` gives "
        "this hash for the commit that holds the code)"
    )


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=10, check=True
    ).stdout.strip()


def source_tree_hash(repo: Path, prefix: str, files: list[str]) -> str:
    """The git tree hash (SHA-1) of directory `prefix` of `repo` holding `files` (paths relative to `repo`,
    all under `prefix`), computed from the files on disk as git would store them; nothing is written."""
    import hashlib
    import os

    def obj(kind: str, data: bytes) -> bytes:
        return hashlib.sha1(f"{kind} {len(data)}\0".encode() + data, usedforsecurity=False).digest()

    root: dict[str, Any] = {}
    for name in files:
        path = repo / name
        if path.is_symlink():
            entry = ("120000", obj("blob", os.readlink(path).encode()))
        elif path.is_file():
            executable = os.access(path, os.X_OK)
            entry = ("100755" if executable else "100644", obj("blob", path.read_bytes()))
        else:
            continue  # a tracked file deleted on disk
        node = root
        parts = name.removeprefix(prefix.rstrip("/") + "/").split("/")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = entry

    def tree(node: dict[str, Any]) -> bytes:
        entries = []
        for key, value in node.items():
            if isinstance(value, dict):
                entries.append((key + "/", b"40000 " + key.encode() + b"\0" + tree(value)))
            else:
                entries.append((key, value[0].encode() + b" " + key.encode() + b"\0" + value[1]))
        return obj("tree", b"".join(data for _, data in sorted(entries, key=lambda e: e[0].encode())))

    return tree(root).hex()


def _value(value: object) -> str:
    text = str(value)
    return f"'{text}'" if not text or " " in text else text


def campaign_command(spec: CampaignSpec, out: str) -> str:
    """The `neatnav campaign` command line that asks for `spec`."""
    parts = [
        "neatnav campaign",
        f"--experiment {spec.experiment}",
        f"--methods {','.join(spec.methods)}",
        f"--runs {spec.runs}",
        f"--first-seed {spec.first_seed}",
    ]
    parts += [
        f"{option} {_value(spec.template[field])}"
        for option, field in CAMPAIGN_OPTIONS
        if field in spec.template and spec.template[field] not in ("", 0, 0.0)
    ]
    return " ".join(parts + [f"--out {out}"])


def evolve_command(run: RunData) -> str:
    """The `neatnav evolve` command line of a run outside a campaign."""
    c = run.config
    parts = [f"neatnav evolve --experiment {c.experiment} --method {c.method} --seed {c.seed}"]
    parts += [
        f"{option} {_value(getattr(c, field))}"
        for option, field in CAMPAIGN_OPTIONS
        if getattr(c, field) not in ("", 0, 0.0)
    ]
    if c.neat_config:
        parts.append(f"--config {_value(c.neat_config)}")
    return " ".join(parts + [f"--out {run.name}"])


def commands(root: Path, runs: list[RunData]) -> tuple[list[str], list[tuple[str, str]]]:
    """The command lines that made the runs, and (campaign.toml path, text) of each campaign."""
    root = Path(root)
    lines, specs = [], []
    campaign_dirs = []
    for path in sorted(root.rglob("campaign.toml")):
        try:
            spec = CampaignSpec.load(path)
        except ValueError as exc:
            lines.append(f"# {exc}")
            continue
        campaign_dirs.append(path.parent)
        out = path.parent.relative_to(root).as_posix() if path.parent != root else str(root)
        lines.append(campaign_command(spec, out))
        specs.append(
            (
                path.relative_to(root).as_posix() if path.parent != root else path.name,
                path.read_text(encoding="utf-8"),
            )
        )
    for run in runs:
        if not any(d == run.path or d in run.path.parents for d in campaign_dirs):
            lines.append(evolve_command(run))
    return lines, specs


def neat_configs(runs: list[RunData]) -> list[tuple[str, str]]:
    """(title, config.toml text) of the first run of each (experiment, method)."""
    seen: dict[tuple[str, str], RunData] = {}
    for run in runs:
        seen.setdefault(run.key, run)
    return [
        (f"{e} / {m}: {run.name}/config.toml", (run.path / "config.toml").read_text(encoding="utf-8"))
        for (e, m), run in sorted(seen.items())
    ]
