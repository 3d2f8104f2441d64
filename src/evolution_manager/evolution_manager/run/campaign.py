"""Campaigns: many seeds of several methods, one run per core, resumable.

Layout: `CAMPAIGN/campaign.toml` (what was asked) and one run directory per (method, seed):
`CAMPAIGN/<method>/seed_<SSS>/` (see run.py). Running the same campaign again skips finished runs,
resumes killed ones from their checkpoints and starts the missing ones, so it is safe to interrupt.
Asking it again with more runs or more generations extends it (run.extend). Jobs × numba threads stay
within the cores, and a progress line (run.progress) says what runs, how far, and the ETA.
"""

from __future__ import annotations

import io
import math
import multiprocessing
import os
import shutil
import sys
import time
import tomllib
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, TextIO

import tomli_w

from evolution_manager.evaluation.lifeline import die_with_parent
from evolution_manager.run.atomic import atomic_write_text
from evolution_manager.run.campaign_state import RunState, publish_run, run_state, same_rows
from evolution_manager.run.config import OMITTED_WHEN_DEFAULT, RunConfig
from evolution_manager.run.extend import extended_spec
from evolution_manager.run.progress import CampaignProgress, available_cores, thread_budget


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign asked for (`campaign.toml`): `runs` seeds from `first_seed` of each method.

    Every run gets `template`'s RunConfig fields, so the runs differ only in method and seed.
    """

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
                config = RunConfig.from_fields(
                    experiment=self.experiment, method=method, seed=seed, **self.template
                )
                out.append((Path(method) / f"seed_{seed:03d}", config.validate("campaign")))
        return out

    def to_toml(self) -> str:
        """The text of `campaign.toml`: the spec as a `[campaign]` table."""
        data = asdict(self)
        data["methods"] = list(self.methods)
        return tomli_w.dumps({"campaign": data})

    @classmethod
    def load(cls, path: Path) -> CampaignSpec:
        """Read `campaign.toml`; ValueError naming the file when it is malformed."""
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


def _init_worker(threads: int, parent_pid: int | None = None) -> None:
    """Pool initializer: this job's numba thread budget (set before numba is imported here), and death
    with the campaign process (no orphan keeps writing its run directory)."""
    if parent_pid is not None:
        die_with_parent(parent_pid)
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    if "numba" in sys.modules:
        import numba

        # NUMBA_NUM_THREADS is set in numba.config through globals() at import: the stubs don't list it.
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def run_one(run_dir: str, config_dict: dict[str, Any]) -> tuple[str, str]:
    """Worker: finish one run (start, resume, extend or skip). Returns (run_dir, what happened)."""
    from evolution_manager.run.loop import resume_run, start_run

    path = Path(run_dir)
    quiet = io.StringIO()
    target = config_dict.get("generations")
    if (path / "config.toml").exists():
        planned = RunConfig.load(path / "config.toml").generations or 0
        longer = target is not None and target > planned
        if (path / "DONE").exists() and not longer:
            return run_dir, "already done"
        resume_run(path, progress=quiet, generations=target if longer else None)
        return run_dir, f"extended to {target} generations" if longer else "resumed and finished"
    if path.exists() and any(path.iterdir()):
        # A kill between mkdir and config.toml leaves only the directory: nothing to resume yet.
        raise ValueError(f"{path}: holds files but no config.toml; remove it to restart this run")
    start_run(RunConfig.from_fields(**config_dict), path, progress=quiet)
    return run_dir, "finished"


def run_campaign(
    spec: CampaignSpec,
    out_dir: Path,
    *,
    jobs: int | None = None,
    progress: TextIO | None = None,
    progress_every_s: float = 30.0,
    backend: str = "processes",
    ray_address: str | None = None,
    publish: Path | None = None,
) -> dict[str, str]:
    """Run (or continue) every run of the campaign on a process pool (or Ray); returns run dir -> status.

    `publish`: each finished run's small outputs are copied there as soon as it finishes (and those of
    runs finished earlier at the start), in the campaign's layout (run.campaign_state.publish_finished).
    """
    progress = progress if progress is not None else sys.stderr
    out_dir = Path(out_dir)
    spec_path = out_dir / "campaign.toml"
    if spec_path.exists():
        existing = CampaignSpec.load(spec_path)
        if existing != spec:
            spec, change = extended_spec(existing, spec, spec_path)
            print(f"campaign {out_dir}: extending ({change})", file=progress, flush=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(spec_path, spec.to_toml())
    work = [(str(out_dir / rel), asdict(config)) for rel, config in spec.run_configs()]
    publish_now = _publisher(out_dir, publish, progress)
    publish_now()  # runs finished by an earlier call
    if backend == "ray":  # the runs as Ray tasks, locally or across a cluster (run/campaign_ray.py)
        from evolution_manager.run.campaign_ray import run_on_ray

        on_ray = run_on_ray(work, out_dir, run_one, address=ray_address, jobs=jobs, progress=progress)
        publish_now()
        return on_ray
    jobs = max(1, min(jobs or available_cores(), len(work)))
    threads, note = thread_budget(jobs)
    if note:
        print(f"campaign {out_dir}: {note}", file=progress, flush=True)
    status: dict[str, str] = {}
    print(
        f"campaign {out_dir}: {len(work)} runs on {jobs} processes x {threads} numba thread(s)",
        file=progress,
        flush=True,
    )
    tracker = CampaignProgress({d: planned_generations(d, c) for d, c in work}, out_dir)
    last_line = -math.inf
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        jobs, mp_context=context, initializer=_init_worker, initargs=(threads, os.getpid())
    ) as pool:
        pending: dict[Future, str] = {pool.submit(run_one, d, c): d for d, c in work}
        while pending:
            done, _ = wait(pending, timeout=progress_every_s, return_when=FIRST_COMPLETED)
            for future in done:
                run_dir = pending.pop(future)
                try:
                    status[run_dir] = future.result()[1]
                except Exception as exc:  # one failed run must not stop the others; reported below
                    status[run_dir] = f"failed: {exc}"
                line = f"  [{len(status)}/{len(work)}] {run_dir}: {status[run_dir]}"
                print(line, file=progress, flush=True)
                publish_now()
            if done or time.monotonic() - last_line >= progress_every_s:
                # the pool marks one queued call beyond its processes as running too: keep the first `jobs`
                running = [d for f, d in pending.items() if f.running()][:jobs]
                print(tracker.line(running, set(status)), file=progress, flush=True)
                last_line = time.monotonic()
    return status


def _publisher(out_dir: Path, publish: Path | None, progress: TextIO) -> Callable[[], None]:
    """A call that publishes the campaign's finished runs under `publish` (nothing when None)."""

    def publish_now() -> None:
        if publish is None:
            return
        for dest in publish_finished(out_dir, publish):
            print(f"campaign {out_dir}: published {dest}", file=progress, flush=True)

    return publish_now


