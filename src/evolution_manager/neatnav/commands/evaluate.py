"""`neatnav evaluate`: run genomes on environments with the original controller I/O, as one batch.

    neatnav evaluate --genome ../shared/genomes/bearing_neat_gru/g1 --envs ../shared/datasets/kim209/envs \\
        --out runs/eval_g1
    neatnav evaluate --genome ../shared/genomes/no_bearing/g4 --experiment no-bearing --out runs/eval_nb_g4

Robots = genomes × environments, all stepped together (evolution_manager.evaluation.showcase.run_genomes).
Each genome writes --out/<genome-name>/ (however many there are) and --out/genomes.csv sums them up,
with the files `neatnav ibug` writes (summary.json, per_env.csv, trajectories/,
grid.png), so they compare line by line. The experiments (neatgru_controller.task_io,
evolution_manager.experiment.tasks): bearing = EVOLVED_12 rays + range and bearing, 300 s; no-bearing =
the empty 10 m arena from its 5 start yaws, range only, 80 s.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import sys
from pathlib import Path
from typing import Any

from neatnav.argtypes import controller_names, existing_file, experiment_names, positive_float
from neatnav.parsers import add_envs_limit, add_genome, add_out, add_time_limit_s, check_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_genome(
        parser,
        many=True,
        required=True,
        help_text="genome files (original text or neatnav JSON); all run in one batch",
    )
    add_out(parser, help_text="output directory: DIR/<genome>/ per genome and DIR/genomes.csv")
    parser.add_argument(
        "--envs",
        nargs="+",
        metavar="DIR_OR_FILE",
        help="environments (PNG/JSON files or directories); bearing experiment only",
    )
    add_envs_limit(parser)
    parser.add_argument(
        "--experiment",
        choices=experiment_names(),
        help="controller I/O (default: by input count, 16 bearing, 2 no-bearing)",
    )
    parser.add_argument(
        "--controller",
        choices=controller_names(),
        default="network",
        help="how the genomes drive the robots: the experiment's network, or one of $NEATNAV_CONTROLLERS",
    )
    add_time_limit_s(
        parser, default=None, help_text="episode limit in seconds (default: 300 bearing, 80 no-bearing)"
    )
    parser.add_argument(
        "--success-radius-m",
        dest="success_radius",
        type=positive_float,
        default=1.0,
        metavar="M",
        help="goal radius in metres",
    )
    parser.add_argument(
        "--astar-file",
        type=existing_file,
        metavar="FILE",
        help="per-environment A* lengths in m, one per line in environment order (default: computed)",
    )
    parser.add_argument("--no-trajectories", action="store_true", help="skip trajectories/*.csv")
    parser.add_argument("--no-render", action="store_true", help="skip grid.png")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _folder_name(text: str) -> str:
    """`text` as one file-safe folder name: letters, digits, '-', '_' and '.', no leading dot ('..' and
    hidden names cannot be made), "genome" when nothing is left."""
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text).lstrip(".")
    return safe or "genome"


def genome_names(paths: list[Path]) -> list[str]:
    """Output folder per genome: the file stem, or parent_stem when two genomes share a stem; always one
    file-safe component (see `_folder_name`), so every genome writes inside --out."""
    stems = [_folder_name(p.stem) for p in paths]
    names = [
        _folder_name(f"{p.parent.name}_{stem}") if stems.count(stem) > 1 else stem
        for p, stem in zip(paths, stems, strict=True)
    ]
    seen: dict[str, int] = {}
    unique = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        unique.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return unique


def _load_envs(args: argparse.Namespace, experiment: str) -> list[Any]:
    from evolution_manager.experiment.registry import get_experiment

    spec = get_experiment(experiment)
    own = spec.evaluation_environments()
    if own is not None:  # the experiment runs its own trials (no-bearing: the arena at its 5 yaws)
        if args.envs:
            raise ValueError(f"--envs: the {experiment} experiment always runs {spec.trials_description}")
        return own
    if not args.envs:
        raise ValueError(f"--envs: the {experiment} experiment needs environment files or directories")
    from footbot_sim.envset import load_environment_set  # the same expansion and order as `neatnav ibug`

    envs = load_environment_set(args.envs)
    return envs[: args.envs_limit] if args.envs_limit else envs


def run(args: argparse.Namespace) -> int:
    from evolution_manager.experiment.tasks import default_time_limit_ticks
    from footbot_sim.constants import TICKS_PER_S
    from neatgru_controller.formats import load_genome
    from neatgru_controller.task_io import infer_task_io

    check_out(args.out, args.overwrite)  # before anything runs
    genomes = [load_genome(path) for path in args.genome]
    n_inputs = {len(g.input_ids) for g in genomes}
    if len(n_inputs) > 1:
        raise ValueError(f"--genome: the genomes have different input counts {sorted(n_inputs)}")
    experiment = args.experiment or infer_task_io(n_inputs.pop(), str(args.genome[0])).experiment
    ticks = default_time_limit_ticks(experiment)
    if args.time_limit is not None:
        if not args.time_limit > 0:
            raise ValueError(f"--time-limit: must be > 0 s, got {args.time_limit}")
        ticks = round(args.time_limit * TICKS_PER_S)
    if not args.success_radius > 0:
        raise ValueError(f"--success-radius: must be > 0 m, got {args.success_radius}")
    envs = _load_envs(args, experiment)

    from evolution_manager.evaluation.showcase import run_genomes
    from footbot_sim.astar import astar_original_m

    if args.astar_file:
        from footbot_sim.envset import read_astar_file

        astar = read_astar_file(args.astar_file, len(envs))
    else:
        astar = [astar_original_m(env) for env in envs]
    summaries = run_genomes(
        genomes,
        genome_names(list(args.genome)),
        [str(path) for path in args.genome],
        experiment,
        envs,
        args.out,
        success_radius_m=args.success_radius,
        time_limit_ticks=ticks,
        astar_lengths_m=list(astar),
        write_trajectories=not args.no_trajectories,
        render=not args.no_render and _renderer_available(),
        progress=not args.quiet,
        controller=args.controller,
    )
    _write_genome_table(args.out / "genomes.csv", summaries)
    _print_table(summaries, experiment)
    return 0


def _renderer_available() -> bool:
    if importlib.util.find_spec("footbot_sim.render") is None:
        print("neatnav evaluate: footbot_sim.render is not available; skipping grid.png", file=sys.stderr)
        return False
    return True


def _write_genome_table(path: Path, summaries: list[tuple[str, dict[str, Any]]]) -> None:
    columns = (
        "genome",
        "n",
        "n_success",
        "success_rate",
        "traj_astar_mean",
        "traj_astar_median",
        "n_collided",
    )
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for name, s in summaries:
            writer.writerow([name] + [s[c] for c in columns[1:]])


def _print_table(summaries: list[tuple[str, dict[str, Any]]], experiment: str) -> None:
    from evolution_manager.experiment.registry import get_experiment

    fitness = get_experiment(experiment).summary_fitness  # the experiment's own fitness, if it adds one
    header = f"{'genome':<16} {'n':>4} {'success':>8} {'mean T':>8} {'median T':>9} {'crashed':>8}"
    if fitness:
        header += f" {'fitness':>9}  final distance (m) per trial"
    print(header)
    for name, s in summaries:
        line = (
            f"{name:<16} {s['n']:>4} {100 * s['success_rate']:>7.1f}% {s['traj_astar_mean']:>8.4f} "
            f"{s['traj_astar_median']:>9.4f} {s['n_collided']:>8}"
        )
        if fitness:
            distances = " ".join(f"{d:.2f}" for d in s["final_distance_m"])
            line += f" {s[fitness + '_mean']:>9.1f}  {distances}"
        print(line)
