"""`neatnav env`: generate, render and measure (A*) environments.

    neatnav env generate --seed S [--size 14] [--count K] --out F.json   (K > 1: --out is a directory)
    neatnav env render F --out F.png [--trajectory T.csv ...] [--astar]
    neatnav env astar F [F ...]          one JSON object per line: file, astar_m, astar_original_m

F is our JSON format or an original 140x140 PNG. Heavy modules (numba, matplotlib) load only in the
command that needs them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from neatnav.parsers import add_out, check_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="env_command", metavar="ACTION", required=True)

    generate = sub.add_parser("generate", help="generate environment(s) with the original generator")
    generate.add_argument("--seed", type=int, required=True, help="RNG seed (first seed with --count)")
    generate.add_argument(
        "--size", type=float, default=14.0, help="side in metres, a multiple of 2, at most 60 (14)"
    )
    generate.add_argument("--count", type=int, default=1, help="number of environments, seeds S..S+K-1")
    add_out(
        generate,
        help_text="output .json (or original-format .png); a directory if K > 1",
        directory=False,
        metavar="PATH",
    )

    render = sub.add_parser("render", help="draw an environment (and trajectories) to a PNG")
    render.add_argument("file", type=Path, help="environment: our .json or an original .png")
    add_out(render, help_text="output PNG", directory=False, metavar="PNG")
    render.add_argument("--trajectory", type=Path, action="append", default=[], help="tick,x_m,y_m CSV")
    render.add_argument("--astar", action="store_true", help="also draw the original A* path")
    render.add_argument("--radius", type=float, default=1.0, help="success radius to draw (m)")

    astar = sub.add_parser("astar", help="A* lengths (optimal and original C++) of environments")
    astar.add_argument("files", type=Path, nargs="+", help="environments: .json or original .png")


def _generate(args: argparse.Namespace) -> int:
    from footbot_sim.environment import save_environment
    from footbot_sim.generator import MAX_SIZE_M, generate_environment

    if not 0 < args.size <= MAX_SIZE_M:
        raise ValueError(f"--size must lie in (0, {MAX_SIZE_M:g}] m, got {args.size:g}")
    if args.count < 1:
        raise ValueError(f"--count must be >= 1, got {args.count}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    check_out(args.out, args.overwrite, directory=args.count > 1)
    if args.count == 1:
        targets = [(args.seed, args.out)]
    else:
        args.out.mkdir(parents=True, exist_ok=True)
        seeds = range(args.seed, args.seed + args.count)
        targets = [(s, args.out / f"gen_{args.size:g}m_s{s}.json") for s in seeds]
    for seed, path in targets:
        # Progress on stderr: stdout stays the list of written files.
        print(f"generating seed {seed} ({args.size:g} m)", file=sys.stderr, flush=True)

        def progress(attempts: int, seed: int = seed) -> None:
            print(f"  seed {seed}: {attempts} walk attempts so far", file=sys.stderr, flush=True)

        env = generate_environment(seed, size_m=args.size, progress=progress)
        save_environment(env, path)
        print(path)
    return 0


def _render(args: argparse.Namespace) -> int:
    from footbot_sim.environment import load_environment
    from footbot_sim.render import save_environment_png
    from footbot_sim.trajectory import read_trajectory_csv

    check_out(args.out, args.overwrite, directory=False)
    env = load_environment(args.file)
    trajectories = [read_trajectory_csv(p) for p in args.trajectory]
    path = None
    if args.astar:
        from footbot_sim.astar import astar_path_px

        path = astar_path_px(env)
    save_environment_png(
        env, args.out, trajectories, title=env.name, astar_path=path, success_radius_m=args.radius
    )
    print(args.out)
    return 0


def _astar(args: argparse.Namespace) -> int:
    from footbot_sim.astar import astar_lengths
    from footbot_sim.environment import load_environment

    for path in args.files:
        lengths = astar_lengths(load_environment(path))
        print(json.dumps({"file": str(path), **lengths}))
        sys.stdout.flush()
    return 0


def run(args: argparse.Namespace) -> int:
    actions = {"generate": _generate, "render": _render, "astar": _astar}
    return actions[args.env_command](args)
