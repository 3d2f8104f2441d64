"""`neatnav bench TARGET ...`: speed benchmarks, each target a module of neatnav.bench.

Targets are imported only when run, so `neatnav bench sim` never imports rclpy and `neatnav bench ros`
never compiles numba kernels. A target module exposes `add_arguments(parser)` and `run(args) -> int`,
like a `neatnav` subcommand; its arguments follow the target name.
"""

from __future__ import annotations

import argparse
import importlib

from neatnav.errors import CliError
from neatnav.parsers import new_parser

# target -> (module implementing it, one-line help)
TARGETS: dict[str, tuple[str, str]] = {
    "sim": ("neatnav.bench.sim", "batched engine robot-steps/s against a plain pymunk loop"),
    "network": ("neatnav.bench.network", "batched network activations/s"),
    "evolve": ("neatnav.bench.evolve", "evaluation throughput of one generation"),
    "ros": ("neatnav.bench.ros", "ROS 2 simulator/controller round trips"),
    "ray": ("neatnav.bench.ray", "the Ray backend beside processes, its overheads, a simulated scale-out"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    targets = ", ".join(f"{name} ({help_text})" for name, (_, help_text) in TARGETS.items())
    parser.add_argument("target", choices=sorted(TARGETS), metavar="WHAT", help=f"what to measure: {targets}")
    parser.add_argument(
        "target_args", nargs=argparse.REMAINDER, metavar="...", help="its options (`neatnav bench WHAT -h`)"
    )


def run(args: argparse.Namespace) -> int:
    module_name, help_text = TARGETS[args.target]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        raise CliError(
            f"bench target {args.target!r} is not available yet (module {module_name} missing)"
        ) from exc
    parser = new_parser(f"neatnav bench {args.target}", help_text)
    module.add_arguments(parser)
    return int(module.run(parser.parse_args(args.target_args)) or 0)
