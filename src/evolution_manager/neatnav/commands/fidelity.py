"""`neatnav fidelity`: the simulator against per-tick logs of the original ARGoS system.

    neatnav fidelity --logs ../shared/reference/argos-logs [--json]

For each log (`*.txt` in the directory; `debug<k>` ran in kim maze rand_env_<k+1>) it prints the one-step
and n-tick open-loop prediction errors of range (cm) and bearing (rad) over the free-space ticks, driven by
the logged wheel speeds, the open-loop position error over the given spans (default: the long wall slide
of debugtyner_0, ticks 2375 -> 2525), and, for the genome that made the logs (the one non-.txt file in the
directory, or --genome), the first tick at which the closed-loop run leaves 1 mm of the logged pose.
The measurements are `footbot_sim.fidelity`; this module only wires the genome policy in.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

DEFAULT_SPANS = ("debugtyner_0:2375:2525",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--logs",
        nargs="+",
        required=True,
        type=Path,
        metavar="DIR_OR_FILE",
        help="ARGoS per-tick logs (files, or directories of *.txt)",
    )
    parser.add_argument(
        "--genome",
        type=Path,
        metavar="FILE",
        help="the genome that made the logs (default: the one non-.txt file beside them)",
    )
    parser.add_argument(
        "--envs",
        type=Path,
        metavar="DIR",
        help="the kim mazes rand_env_*.png (default: datasets/kim209/envs of ../shared)",
    )
    parser.add_argument(
        "--span",
        action="append",
        metavar="LOG:FIRST:LAST",
        help=f"an open-loop span to report (repeatable; default {' '.join(DEFAULT_SPANS)})",
    )
    parser.add_argument("--ahead", type=int, default=50, metavar="N", help="ticks of the n-tick predictions")
    parser.add_argument(
        "--physics",
        choices=("argos", "kinematic"),
        default="argos",
        help="the engine's motion model (default argos)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")


def _log_files(paths: list[Path]) -> list[Path]:
    files: list[Path] = []
    for path in paths:
        if path.is_dir():
            found = sorted(path.glob("*.txt"))
            if not found:
                raise FileNotFoundError(f"--logs: {path} holds no *.txt logs")
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"--logs: {path}: no such file or directory")
    return files


def _genome_file(args: argparse.Namespace) -> Path:
    if args.genome is not None:
        if not args.genome.is_file():
            raise FileNotFoundError(f"--genome: {args.genome}: no such file")
        return args.genome
    folders = {p if p.is_dir() else p.parent for p in args.logs}
    candidates = sorted(f for d in folders for f in d.iterdir() if f.is_file() and f.suffix != ".txt")
    if len(candidates) != 1:
        raise ValueError(
            f"--genome: expected one genome file beside the logs, found {len(candidates)}; name it"
        )
    return candidates[0]


def _envs_dir(args: argparse.Namespace, logs: list[Path]) -> Path:
    if args.envs is not None:
        directory = args.envs
    elif os.environ.get("NEATNAV_SHARED"):
        directory = Path(os.environ["NEATNAV_SHARED"]) / "datasets" / "kim209" / "envs"
    else:
        # ../shared/reference/argos-logs/x.txt -> ../shared/datasets/kim209/envs
        directory = logs[0].resolve().parent.parent.parent / "datasets" / "kim209" / "envs"
    if not directory.is_dir():
        raise FileNotFoundError(f"--envs: {directory}: no such directory (give the kim mazes with --envs)")
    return directory


def run(args: argparse.Namespace) -> int:
    if args.ahead < 1:
        raise ValueError(f"--ahead: must be >= 1, got {args.ahead}")
    from footbot_sim.environment import load_environment
    from footbot_sim.fidelity import Span, environment_index, fidelity_report, read_argos_log
    from footbot_sim.world import WorldBatch
    from neatgru_controller.formats import load_genome
    from neatgru_controller.policy import GenomePolicy

    spans = tuple(Span.parse(text) for text in (args.span or DEFAULT_SPANS))
    files = _log_files(list(args.logs))
    logs = [read_argos_log(path) for path in files]  # every file checked before anything runs
    genome = load_genome(_genome_file(args))
    envs_dir = _envs_dir(args, files)
    reports: list[dict[str, Any]] = []
    for log in logs:
        maze = envs_dir / f"rand_env_{environment_index(log.name)}.png"
        if not maze.is_file():
            raise FileNotFoundError(f"{log.name}: its maze {maze} does not exist")
        worlds = WorldBatch.from_environments([load_environment(maze)])
        policy = GenomePolicy.from_genomes([genome], [0], "bearing")
        reports.append(
            fidelity_report(
                log, worlds, 0, policy=policy, spans=spans, ahead_ticks=args.ahead, physics=args.physics
            )
        )
    if args.json:
        print(json.dumps({"physics": args.physics, "ahead_ticks": args.ahead, "logs": reports}))
    else:
        _print_table(reports, args.ahead)
    return 0


def _print_table(reports: list[dict[str, Any]], ahead: int) -> None:
    print(f"{'':<26}{'one step (free ticks)':>24}{f'{ahead} ticks ahead':>26}")
    print(
        f"{'log':<14}{'maze':<12}{'free':>6}{'range cm':>10}{'bearing':>10}{'windows':>8}{'range cm':>10}"
        f"{'bearing':>10}{'span cm':>16}{'closed loop':>14}"
    )
    for r in reports:
        span = " ".join(f"{s['position_error_cm']:.4f}" for s in r["spans"]) or "-"
        off = r.get("closed_loop_off_tick")
        closed = "-" if "closed_loop_off_tick" not in r else (f"{off - 1}" if off else f"{r['ticks']} (all)")
        print(
            f"{r['log']:<14}{r['environment']:<12}{r['free_ticks']:>6}{r['one_step_range_rms_cm']:>10.5f}"
            f"{r['one_step_bearing_rms_rad']:>10.2e}{r['ahead_windows']:>8}{r['ahead_range_rms_cm']:>10.5f}"
            f"{r['ahead_bearing_rms_rad']:>10.2e}{span:>16}{closed:>14}"
        )
    print(
        "range and bearing: RMS over free-space ticks; span: position error at its end; closed loop: ticks "
        "within 1 mm of the log from the start"
    )
