"""Campaigns: many seeds of several methods, one run per core, resumable.

Layout: `CAMPAIGN/campaign.toml` (what was asked) and one run directory per (method, seed):
`CAMPAIGN/<method>/seed_<SSS>/` (see run.py). Running the same campaign again skips finished runs,
resumes killed ones from their checkpoints and starts the missing ones, so it is safe to interrupt.
"""

from __future__ import annotations

import io
import multiprocessing
import os
import sys
import tomllib
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, TextIO

import tomli_w

from evolution_manager.run.atomic import atomic_write_text
from evolution_manager.run.config import RunConfig


@dataclass(frozen=True)
class CampaignSpec:
    experiment: str
    methods: tuple[str, ...]
    runs: int
    first_seed: int
    template: dict[str, Any]  # RunConfig fields shared by every run (generations, population, ...)

    def run_configs(self) -> list[tuple[Path, RunConfig]]:
        """(relative run directory, config) per run, methods interleaved so both progress together."""
        out = []
        for index in range(self.runs):
            seed = self.first_seed + index
            for method in self.methods:
                config = RunConfig(experiment=self.experiment, method=method, seed=seed, **self.template)
                out.append((Path(method) / f"seed_{seed:03d}", config.validate("campaign")))
        return out

    def to_toml(self) -> str:
        data = asdict(self)
        data["methods"] = list(self.methods)
        return tomli_w.dumps({"campaign": data})

    @classmethod
    def load(cls, path: Path) -> CampaignSpec:
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))["campaign"]
            return cls(
                experiment=data["experiment"],
                methods=tuple(data["methods"]),
                runs=int(data["runs"]),
                first_seed=int(data["first_seed"]),
                template=dict(data["template"]),
            )
        except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: malformed campaign file ({type(exc).__name__}: {exc})") from None


def run_one(run_dir: str, config_dict: dict[str, Any]) -> tuple[str, str]:
    """Worker: finish one run (start, resume or skip). Returns (run_dir, what happened)."""
    from evolution_manager.run.loop import resume_run, start_run

    path = Path(run_dir)
    quiet = io.StringIO()
    if (path / "DONE").exists():
        return run_dir, "already done"
    if (path / "config.toml").exists():
        resume_run(path, progress=quiet)
        return run_dir, "resumed and finished"
    if path.exists() and any(path.iterdir()):
        # A kill between mkdir and config.toml leaves only the directory: nothing to resume yet.
        raise ValueError(f"{path}: holds files but no config.toml; remove it to restart this run")
    start_run(RunConfig(**config_dict), path, progress=quiet)
    return run_dir, "finished"


def run_campaign(
    spec: CampaignSpec, out_dir: Path, *, jobs: int | None = None, progress: TextIO | None = None
) -> dict[str, str]:
    """Run (or continue) every run of the campaign on a process pool; returns run dir -> status."""
    progress = progress if progress is not None else sys.stderr
    out_dir = Path(out_dir)
    spec_path = out_dir / "campaign.toml"
    if spec_path.exists():
        existing = CampaignSpec.load(spec_path)
        if existing != spec:
            what = f"{existing.experiment}, {', '.join(existing.methods)}, {existing.runs} runs"
            raise ValueError(f"{spec_path}: holds another campaign ({what}); use another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(spec_path, spec.to_toml())
    work = [(str(out_dir / rel), asdict(config)) for rel, config in spec.run_configs()]
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(work)))
    status: dict[str, str] = {}
    print(f"campaign {out_dir}: {len(work)} runs on {jobs} processes", file=progress, flush=True)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending: dict[Future, str] = {pool.submit(run_one, d, c): d for d, c in work}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                run_dir = pending.pop(future)
                try:
                    status[run_dir] = future.result()[1]
                except Exception as exc:  # one failed run must not stop the others; reported below
                    status[run_dir] = f"failed: {exc}"
                line = f"  [{len(status)}/{len(work)}] {run_dir}: {status[run_dir]}"
                print(line, file=progress, flush=True)
    return status


def make_spec(
    experiment: str, methods: list[str], runs: int, first_seed: int, **template: Any
) -> CampaignSpec:
    base = RunConfig(experiment=experiment, method=methods[0], seed=first_seed, generations=1)
    fields = {
        k: v
        for k, v in asdict(replace(base, **template)).items()
        if k not in ("experiment", "method", "seed", "neat")
    }
    fields["backend"] = "inprocess"  # one core per run: the pool already uses every core
    fields["workers"] = 0
    return CampaignSpec(
        experiment=experiment,
        methods=tuple(methods),
        runs=int(runs),
        first_seed=int(first_seed),
        template=fields,
    )
