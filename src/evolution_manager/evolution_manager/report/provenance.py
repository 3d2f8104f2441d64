"""What produced a report: the neatnav version, the command lines of the campaigns and runs, their config."""

from __future__ import annotations

import subprocess
from pathlib import Path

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
    """'neatnav 0.1.0 (git abc1234, uncommitted changes)' as far as it can be told."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as package_version

    try:
        text = f"neatnav {package_version('evolution_manager')}"
    except PackageNotFoundError:
        text = "neatnav (version unknown: not installed)"
    repo = Path(__file__).resolve().parents[4]
    try:
        commit = subprocess.run(
            ["git", "-C", str(repo), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return text
    return f"{text} (git {commit}{', uncommitted changes' if dirty else ''})"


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
