"""`neatnav evolve`: run (or resume) one evolutionary run (see evolution_manager.run.loop for the outputs)."""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path
from typing import Any

EXPERIMENTS = ("bearing", "no-bearing")
METHODS = ("neat", "neat-gru")
BACKENDS = ("inprocess", "processes", "ros")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--experiment", choices=EXPERIMENTS, help="bearing (maze navigation) or no-bearing")
    parser.add_argument("--method", choices=METHODS, help="NEAT or NEAT-GRU")
    parser.add_argument("--seed", type=int, help="run seed (everything is deterministic given it)")
    parser.add_argument("--generations", type=int, help="default 1000 (bearing) / 5000 (no-bearing)")
    parser.add_argument("--population", type=int, default=150, help="population size (default 150)")
    parser.add_argument(
        "--config",
        default="",
        help="NEAT parameters: preset name, TOML or .ne file "
        "(default ap_35 / ap_39 / ap_4_nb / ap_5_nb by experiment and method)",
    )
    parser.add_argument("--backend", choices=BACKENDS, help="evaluation backend (default inprocess)")
    parser.add_argument("--workers", type=int, help="worker processes / nodes (default: all cores)")
    parser.add_argument(
        "--aggregation",
        choices=("mean", "median"),
        default="mean",
        help="trial aggregation: mean (the paper's runs) or median (HEAD)",
    )
    parser.add_argument("--trials", type=int, default=0, help="trials per generation (default 10 / 5)")
    parser.add_argument("--time-limit", type=float, default=0.0, help="episode limit in s (default 300 / 80)")
    parser.add_argument("--checkpoint-every", type=int, default=10, help="checkpoint period (generations)")
    parser.add_argument("--test-every", type=int, default=25, help="test-set evaluation period (bearing)")
    parser.add_argument(
        "--test-envs",
        default="",
        help="test environments directory "
        "(default ../shared/datasets/kim209/envs; 'none' disables test evaluations)",
    )
    parser.add_argument("--test-limit", type=int, default=0, help="use only the first N test environments")
    parser.add_argument("--out", type=Path, help="new run directory")
    parser.add_argument("--resume", type=Path, metavar="DIR", help="continue the killed run in DIR")
    parser.add_argument("--quiet", action="store_true", help="no per-generation progress on stderr")


def run(args: argparse.Namespace) -> int:
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import resume_run, start_run

    progress = io.StringIO() if args.quiet else sys.stderr
    if args.resume is not None:
        if args.out is not None:
            raise ValueError("--resume DIR and --out DIR are exclusive")
        out = resume_run(args.resume, progress=progress, backend=args.backend, workers=args.workers)
        print(out)
        return 0
    missing = [name for name in ("experiment", "method", "seed", "out") if getattr(args, name) is None]
    if missing:
        raise ValueError(f"missing option(s): {', '.join('--' + m for m in missing)} (or use --resume DIR)")
    neat_config = args.config
    if neat_config and Path(neat_config).exists():
        neat_config = str(Path(neat_config).resolve())
    config = RunConfig(
        experiment=args.experiment,
        method=args.method,
        seed=args.seed,
        neat_config=neat_config,
        backend=args.backend or "inprocess",
        workers=args.workers or 0,
        **run_settings(args),
    )
    print(start_run(config, args.out, progress=progress))
    return 0


def run_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The RunConfig fields that `evolve` and `campaign` read from the same options."""
    from evolution_manager.run.config import DEFAULT_GENERATIONS

    test_envs = args.test_envs
    if test_envs and test_envs.lower() != "none":
        test_envs = str(Path(test_envs).resolve())  # the run may be resumed from another directory
    return dict(
        generations=args.generations or DEFAULT_GENERATIONS[args.experiment],
        population=args.population,
        aggregation=args.aggregation,
        trials=args.trials,
        time_limit_s=args.time_limit,
        checkpoint_every=args.checkpoint_every,
        test_every=args.test_every,
        test_envs=test_envs,
        test_limit=args.test_limit,
    )
