"""`neatnav bugs`: the bug-algorithm zoo of McGuire et al.'s study beside I-Bug 2, with its noise sweeps.

    neatnav bugs --envs ../shared/datasets/kim209/envs --out runs/bugs209
    neatnav bugs --algorithms com,bug2,wf --envs DIR --noise odometry:0.05,0.10,0.15,0.20 --out runs/odo
    neatnav bugs --algorithms alg1,alg2 --envs DIR --noise fn:0,0.2,0.4,0.6,0.8,1 --out runs/fn

Options as `neatnav ibug` (--envs | --generate, --out, --walls, ...) plus the zoo's. Writes per_maze.csv,
summary.json, summary.md (printed too), success_vs_noise.png, ratio_boxplot.png,
ratio_<kind>.png and noise_free/<algorithm>/ (the `neatnav ibug` files, with the trajectory grid); see
ibug_controller.bugs.outputs. `--compare DIR` (repeatable; e.g. results/controllers/paper_genome_g1, a
genome's `neatnav evaluate` slice) adds comparison/bug_zoo.{csv,md,png}: every bug algorithm and those
controllers, success against traj/A* mean and median (evolution_manager.report.bug_zoo). Heavy modules are
imported only in run(), so --help answers fast.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from footbot_sim.constants import TICKS_PER_S

from neatnav.argtypes import existing_dir, existing_file, non_negative_int
from neatnav.commands import ibug
from neatnav.commands.evaluate import genome_names

# Mirrors of ibug_controller.bugs.policy (kept here so that --help imports no numba); a test holds them equal.
ALGORITHMS = ("wf", "com", "com1", "bug2", "alg1", "alg2", "ibug2")
NOISE_KINDS = ("odometry", "distance", "fn", "fp")
VARIANTS = ("corrected-mline", "wrapped-turn", "wf-rotate-first")
DISTANCES = ("batch", "fresh-process")


def algorithm_list(text: str) -> list[str]:
    """--algorithms: comma-separated names from ALGORITHMS."""
    names = [item.strip() for item in text.split(",") if item.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(ALGORITHMS)}")
    for name in names:
        if name not in ALGORITHMS:
            raise argparse.ArgumentTypeError(
                f"unknown algorithm {name!r} (choose from {', '.join(ALGORITHMS)})"
            )
    return list(dict.fromkeys(names))


def noise_sweep(text: str) -> object:
    """--noise KIND:LEVELS: the library's parser, its ValueError as argparse's one-line error."""
    from ibug_controller.bugs.runner import parse_noise

    try:
        return parse_noise(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    # The environment set, output, episode and wall options are `neatnav ibug`'s, with the same defaults.
    ibug.add_arguments(parser)
    parser.add_argument(
        "--algorithms",
        type=algorithm_list,
        default=list(ALGORITHMS),
        metavar="A,B,...",
        help=f"bug algorithms to run (default: all of {','.join(ALGORITHMS)})",
    )
    parser.add_argument(
        "--noise",
        type=noise_sweep,
        action="append",
        default=[],
        metavar="KIND:LEVELS",
        help="a noise sweep, repeatable: odometry:SIGMAS (m per tick; every algorithm), distance:SIGMAS "
        "(goal distance, m; com1, alg2, ibug2), fn:PROBS / fp:PROBS (hit-point recognition; alg1, alg2), "
        "e.g. odometry:0.05,0.10,0.15,0.20; the noise-free run is always made",
    )
    parser.add_argument(
        "--noise-seed",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="seed of the noise draws (per maze)",
    )
    parser.add_argument(
        "--distances",
        choices=DISTANCES,
        default="batch",
        help="the follower's stateful d_ref (kept across episodes, as in the study's code): 'batch' = 0.4 m, "
        "a long batch in one process (default); 'fresh-process' = 0.5 m until the run's first leave, hit "
        "threshold from 0.5 m",
    )
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        action="append",
        default=[],
        help="a corrected variant (repeatable; default none, the paper-era code): corrected-mline "
        "(Bug2/Alg1 M-line in one frame), wrapped-turn (Alg1/Alg2 180-degree turn on wrapped headings), "
        "wf-rotate-first (WF turns to the goal first, the January 2018 code)",
    )
    parser.add_argument(
        "--genome",
        type=existing_file,
        action="append",
        default=[],
        metavar="FILE",
        help="an evolved bearing genome (original or JSON file; repeatable) run on the same mazes (their own "
        "walls, clamped wheels), noise free and under the --noise distance levels on its range input: the "
        "zoo's goal-distance noise, same seeds (rows named after the file, as `neatnav evaluate` does)",
    )
    parser.add_argument(
        "--compare",
        type=existing_dir,
        action="append",
        default=[],
        metavar="DIR",
        help="a controller's result directory (summary.json in the experiment format, e.g. "
        "results/controllers/paper_genome_g1) to set beside the bugs in comparison/bug_zoo.{csv,md,png}; "
        "repeatable",
    )


def run(args: argparse.Namespace) -> int:
    from ibug_controller.bugs.outputs import markdown, write_outputs
    from ibug_controller.bugs.policy import BugParams
    from ibug_controller.bugs.runner import run_bugs

    started = time.perf_counter()
    genomes = [bearing_genome(path) for path in args.genome]  # refused before anything runs
    envs, astar = ibug.environments(args)
    runs = run_bugs(
        envs,
        args.algorithms,
        args.noise,
        seed=args.noise_seed,
        success_radius_m=args.success_radius_m,
        time_limit_ticks=int(round(args.time_limit_s * TICKS_PER_S)),
        walls=args.walls,
        params=BugParams.for_distances(args.distances, args.variant),
        astar_lengths_m=astar,
        record_trajectories=not (args.no_trajectories and args.no_render),
        progress=not args.quiet,
    )
    for genome, name in zip(genomes, genome_names(list(args.genome)), strict=True):
        rows, steps = genome_under_range_noise(args, genome, name, envs, astar)
        runs.rows += rows
        runs.robot_steps += steps
    summary = write_outputs(
        args.out, runs, render=not args.no_render, write_trajectories=not args.no_trajectories
    )
    print(markdown(summary), end="")
    if args.compare:
        from evolution_manager.report.bug_zoo import comparison_rows, write_comparison
        from evolution_manager.report.bug_zoo import markdown as comparison_table

        rows = comparison_rows(args.out, args.compare)
        write_comparison(rows, args.out / "comparison", render=not args.no_render)
        print("\n" + comparison_table(rows), end="")
    print(
        f"results in {args.out}; wall time {time.perf_counter() - started:.1f} s "
        f"(simulation {runs.wall_s:.1f} s, {runs.robot_steps} robot-steps)"
    )
    sys.stdout.flush()
    return 0


def bearing_genome(path: Path) -> tuple[Any, Any]:
    """--genome FILE: (genome, its TaskIO); ValueError unless it is a bearing genome."""
    from neatgru_controller.formats import load_genome
    from neatgru_controller.task_io import infer_task_io

    genome = load_genome(path)
    io = infer_task_io(len(genome.input_ids), str(path))
    if not io.uses_bearing:
        raise ValueError(f"--genome: {path} is a {io.experiment} genome; the mazes need a bearing genome")
    return genome, io


def genome_under_range_noise(
    args: argparse.Namespace,
    genome_io: tuple[Any, Any],
    name: str,
    envs: list[Any],
    astar: list[float] | None,
) -> tuple[list[dict[str, Any]], int]:
    """--genome: one bearing genome noise free and at each `distance` level of --noise (ibug_controller.bugs
    .runner.run_range_noise), with the evolved controllers' settings (wheel clamp, the mazes' own walls)."""
    import numpy as np
    from footbot_sim.engine import EpisodeParams
    from ibug_controller.bugs.runner import run_range_noise
    from neatgru_controller.policy import GenomePolicy

    genome, io = genome_io
    levels = next((sweep.levels for sweep in args.noise if sweep.kind == "distance"), ())
    episode = EpisodeParams(
        success_radius_m=args.success_radius_m,
        time_limit_ticks=int(round(args.time_limit_s * TICKS_PER_S)),
        max_wheel_cm_s=io.max_wheel_cm_s,
    )

    def make_policy(n: int) -> GenomePolicy:
        return GenomePolicy.from_genomes([genome], np.zeros(n, dtype=np.int32), io.experiment)

    return run_range_noise(
        name,
        make_policy,
        io.sensor_config,
        envs,
        episode,
        levels,
        seed=args.noise_seed,
        astar_lengths_m=astar,
    )
