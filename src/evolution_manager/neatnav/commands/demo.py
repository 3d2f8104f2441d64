"""`neatnav demo --out DIR`: the main job in a few minutes on 2 cores (see neatnav.demo)."""

from __future__ import annotations

import argparse
from pathlib import Path

from neatnav.argtypes import non_negative_int, positive_int
from neatnav.parsers import add_renamed, add_time_limit_s


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("demo_out"),
        metavar="DIR",
        help="output directory; an earlier demo output there is replaced, any other non-empty one refused",
    )
    parser.add_argument("--seed", type=non_negative_int, default=1, metavar="N", help="run seed")
    parser.add_argument("--generations", type=positive_int, default=50, metavar="N", help="generations")
    parser.add_argument(
        "--population", type=positive_int, default=100, metavar="N", help="genomes per generation"
    )
    parser.add_argument(
        "--trials", type=positive_int, default=8, metavar="N", help="training environments per generation"
    )
    add_time_limit_s(parser, help_text="training episode limit in seconds")
    parser.add_argument(
        "--test-envs",
        type=Path,
        metavar="DIR",
        help="test environments (default: kim209 from ../shared, else generated mazes)",
    )
    add_renamed(
        parser,
        "--test-limit",
        "--n-test",
        dest="n_test",
        type=positive_int,
        default=48,
        metavar="N",
        help="use only the first N test environments",
    )
    parser.add_argument(
        "--backend", choices=("inprocess", "processes"), default="processes", help="evaluation backend"
    )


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
