"""`--ray-address` of `neatnav evolve` and `neatnav campaign`, and joining Ray before anything is written.

With `--backend ray` the command connects first (a local Ray, or the cluster at --ray-address), so that an
unreachable address or a Ray version mismatch is a one-line error and no run or campaign directory is
created. Ray is imported only then.
"""

from __future__ import annotations

import argparse

from neatnav.errors import CliError


def add_ray_address(parser: argparse.ArgumentParser) -> None:
    """The `--ray-address HOST:PORT` option (read back by `join_ray`)."""
    parser.add_argument(
        "--ray-address",
        metavar="HOST:PORT",
        help="with --backend ray: join the Ray cluster whose head is at HOST:PORT (what `ray start --head` "
        "prints; run neatnav on a node of that cluster); default: $RAY_ADDRESS, else a local Ray on this "
        "machine (loopback only)",
    )


def join_ray(backend: str | None, address: str | None, local_cpus: int | None) -> None:
    """Connect to Ray when the command uses it; `local_cpus` sizes a local Ray (None: all cores)."""
    if address and backend != "ray":
        raise CliError("--ray-address: only with --backend ray")
    if backend == "ray":
        from evolution_manager.evaluation.ray_cluster import connect

        connect(address, num_cpus=local_cpus)