def planned_generations(run_dir: str, config_dict: dict[str, Any]) -> int:
    """Generations the run will have: the campaign's count, else the run's own or its NEAT config's."""
    if config_dict.get("generations"):
        return int(config_dict["generations"])
    path = Path(run_dir) / "config.toml"
    if path.exists():
        return int(RunConfig.load(path).generations or 0)
    from evolution_manager.run.settings import resolve_settings

    return int(resolve_settings(RunConfig.from_fields(**config_dict)).run["generations"])


def make_spec(
    experiment: str, methods: list[str], runs: int, first_seed: int, **template: Any
) -> CampaignSpec:
    """The spec of a new campaign: RunConfig defaults overridden by `template`, in-process runs.

    ValueError when a method is listed twice (its runs would share directories).
    """
    repeated = sorted({m for m in methods if methods.count(m) > 1})
    if repeated:  # two runs of one method would share (and corrupt) the same run directories
        raise ValueError(f"campaign: method(s) {', '.join(repeated)} listed more than once")
    base = RunConfig(experiment=experiment, method=methods[0], seed=first_seed)
    fields = {
        k: v
        for k, v in replace(base, **template).file_fields().items()
        if k not in ("experiment", "method", "seed", "neat", "sources")
        and v is not None  # TOML has no null
        and not (k in OMITTED_WHEN_DEFAULT and v == OMITTED_WHEN_DEFAULT[k])  # campaign.toml as before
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


def campaign_status(out_dir: Path) -> list[RunState]:
    """Every run of the campaign in OUT_DIR (its `campaign.toml`), in the spec's order
    (run.campaign_state). ValueError naming the directory when it holds no campaign."""
    out_dir = Path(out_dir)
    spec_path = out_dir / "campaign.toml"
    if not spec_path.is_file():
        raise ValueError(f"{out_dir}: not a campaign directory (no campaign.toml)")
    states = []
    for relative, config in CampaignSpec.load(spec_path).run_configs():
        run_dir = out_dir / relative
        states.append(run_state(run_dir, planned_generations(str(run_dir), asdict(config))))
    return states


def publish_finished(out_dir: Path, publish_dir: Path) -> list[Path]:
    """Publish every finished run of the campaign in OUT_DIR under PUBLISH_DIR (same relative layout,
    plus `campaign.toml`); returns the runs newly published or updated."""
    out_dir, publish_dir = Path(out_dir), Path(publish_dir)
    published = []
    for state in campaign_status(out_dir):
        if state.state != "done":
            continue
        dest = publish_dir / state.run_dir.relative_to(out_dir)
        if (dest / "DONE").is_file() and same_rows(state.run_dir, dest):
            continue
        if publish_run(state.run_dir, dest):
            published.append(dest)
    publish_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy2(out_dir / "campaign.toml", publish_dir / "campaign.toml")
    return published
