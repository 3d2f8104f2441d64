"""`neatnav demo --out DIR`: the main job in a few minutes on 2 cores (see neatnav.demo)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", type=Path, default=Path("demo_out"), help="output directory (default demo_out)"
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--generations", type=int, default=50)
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--trials", type=int, default=8, help="training environments per generation")
    parser.add_argument("--time-limit", type=float, default=300.0, help="training episode limit (s)")
    parser.add_argument("--test-envs", type=Path, help="test environments (default kim209 from ../shared)")
    parser.add_argument("--n-test", type=int, default=48, help="test environments used")
    parser.add_argument("--backend", choices=("inprocess", "processes"), default="processes")


def run(args: argparse.Namespace) -> int:
    from neatnav.demo import DemoSettings, run_demo

    settings = DemoSettings(
        seed=args.seed,
        generations=args.generations,
        population=args.population,
        trials=args.trials,
        time_limit_s=args.time_limit,
        test_envs=args.test_envs,
        n_test=args.n_test,
        backend=args.backend,
    )
    run_demo(args.out, settings)
    return 0
