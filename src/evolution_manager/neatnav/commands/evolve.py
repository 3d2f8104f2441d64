"""`neatnav evolve`: run (or resume) one evolutionary run (see evolution_manager.run.loop for the outputs)."""

from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path
from typing import Any

from evolution_manager.evaluation.evaluator import BACKENDS
from evolution_manager.run.config import METHODS

from neatnav.argtypes import (
    controller_names,
    experiment_names,
    non_negative_int,
    objective_names,
    positive_int,
    time_limit_s,
)
from neatnav.errors import CliError
from neatnav.ray_options import add_ray_address, join_ray


def add_arguments(parser: argparse.ArgumentParser) -> None:
    new_run = parser.add_argument_group("a new run (required unless --resume DIR)")
    new_run.add_argument(
        "--experiment", choices=experiment_names(), help="bearing (maze navigation) or no-bearing"
    )
    new_run.add_argument("--method", choices=METHODS, help="NEAT or NEAT-GRU")
    new_run.add_argument(
        "--seed",
        type=non_negative_int,
        metavar="N",
        help=f"run seed; everything is deterministic given it (default: {DEFAULT_SEED}, printed)",
    )
    new_run.add_argument(
        "--out", type=Path, metavar="DIR", help="new run directory (refused when it holds files)"
    )
    new_run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run that --out holds (its files are removed first; a directory holding other "
        "files is still refused)",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the killed run in DIR; with --generations N, extend it to N",
    )
    add_run_options(parser)
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        help="evaluation backend (default: inprocess; with --resume, the run's own)",
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="worker processes / ROS nodes / CPUs of a local Ray (default: all cores)",
    )
    add_ray_address(parser)
    parser.add_argument("--quiet", action="store_true", help="no per-generation progress on stderr")


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The run settings that `evolve` and `campaign` share (read back by `run_settings`)."""
    parser.add_argument(
        "--config",
        default="",
        metavar="PRESET_OR_FILE",
        help="NEAT parameters: a preset (ap_35, ap_39, ap_4_nb, ap_5_nb), a TOML file with a [neat] table, "
        "or an original .ne file (default: the paper's preset for the experiment and method). Precedence: "
        "defaults < preset < this file < the options below; the run's config.toml records each source",
    )
    parser.add_argument(
        "--generations",
        type=positive_int,
        metavar="N",
        help="generations (default: the config's num_gens, 1000 bearing / 5000 no-bearing)",
    )
    parser.add_argument(
        "--population",
        type=positive_int,
        metavar="N",
        help="genomes per generation (default: the config's pop_size, 150)",
    )
    parser.add_argument(
        "--trials",
        type=positive_int,
        metavar="N",
        help="episodes per genome per generation (default: the config's num_trials, 10 / 5)",
    )
    parser.add_argument(
        "--time-limit-s",
        type=time_limit_s,
        metavar="S",
        help="training episode limit in seconds, at most 3600 (default: 300 bearing, 80 no-bearing)",
    )
    parser.add_argument(
        "--aggregation",
        choices=("mean", "median"),
        default="mean",
        help="how a genome's trial fitnesses combine: mean (the paper's runs) or median",
    )
    parser.add_argument(
        "--objective",
        choices=objective_names(),
        default="fitness",
        help="what the search maximises: the task's fitness, or an objective of $NEATNAV_OBJECTIVES",
    )
    parser.add_argument(
        "--controller",
        choices=controller_names(),
        default="network",
        help="how a genome drives a robot: the experiment's network, or a controller of $NEATNAV_CONTROLLERS",
    )
    parser.add_argument(
        "--checkpoint-every",
        type=positive_int,
        default=10,
        metavar="N",
        help="checkpoint period in generations",
    )
    parser.add_argument(
        "--test-every",
        type=positive_int,
        default=25,
        metavar="N",
        help="test-set evaluation period in generations (bearing)",
    )
    parser.add_argument(
        "--test-envs",
        default="",
        metavar="DIR",
        help="test environments (default: ../shared/datasets/kim209/envs; 'none' skips the test evaluations)",
    )
    parser.add_argument(
        "--test-limit",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="use only the first N test environments (0 = all)",
    )


DEFAULT_SEED = 1


def run(args: argparse.Namespace) -> int:
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import resume_run, start_run

    started = time.perf_counter()
    progress = io.StringIO() if args.quiet else sys.stderr
    join_ray(args.backend, args.ray_address, args.workers)  # before anything is written
    if args.resume is not None:
        if args.out is not None:
            raise ValueError("--resume DIR and --out DIR are exclusive")
        ignored = ignored_by_resume(args)
        if ignored:  # the run keeps its own settings (config.toml); say so instead of silently dropping them
            print(
                f"neatnav evolve: --resume ignores {', '.join(ignored)} (the run keeps the settings in "
                f"{args.resume / 'config.toml'})",
                file=sys.stderr,
            )
        # --generations N with --resume extends the run (identical to asking N from the start)
        out = resume_run(
            args.resume,
            progress=progress,
            backend=args.backend,
            workers=args.workers,
            generations=args.generations,
        )
        print(out)
        print(closing_line(Path(out), time.perf_counter() - started), file=sys.stderr)
        return 0
    missing = [name for name in ("experiment", "method", "out") if getattr(args, name) is None]
    if missing:
        raise ValueError(f"missing option(s): {', '.join('--' + m for m in missing)} (or use --resume DIR)")
    if args.seed is None:
        args.seed = DEFAULT_SEED
        print(f"neatnav evolve: seed {args.seed} (the default; --seed N for another run)", file=sys.stderr)
    config = RunConfig(
        experiment=args.experiment,
        method=args.method,
        seed=args.seed,
        backend=args.backend or "inprocess",
        workers=args.workers or None,  # 0: all cores
        **run_settings(args),
    )
    print_overrides(config, "evolve")
    if args.overwrite:
        remove_old_run(args.out)
    out = start_run(config, args.out, progress=progress)
    print(out)
    print(closing_line(Path(out), time.perf_counter() - started), file=sys.stderr)
    return 0


def remove_old_run(out: Path) -> None:
    """--overwrite: empty `out` when it holds a run (config.toml) that no process is writing; a directory
    holding anything else is left alone (start_run then refuses it with one line)."""
    import shutil

    from evolution_manager.run.rundir import LOCK_NAME, lock_run_dir

    if not out.is_dir() or not any(out.iterdir()):
        return
    if not (out / "config.toml").is_file():
        raise CliError(f"--overwrite: {out} holds files but no run (config.toml); remove them yourself")
    if (out / LOCK_NAME).exists():
        lock_run_dir(out).release()  # RunDirBusyError while a live process writes the run
    for child in out.iterdir():
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def closing_line(run_dir: Path, wall_s: float) -> str:
    """The last line of a run: best fitness, the best genome's file, the last test (if any), wall time."""
    from evolution_manager.run.csvlog import read_rows

    rows = read_rows(run_dir / "generations.csv") if (run_dir / "generations.csv").is_file() else []
    best = max((float(row["best"]) for row in rows), default=float("nan"))
    parts = [
        f"neatnav evolve: done: {len(rows)} generations",
        f"best fitness {best:.6g}",
        f"best genome {run_dir / 'genomes' / 'best.json'}",
    ]
    tests = read_rows(run_dir / "test_evals.csv") if (run_dir / "test_evals.csv").is_file() else []
    if tests:
        last = max(int(row["generation"]) for row in tests)
        top = max((r for r in tests if int(r["generation"]) == last), key=lambda r: float(r["success_rate"]))
        parts.append(
            f"test at generation {last}: {100 * float(top['success_rate']):.1f} % of {top['n_envs']} "
            f"environments, traj/A* mean {float(top['traj_astar_mean']):.4f}"
        )
    else:
        parts.append("no test evaluation")
    parts.append(f"wall time {wall_s:.1f} s")
    return "; ".join(parts)


