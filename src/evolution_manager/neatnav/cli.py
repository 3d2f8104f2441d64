"""The `neatnav` command-line tool: the dispatcher over `neatnav.commands`.

Each subcommand is a thin module (`neatnav.commands.<name>`) that is
imported only when it is run, so that `neatnav --help` or a command that simulates nothing answers fast
(no numba, rclpy or matplotlib import up front). A subcommand module exposes `add_arguments(parser)` and
`run(args) -> int`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys

from neatnav.errors import CliError
from neatnav.parsers import apply_help_format, new_parser

# name -> (module implementing it, one-line help). The module is imported lazily.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "env": ("neatnav.commands.env", "generate, render and measure (A*) environments"),
    "bench": ("neatnav.commands.bench", "speed benchmarks (sim, network, evaluation)"),
    "fidelity": (
        "neatnav.commands.fidelity",
        "compare the simulator with per-tick logs of the original ARGoS system",
    ),
    "ibug": ("neatnav.commands.ibug", "run the I-Bug 2 baseline on a set of environments"),
    "bugs": (
        "neatnav.commands.bugs",
        "the bug-algorithm zoo (WF, Com, Com1, Bug2, Alg1, Alg2, I-Bug 2) and noise",
    ),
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
    parser = new_parser(
        "neatnav", "Evolve indoor-navigation controllers with NEAT / NEAT-GRU and compare them to I-Bug."
    )
    parser.epilog = "`neatnav COMMAND --help` lists the options of a command."
    parser.add_argument(
        "--version", action="version", version=f"%(prog)s {version()}", help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def version() -> str:
    """The installed version of neatnav (the evolution_manager distribution that provides the tool)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("evolution_manager")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    """Run `neatnav ARGV...`; the exit status (2 with a one-line message on a user error)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        code = _main(argv)
        sys.stdout.flush()  # a reader that closed the pipe shows up here, not at interpreter exit
        return code
    except BrokenPipeError:
        return _reader_went_away()
    except SystemExit as exc:  # argparse's --help, --version and usage errors (message already printed)
        return exc.code if isinstance(exc.code, int) else 2


def _main(argv: list[str]) -> int:
    if argv and argv[0] in ("-V", "--version"):
        _top_parser().parse_args(["--version"])  # prints "neatnav X.Y.Z" and exits 0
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
    parser = new_parser(f"neatnav {name}", SUBCOMMANDS[name][1])
    module.add_arguments(parser)
    args = apply_help_format(parser).parse_args(argv[1:])
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print("neatnav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return _reader_went_away()
    except (CliError, ValueError, FileNotFoundError, OSError) as exc:
        # Library errors (malformed maze, genome, config, run dir) carry a message naming the problem.
        print(f"neatnav {name}: error: {exc}", file=sys.stderr)
        return 2


def _reader_went_away() -> int:
    """`neatnav ... | head`: the reader closed the pipe. Stop quietly (no "Broken pipe"), status 0."""
    with contextlib.suppress(OSError, ValueError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the exit-time flush finds no pipe
    return 0


if __name__ == "__main__":
    sys.exit(main())
