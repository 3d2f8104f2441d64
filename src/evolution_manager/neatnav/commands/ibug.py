"""`neatnav ibug`: the paper's I-Bug 2 experiment on a set of environments.

    neatnav ibug --envs ../shared/datasets/kim209/envs --out runs/ibug209
    neatnav ibug --generate 209 --seed 1 --out runs/ibug_gen

Writes the shared experiment files (footbot_sim.experiment_io): summary.json, per_env.csv, trajectories/,
grid.png. Heavy modules (numba kernels, matplotlib) are imported only in run(), so --help answers fast.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from footbot_sim.constants import TICKS_PER_S

from neatnav.argtypes import existing_file, non_negative_int, positive_float, positive_int, time_limit_s
from neatnav.parsers import add_envs_limit, add_out, check_out


def walls_choice(text: str) -> str | int:
    """--walls: 'ibug-build', 'file' or a wall square side in pixels (>= 1)."""
    if text in ("ibug-build", "file"):
        return text
    try:
        return positive_int(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"expected 'ibug-build', 'file' or a wall square side in pixels (an integer >= 1), got {text!r}"
        ) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    source = parser.add_argument_group("environments (one of them is required)").add_mutually_exclusive_group(
        required=True
    )
    source.add_argument(
        "--envs",
        nargs="+",
        metavar="DIR_OR_FILE",
        help="environment files (PNG or neatnav JSON) or directories of them",
    )
    source.add_argument(
        "--generate", type=positive_int, metavar="N", help="run on N environments from our generator"
    )
    add_envs_limit(parser)
    add_out(parser, help_text="output directory")
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="first generator seed (environment i uses seed + i)",
    )
    parser.add_argument(
        "--time-limit-s", type=time_limit_s, default=300.0, metavar="S", help="episode limit in seconds"
    )
    parser.add_argument(
        "--success-radius-m", type=positive_float, default=1.0, metavar="M", help="goal radius in metres"
    )
    parser.add_argument(
        "--astar-file",
        type=existing_file,
        metavar="FILE",
        help="per-environment A* lengths in m, one per line in environment order "
        "(default: computed with the original C++ A*)",
    )
    parser.add_argument(
        "--walls",
        type=walls_choice,
        default="ibug-build",
        metavar="WALLS",
        help="the wall squares: 'ibug-build' (0.4 m wherever a maze has the 0.2 m squares of the kim "
        "maps: the build of the paper's I-Bug runs, calibrated on their 0.58-0.60 m wall-following "
        "standoff), 'file' (each file's own) or a side in pixels for every maze",
    )
    parser.add_argument("--no-trajectories", action="store_true", help="skip trajectories/*.csv")
    parser.add_argument("--no-render", action="store_true", help="skip grid.png")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def environments(args: argparse.Namespace) -> tuple[list[Any], list[float] | None]:
    """The environments (--envs | --generate, --seed; the first --envs-limit of them) and their A* lengths
    (--astar-file, else None), once --out is known to be writable (`check_out`: refused when it holds
    files, unless --overwrite); `neatnav bugs` reads its options through here too."""
    from footbot_sim.envset import load_environment_set, read_astar_file

    check_out(args.out, args.overwrite)
    envs = load_environment_set(args.envs, args.generate, args.seed)
    if args.envs_limit:
        envs = envs[: args.envs_limit]
    return envs, read_astar_file(args.astar_file, len(envs)) if args.astar_file else None


def run(args: argparse.Namespace) -> int:
    from ibug_controller.runner import run_ibug

    started = time.perf_counter()
    envs, astar = environments(args)
    summary = run_ibug(
        envs,
        args.out,
        success_radius_m=args.success_radius_m,
        time_limit_ticks=int(round(args.time_limit_s * TICKS_PER_S)),
        progress=not args.quiet,
        write_trajectories=not args.no_trajectories,
        astar_lengths_m=astar,
        render=not args.no_render,
        walls=args.walls,
    )
    wall = time.perf_counter() - started
    print(
        f"I-Bug 2 on {summary['n']} environments: success {summary['n_success']}/{summary['n']} "
        f"= {100 * summary['success_rate']:.1f} %, trajectory/A* mean {summary['traj_astar_mean']:.4f}, "
        f"median {summary['traj_astar_median']:.4f}, collided {summary['n_collided']}"
    )
    print(f"results in {args.out}; wall time {wall:.1f} s (simulation {summary['wall_s']:.1f} s)")
    sys.stdout.flush()
    return 0
