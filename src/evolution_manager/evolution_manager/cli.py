"""The `neatnav` command-line tool.

Each subcommand lives in the package that owns it and is imported only when it is run, so that
`neatnav --help` or a command that simulates nothing answers fast (no numba, rclpy or matplotlib
import up front). A subcommand module exposes `add_arguments(parser)` and `run(args) -> int`.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# name -> (module implementing it, one-line help). The module is imported lazily.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "env": ("footbot_sim.cli_env", "generate, render and measure (A*) environments"),
    "bench": ("evolution_manager.cli_bench", "speed benchmarks (sim, network, evaluation)"),
    "ibug": ("ibug_controller.cli", "run the I-Bug 2 baseline on a set of environments"),
    "genome": ("neatgru_controller.cli_genome", "show, convert and render genomes"),
    "evaluate": ("neatgru_controller.cli_evaluate", "evaluate genomes on environments"),
    "evolve": ("evolution_manager.cli_evolve", "run (or resume) one evolutionary run"),
    "campaign": ("evolution_manager.cli_campaign", "run many seeds of several methods"),
    "report": ("evolution_manager.cli_report", "draw the paper's figures and tables from runs"),
    "launch": ("evolution_manager.cli_launch", "start simulator + controller ROS 2 nodes for one episode"),
    "replay": ("evolution_manager.cli_replay", "render or republish an MCAP episode bag"),
    "demo": ("evolution_manager.cli_demo", "the main job on an embedded default (used by `make demo`)"),
}


class CliError(Exception):
    """A user-facing error: printed as one line, exit status 2, no traceback."""


def _top_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="neatnav",
        description="Evolve indoor-navigation controllers with NEAT / NEAT-GRU and compare them to I-Bug.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in SUBCOMMANDS:
        parser = _top_parser()
        if argv and argv[0] not in ("-h", "--help"):
            parser.print_usage(sys.stderr)
            print(f"neatnav: error: unknown command {argv[0]!r}", file=sys.stderr)
            return 2
        parser.print_help()
        return 0
    name = argv[0]
    module = importlib.import_module(SUBCOMMANDS[name][0])
    parser = argparse.ArgumentParser(prog=f"neatnav {name}", description=SUBCOMMANDS[name][1])
    module.add_arguments(parser)
    args = parser.parse_args(argv[1:])
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print("neatnav: interrupted", file=sys.stderr)
        return 130
    except (CliError, ValueError, FileNotFoundError, OSError) as exc:
        # Library errors (malformed maze, genome, config, run dir) carry a message naming the problem.
        print(f"neatnav {name}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
