"""`neatnav report DIR`: figures and tables of a run or campaign (see report.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("root", type=Path, help="a run directory or a campaign directory")
    parser.add_argument("--out", type=Path, help="report directory (default ROOT/report)")
    parser.add_argument("--ibug", type=Path, help="a `neatnav ibug --out` directory (default: paper values)")
    parser.add_argument("--test-envs", type=Path, help="test environments for the trajectory renders")
    parser.add_argument("--render-envs", type=int, default=4, help="test environments rendered per method")


def run(args: argparse.Namespace) -> int:
    from evolution_manager.report.build import build_report

    out = args.out or args.root / "report"
    for path in build_report(
        args.root, out, ibug_dir=args.ibug, test_envs=args.test_envs, render_envs=args.render_envs
    ):
        print(path)
    return 0
