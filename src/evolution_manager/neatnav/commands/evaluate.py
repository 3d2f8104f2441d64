"""`neatnav evaluate`: run genomes on environments with the original controller I/O, as one batch.

    neatnav evaluate --genome ../shared/genomes/bearing_neat_gru/g1 --envs ../shared/datasets/kim209/envs \
        --out runs/eval_g1
    neatnav evaluate --genome ../shared/genomes/no_bearing/g4 --task no-bearing --out runs/eval_nb_g4

Robots = genomes × environments, all stepped together. One genome writes its files straight into --out;
several write --out/<genome-name>/ plus --out/genomes.csv. Each genome's slice of the batch goes through
footbot_sim.experiment.write_experiment_files (summary.json, per_env.csv, trajectories/, grid.png), the
writer `neatnav ibug` uses, so the files compare line by line.

Tasks (facts §3, §4): bearing = EVOLVED_12 rays + range and bearing, 300 s; no-bearing = the empty 10 m
arena, start (-2.5, -2.5) with yaws 0, π/2, π, 3π/2, 5π/4, goal (4, 4), range only, 80 s.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import importlib.util
import math
import sys
from pathlib import Path
from typing import Any

TICKS_PER_S = 10
NO_BEARING_YAWS = (0.0, math.pi / 2, math.pi, 3 * math.pi / 2, 5 * math.pi / 4)  # the 5 trials of the runs
NO_BEARING_FITNESS_D_M = math.hypot(14.0, 14.0)  # the generator's constant, even in the 10 m arena
DEFAULT_TIME_LIMIT_S = {"bearing": 300.0, "no-bearing": 80.0}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--genome", nargs="+", required=True, type=Path, metavar="FILE",
                        help="genome files (original text or neatnav JSON); all run in one batch")
    parser.add_argument("--envs", nargs="+", metavar="DIR_OR_FILE",
                        help="environments (PNG/JSON files or directories); bearing task only")
    parser.add_argument("--task", choices=("bearing", "no-bearing"),
                        help="controller I/O (default: by input count, 16 bearing, 2 no-bearing)")
    parser.add_argument("--time-limit", type=float, metavar="S",
                        help="episode limit in seconds (default 300 bearing, 80 no-bearing)")
    parser.add_argument("--success-radius", type=float, default=1.0, metavar="M", help="stop radius (m)")
    parser.add_argument("--astar-file", type=Path, metavar="FILE",
                        help="per-environment A* lengths in environment order (default: computed)")
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--no-trajectories", action="store_true", help="skip trajectories/*.csv")
    parser.add_argument("--no-render", action="store_true", help="skip grid.png")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def genome_names(paths: list[Path]) -> list[str]:
    """Output folder per genome: the file stem, or parent_stem when two genomes share a stem."""
    stems = [p.stem for p in paths]
    names = [f"{p.parent.name}_{p.stem}" if stems.count(p.stem) > 1 else p.stem for p in paths]
    seen: dict[str, int] = {}
    unique = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        unique.append(name if seen[name] == 1 else f"{name}_{seen[name]}")
    return unique


def infer_task(n_inputs: int, source: str) -> str:
    if n_inputs == 16:
        return "bearing"
    if n_inputs == 2:
        return "no-bearing"
    raise ValueError(f"{source}: {n_inputs} inputs match neither task (16 bearing, 2 no-bearing)")


def no_bearing_trials() -> list[Any]:
    from footbot_sim.environment import empty_arena

    arena = empty_arena(10.0)
    x, y, _ = arena.start
    return [
        dataclasses.replace(arena, start=(x, y, yaw), name=f"yaw_{round(math.degrees(yaw))}")
        for yaw in NO_BEARING_YAWS
    ]


def no_bearing_fitness(final_distance_m: float, collided: bool) -> float:
    """(D - d_end)^3, (D - d_end) divided by 10 after a crash (facts §7)."""
    margin = NO_BEARING_FITNESS_D_M - final_distance_m
    return (margin / 10.0 if collided else margin) ** 3


def _load_envs(args: argparse.Namespace, task: str) -> list[Any]:
    if task == "no-bearing":
        if args.envs:
            raise ValueError("--envs: the no-bearing task always runs the empty 10 m arena (5 start yaws)")
        return no_bearing_trials()
    if not args.envs:
        raise ValueError("--envs: the bearing task needs environment files or directories")
    from footbot_sim.envset import load_environment_set  # the same expansion and order as `neatnav ibug`

    return load_environment_set(args.envs)


def run(args: argparse.Namespace) -> int:
    from neatgru_controller.formats import load_genome

    genomes = [load_genome(path) for path in args.genome]
    n_inputs = {len(g.input_ids) for g in genomes}
    if len(n_inputs) > 1:
        raise ValueError(f"--genome: the genomes have different input counts {sorted(n_inputs)}")
    task = args.task or infer_task(n_inputs.pop(), str(args.genome[0]))
    time_limit_s = DEFAULT_TIME_LIMIT_S[task] if args.time_limit is None else args.time_limit
    if not time_limit_s > 0:
        raise ValueError(f"--time-limit: must be > 0 s, got {time_limit_s}")
    if not args.success_radius > 0:
        raise ValueError(f"--success-radius: must be > 0 m, got {args.success_radius}")
    envs = _load_envs(args, task)

    import numpy as np
    from footbot_sim.astar import astar_original_m
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.experiment import run_experiment, write_experiment_files
    from footbot_sim.sensors import EVOLVED_12, RANGE_ONLY
    from neatgru_controller.policy import GenomePolicy

    if args.astar_file:
        from footbot_sim.envset import read_astar_file

        astar = read_astar_file(args.astar_file, len(envs))
    else:
        astar = [astar_original_m(env) for env in envs]
    sensors = EVOLVED_12 if task == "bearing" else RANGE_ONLY
    ticks = round(time_limit_s * TICKS_PER_S)
    params = EpisodeParams(success_radius_m=args.success_radius, time_limit_ticks=ticks)
    names = genome_names(list(args.genome))
    n_envs = len(envs)
    # Robot r = g * n_envs + e runs genome g in environment e.
    policy = GenomePolicy.from_genomes(genomes, np.repeat(np.arange(len(genomes)), n_envs), task)
    render = not args.no_render and _renderer_available()
    single = len(genomes) == 1
    extra = {"task": task, "sensors": "EVOLVED_12" if task == "bearing" else "RANGE_ONLY"}
    write_trajectories = not args.no_trajectories
    batch = run_experiment(
        envs * len(genomes), policy, sensors, params, None,
        label=names[0] if single else f"{len(genomes)} genomes", progress=not args.quiet,
        write_trajectories=write_trajectories, astar_lengths_m=list(astar) * len(genomes), render=render,
    )  # fmt: skip
    summaries = []
    for g, name in enumerate(names):
        robots = slice(g * n_envs, (g + 1) * n_envs)
        rows, final = batch["per_env"][robots], batch["final_distance_m"][robots]
        info: dict[str, Any] = {"genome": str(args.genome[g]), "final_distance_m": final}
        if task == "no-bearing":
            fitness = [no_bearing_fitness(d, r["collided"]) for d, r in zip(final, rows, strict=True)]
            info["no_bearing_fitness"] = fitness
            info["no_bearing_fitness_mean"] = float(np.mean(fitness))
        if not single:
            info["batch_wall_s"] = batch["wall_s"]  # the whole batch's time, all genomes together
        trajectories = batch["trajectories"]
        written = write_experiment_files(
            args.out if single else args.out / name, envs, rows,
            trajectories[robots] if trajectories is not None else None, label=name, params=params,
            wall_s=batch["wall_s"] if single else None, astar_convention=batch["astar_convention"],
            extra_summary={**extra, **info}, write_trajectories=write_trajectories, render=render,
        )  # fmt: skip
        summaries.append((name, {k: v for k, v in written.items() if k not in ("per_env", "trajectories")}))
    if not single:
        _write_genome_table(args.out / "genomes.csv", summaries)
    _print_table(summaries, task)
    return 0


def _renderer_available() -> bool:
    if importlib.util.find_spec("footbot_sim.render") is None:
        print("neatnav evaluate: footbot_sim.render is not available; skipping grid.png", file=sys.stderr)
        return False
    return True


def _write_genome_table(path: Path, summaries: list[tuple[str, dict[str, Any]]]) -> None:
    columns = ("genome", "n", "n_success", "success_rate", "traj_astar_mean", "traj_astar_median")
    columns += ("n_collided",)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for name, s in summaries:
            writer.writerow([name] + [s[c] for c in columns[1:]])


def _print_table(summaries: list[tuple[str, dict[str, Any]]], task: str) -> None:
    header = f"{'genome':<16} {'n':>4} {'success':>8} {'mean T':>8} {'median T':>9} {'crashed':>8}"
    if task == "no-bearing":
        header += f" {'fitness':>9}  final distance (m) per trial"
    print(header)
    for name, s in summaries:
        line = (
            f"{name:<16} {s['n']:>4} {100 * s['success_rate']:>7.1f}% {s['traj_astar_mean']:>8.4f} "
            f"{s['traj_astar_median']:>9.4f} {s['n_collided']:>8}"
        )
        if task == "no-bearing":
            distances = " ".join(f"{d:.2f}" for d in s["final_distance_m"])
            line += f" {s['no_bearing_fitness_mean']:>9.1f}  {distances}"
        print(line)
