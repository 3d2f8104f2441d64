"""`neatnav campaign`: many seeds of several methods on every core, resumable (see campaign.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

from neatnav.argtypes import experiment_names, non_negative_int, positive_int
from neatnav.ray_options import add_ray_address, join_ray


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from neatnav.commands.evolve import add_run_options

    parser.add_argument(
        "--experiment",
        choices=experiment_names(),
        help="bearing (maze navigation) or no-bearing (required unless --status)",
    )
    parser.add_argument(
        "--out", type=Path, metavar="DIR", help="campaign directory (running again resumes it; required)"
    )
    parser.add_argument(
        "--status",
        type=Path,
        metavar="DIR",
        help="print where the campaign in DIR stands (runs done, running, stopped, waiting; projected "
        "time left) and exit",
    )
    parser.add_argument(
        "--publish",
        type=Path,
        metavar="DIR",
        help="copy each finished run's small outputs (config, CSVs, run log, genomes; no checkpoints) "
        "to DIR as soon as it finishes, in the campaign's layout, ready to commit",
    )
    parser.add_argument("--methods", default="neat,neat-gru", help="comma-separated methods")
    parser.add_argument("--runs", type=positive_int, default=20, metavar="N", help="seeds per method")
    parser.add_argument(
        "--first-seed",
        type=non_negative_int,
        default=1,
        metavar="N",
        help="seeds are first-seed .. first-seed + runs - 1",
    )
    add_run_options(parser)
    parser.add_argument(
        "--jobs",
        type=positive_int,
        metavar="N",
        help="parallel runs (default: all cores; ray: runs in flight and a local Ray's CPUs)",
    )
    parser.add_argument(
        "--backend",
        choices=("processes", "ray"),
        default="processes",
        help="where the runs go: a process pool on this machine, or Ray tasks (local or a "
        "cluster; the campaign directory must then be a shared path on every node)",
    )
    add_ray_address(parser)


def run(args: argparse.Namespace) -> int:
    from evolution_manager.run.campaign import make_spec, run_campaign
    from evolution_manager.run.config import METHODS
    from evolution_manager.run.progress import available_cores

    if args.status is not None:
        from evolution_manager.run.campaign import campaign_status
        from evolution_manager.run.campaign_state import status_text

        jobs = args.jobs or available_cores()
        print(status_text(args.status, campaign_status(args.status), jobs))
        return 0
    for option in ("experiment", "out"):
        if getattr(args, option) is None:
            raise ValueError(f"--{option}: required (unless --status DIR)")

    from neatnav.commands.evolve import print_overrides, run_settings

    methods = [m.strip() for m in args.methods.split(",")]
    if not all(methods):  # 'neat-gru,' or 'neat,,neat-gru': an empty item is a typo, never ignored
        raise ValueError(f"--methods: empty method name in {args.methods!r} (expected {', '.join(METHODS)})")
    unknown = [m for m in methods if m not in METHODS]
    if not methods or unknown:
        raise ValueError(f"--methods: unknown method(s) {unknown or methods} (expected {', '.join(METHODS)})")
    if args.runs < 1:
        raise ValueError(f"--runs: must be >= 1, got {args.runs}")
    spec = make_spec(args.experiment, methods, args.runs, args.first_seed, **run_settings(args))
    for _, config in spec.run_configs()[: len(methods)]:  # the first seed of each method: checks and notes
        print_overrides(config, "campaign")
    join_ray(args.backend, args.ray_address, args.jobs)  # before anything is written
    status = run_campaign(
        spec,
        args.out,
        jobs=args.jobs,
        backend=args.backend,
        ray_address=args.ray_address,
        publish=args.publish,
    )
    failed = {d: s for d, s in status.items() if s.startswith("failed")}
    print(f"{args.out}: {len(status) - len(failed)} runs complete, {len(failed)} failed")
    return 1 if failed else 0
