"""The `neatnav` command-line tool: the dispatcher over `neatnav.commands`.

Each subcommand is a thin module (`neatnav.commands.<name>`; `env` is still footbot_sim.cli_env) that is
imported only when it is run, so that `neatnav --help` or a command that simulates nothing answers fast
(no numba, rclpy or matplotlib import up front). A subcommand module exposes `add_arguments(parser)` and
`run(args) -> int`.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from neatnav.errors import CliError

# name -> (module implementing it, one-line help). The module is imported lazily.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "env": ("footbot_sim.cli_env", "generate, render and measure (A*) environments"),
    "bench": ("neatnav.commands.bench", "speed benchmarks (sim, network, evaluation)"),
    "fidelity": (
        "neatnav.commands.fidelity",
        "compare the simulator with per-tick logs of the original ARGoS system",
    ),
    "ibug": ("neatnav.commands.ibug", "run the I-Bug 2 baseline on a set of environments"),
    "genome": ("neatnav.commands.genome", "show, convert and render genomes"),
    "evaluate": ("neatnav.commands.evaluate", "evaluate genomes on environments"),
    "evolve": ("neatnav.commands.evolve", "run (or resume) one evolutionary run"),
    "campaign": ("neatnav.commands.campaign", "run many seeds of several methods"),
    "report": ("neatnav.commands.report", "draw the paper's figures and tables from runs"),
    "launch": ("neatnav.commands.launch", "start simulator + controller ROS 2 nodes for one episode"),
    "replay": ("neatnav.commands.replay", "render or republish an MCAP episode bag"),
    "demo": ("neatnav.commands.demo", "the main job on an embedded default (used by `make demo`)"),
}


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
