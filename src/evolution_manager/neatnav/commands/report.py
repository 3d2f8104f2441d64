"""`neatnav report RUNS --out DIR`: the paper's figures and tables of runs and campaigns (see report.build).

    neatnav report runs/camp --out runs/camp/report --ibug runs/ibug209 \
        --paper-genomes ../shared/genomes/bearing_neat_gru

writes DIR/index.html (one self-contained page) and DIR/summary.md with every figure and table.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from neatnav.argtypes import non_negative_int


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "root", type=Path, metavar="RUNS", help="a run directory, a campaign, or a folder of them"
    )
    parser.add_argument("--out", type=Path, metavar="DIR", help="report directory (default RUNS/report)")
    parser.add_argument(
        "--ibug",
        type=Path,
        metavar="DIR",
        help="a `neatnav ibug --out` directory covering the runs' test mazes "
        "(default: I-Bug 2 is run on them here)",
    )
    parser.add_argument(
        "--paper-genomes",
        type=Path,
        metavar="DIR",
        help="genome files to compare on the test mazes too, labelled as the paper's "
        "(e.g. ../shared/genomes/bearing_neat_gru)",
    )
    parser.add_argument(
        "--test-envs",
        type=Path,
        metavar="DIR",
        help="the runs' test environments, when they moved (default: the runs' own)",
    )
    parser.add_argument(
        "--bugs",
        type=Path,
        metavar="DIR",
        help="a `neatnav bugs --out` directory on the same test mazes: adds the bug-algorithm zoo beside the "
        "compared controllers (table bug_zoo.csv and a scatter plot)",
    )
    parser.add_argument(
        "--render-envs",
        type=non_negative_int,
        default=6,
        metavar="N",
        help="test mazes in each controller's trajectory grid (0: none)",
    )


def run(args: argparse.Namespace) -> int:
    from evolution_manager.report.build import build_report

    out = args.out or args.root / "report"
    command = " ".join(
        ["neatnav report", shlex.quote(str(args.root)), "--out", shlex.quote(str(out))]
        + [
            f"{flag} {shlex.quote(str(value))}"
            for flag, value in (
                ("--ibug", args.ibug),
                ("--paper-genomes", args.paper_genomes),
                ("--test-envs", args.test_envs),
                ("--render-envs", args.render_envs),
                ("--bugs", args.bugs),
            )
            if value is not None
        ]
    )
    started = time.perf_counter()

    def progress(step: str) -> None:  # one line per step, on a terminal as in a log
        print(f"[report {time.perf_counter() - started:.0f} s] {step}", file=sys.stderr, flush=True)

    written = build_report(
        args.root,
        out,
        progress=progress,
        ibug_dir=args.ibug,
        test_envs=args.test_envs,
        render_envs=args.render_envs,
        paper_genomes=args.paper_genomes,
        command=command,
        bugs_dir=args.bugs,
    )
    print(f"{out / 'index.html'} ({len(written)} files in {out})")
    return 0