# What --resume honours: the run's own config.toml decides the rest.
RESUME_OPTIONS = frozenset({"resume", "generations", "backend", "workers", "ray_address", "quiet"})


def ignored_by_resume(args: argparse.Namespace) -> list[str]:
    """The options given with --resume that it ignores (values other than the defaults), as `--name`."""
    defaults = argparse.ArgumentParser(add_help=False)
    add_arguments(defaults)
    default_values = vars(defaults.parse_args([]))
    return [
        "--" + name.replace("_", "-")
        for name, value in vars(args).items()
        if name in default_values and name not in RESUME_OPTIONS and value != default_values[name]
    ]


def print_overrides(config: Any, command: str) -> None:
    """One line on stderr per --config key that an option overrides with another value."""
    from evolution_manager.run.settings import resolve_settings

    for note in resolve_settings(config).notes:  # resolve_settings changes nothing: start_run resolves again
        print(f"neatnav {command}: {note}", file=sys.stderr)


def _utf8(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def run_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The RunConfig fields that `evolve` and `campaign` read from the same options."""
    test_envs = args.test_envs
    for option, value in (("--test-envs", test_envs), ("--config", args.config)):
        if value and not _utf8(value):  # config.toml is UTF-8: say so, not a bare codec error
            shown = value.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
            raise ValueError(f"{option}: the path {shown!r} is not valid UTF-8 (rename it)")
    if test_envs and test_envs.lower() != "none":
        test_envs = str(Path(test_envs).resolve())  # the run may be resumed from another directory
    neat_config = args.config
    if neat_config and Path(neat_config).exists():
        neat_config = str(Path(neat_config).resolve())
    return dict(
        neat_config=neat_config or None,
        generations=args.generations,  # None: from the NEAT config (evolution_manager.run.settings)
        population=args.population,
        aggregation=args.aggregation,
        objective=args.objective,
        controller=args.controller,
        trials=args.trials,
        time_limit_s=args.time_limit_s,
        checkpoint_every=args.checkpoint_every,
        test_every=args.test_every,
        test_envs=test_envs,
        test_limit=args.test_limit or None,  # 0: every test environment
    )
