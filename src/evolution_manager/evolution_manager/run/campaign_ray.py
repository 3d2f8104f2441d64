"""A campaign's runs as Ray tasks, on a local Ray or across a cluster (`neatnav campaign --backend ray`).

`run_campaign(..., backend="ray")` (run/campaign.py) prepares the campaign as for the process pool
(campaign.toml, one run directory per (method, seed)) and hands the list of runs here. Each run is one Ray
task of 1 CPU that starts, resumes or skips its run exactly as a process-pool job does, writing its run
directory under the campaign directory. On a cluster that directory must be one shared filesystem path,
the same on every node (NFS, CephFS, ...): a task on a node that does not see `campaign.toml` there fails
with that message instead of writing elsewhere. Killing the driver and starting the same command again
resumes every run from its newest checkpoint, as for a local campaign. A task whose worker or node dies is
resubmitted (a warning is logged); it resumes from the run's checkpoint.
"""

from __future__ import annotations

import socket
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from evolution_manager.evaluation import ray_cluster

RunOne = Callable[[str, dict[str, Any]], tuple[str, str]]


def run_task(run_one: RunOne, campaign_dir: str, run_dir: str, config: dict[str, Any]) -> str:
    """Ray task: one run (start, resume, extend or skip) -> its status line ("failed: ..." on an error)."""
    import numba

    if not (Path(campaign_dir) / "campaign.toml").is_file():
        return (
            f"failed: {campaign_dir}/campaign.toml is not visible on node {socket.gethostname()} "
            "(the campaign directory must be a shared filesystem path, the same on every node)"
        )
    numba.set_num_threads(1)  # the task holds 1 CPU; Ray runs as many tasks as the node has CPUs
    try:
        return run_one(run_dir, config)[1]
    except Exception as exc:  # one failed run must not stop the others; reported by the driver
        return f"failed: {ray_cluster.one_line(exc)}"


def run_on_ray(
    work: list[tuple[str, dict[str, Any]]],
    campaign_dir: Path,
    run_one: RunOne,
    *,
    address: str | None = None,
    jobs: int | None = None,
    progress: TextIO | None = None,
) -> dict[str, str]:
    """Every (run directory, config) of `work` as a Ray task; returns run dir -> status.

    `jobs` caps the runs in flight (default: all of them, Ray runs one per CPU); `address` as in
    `ray_cluster.connect` (the CLI connects before anything is written; this is a no-op then).
    """
    progress = progress if progress is not None else sys.stderr
    owned = ray_cluster.connect(address, num_cpus=jobs)
    try:
        ray = ray_cluster.ray_module()
        remote = ray.remote(num_cpus=1, max_retries=0)(run_task)  # retries: submit_tasks', logged
        # Absolute paths: a worker's working directory is not the driver's (and on another node not even
        # the same machine's).
        where = str(Path(campaign_dir).resolve())
        runs = [(str(Path(run_dir).resolve()), config) for run_dir, config in work]
        print(
            f"campaign {campaign_dir}: {len(work)} runs as Ray tasks on {ray_cluster.cluster_cpus()} CPUs",
            file=progress,
            flush=True,
        )
        status: dict[str, str] = {}

        def report(index: int, result: str) -> None:
            status[work[index][0]] = result
            print(f"  [{len(status)}/{len(work)}] {work[index][0]}: {result}", file=progress, flush=True)

        ray_cluster.submit_tasks(
            lambda i: remote.remote(run_one, where, *runs[i]),
            len(work),
            what="campaign run",
            max_in_flight=jobs,
            on_result=report,
        )()
        return {run_dir: status[run_dir] for run_dir, _ in work}
    finally:
        if owned:
            ray_cluster.shutdown()
