"""`neatnav campaign`: many seeds of several methods on every core, resumable (see campaign.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", choices=("bearing", "no-bearing"), required=True)
    parser.add_argument("--methods", default="neat,neat-gru", help="comma-separated (default neat,neat-gru)")
    parser.add_argument("--runs", type=int, default=20, help="seeds per method (default 20)")
    parser.add_argument("--first-seed", type=int, default=1, help="seeds are first-seed .. first-seed+runs-1")
    parser.add_argument("--generations", type=int, help="default 1000 (bearing) / 5000 (no-bearing)")
    parser.add_argument("--population", type=int, default=150)
    parser.add_argument("--aggregation", choices=("mean", "median"), default="mean")
    parser.add_argument("--trials", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=0.0, help="episode limit in s (default 300 / 80)")
    parser.add_argument("--checkpoint-every", type=int, default=10)
    parser.add_argument("--test-every", type=int, default=25)
    parser.add_argument("--test-envs", default="")
    parser.add_argument("--test-limit", type=int, default=0)
    parser.add_argument("--jobs", type=int, help="parallel runs (default: all cores)")
    parser.add_argument("--out", type=Path, required=True)


def run(args: argparse.Namespace) -> int:
    from evolution_manager.run.campaign import make_spec, run_campaign
    from evolution_manager.run.config import METHODS

    from neatnav.commands.evolve import run_settings

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHODS]
    if not methods or unknown:
        raise ValueError(f"--methods: unknown method(s) {unknown or methods} (expected {', '.join(METHODS)})")
    if args.runs < 1:
        raise ValueError(f"--runs: must be >= 1, got {args.runs}")
    spec = make_spec(args.experiment, methods, args.runs, args.first_seed, **run_settings(args))
    status = run_campaign(spec, args.out, jobs=args.jobs)
    failed = {d: s for d, s in status.items() if s.startswith("failed")}
    print(f"{args.out}: {len(status) - len(failed)} runs complete, {len(failed)} failed")
    return 1 if failed else 0
