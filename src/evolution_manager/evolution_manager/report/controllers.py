"""The controllers a report compares on the runs' test mazes: I-Bug 2, each method's best, the paper's.

Each controller is run on the same test set as the runs' test evaluations (their `test_envs` and
`test_limit`; 1 m radius, 300 s), one robot per maze, and keeps its per-maze rows (footbot_sim
per_env.csv rows: env, success, steps, path_m, astar_m, ratio, collided). I-Bug comes from an
`neatnav ibug --out` directory when one is given (its rows for the test mazes), else it is run here.
The trajectory renders re-run a controller on the first few mazes only (209 trajectories are ~20 MB).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.experiment.registry import get_experiment
from evolution_manager.experiment.tasks import TrialSet, default_test_envs_dir, load_test_set, make_task
from evolution_manager.report.discovery import RunData, best_genome_path, printable


@dataclass
class Controller:
    """One controller's results on the test set (`rows` in test-set order)."""

    label: str
    kind: str  # "ibug", "best" (a method's best genome), "paper" (the authors' genomes)
    source: str  # the genome file or I-Bug directory, as shown in the report
    rows: list[dict[str, Any]]
    method: str = ""
    drive: str = "network"  # how the genome drives the robot (experiment.controller; the run's controller)

    @property
    def success(self) -> np.ndarray:
        """Per maze: reached the goal."""
        return np.array([bool(r["success"]) for r in self.rows], dtype=bool)

    @property
    def ratio(self) -> np.ndarray:
        """Per maze: traj/A* = (path + 1 m) / A* (failures included)."""
        return np.array([float(r["ratio"]) for r in self.rows], dtype=np.float64)

    def summary(self) -> dict[str, Any]:
        """Success and traj/A* over all episodes (the paper's convention) and over successes only."""
        from footbot_sim.experiment import summarize

        rows = self.rows
        return summarize(
            self.success,
            self.ratio,
            np.array([bool(r["collided"]) for r in rows], dtype=bool),
            np.array([int(r["steps"]) for r in rows], dtype=np.int64),
        )


@dataclass(frozen=True)
class TestSet:
    """The runs' test mazes (directory, limit) loaded once, with a description for titles."""

    directory: Path
    limit: int | None
    trials: TrialSet
    description: str  # e.g. "48 mazes of kim209/envs"
    note: str  # runs that disagree on the test set ("" when they agree)
    experiment: str  # the tested runs' experiment: the controller I/O of the genomes run on it


def slug(text: str) -> str:
    """A file-safe name for a label."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "controller"


def test_set_of(runs: list[RunData], override: Path | None) -> TestSet | None:
    """The bearing runs' test set (None when no run was tested or its mazes are not on this machine)."""
    from footbot_sim.experiment import maze_set

    tested = [r for r in runs if get_experiment(r.config.experiment).test_set and r.config.tests_wanted]
    if not tested:
        return None
    sets = {(r.config.test_envs, r.config.test_limit) for r in tested}
    first = tested[0].config
    note = ""
    if len(sets) > 1:
        note = f"runs use {len(sets)} different test sets; the controllers are compared on {tested[0].name}'s"
    directory = override or (Path(first.test_envs) if first.test_envs else default_test_envs_dir())
    if not directory.is_dir():
        return None
    trials = load_test_set(directory, first.test_limit)
    description = maze_set(trials.environments)
    return TestSet(directory, first.test_limit, trials, description, note, first.experiment)


def ibug_on(test: TestSet, ibug_dir: Path | None, out: Path) -> Controller:
    """I-Bug 2 on the test set: the rows of `ibug_dir` (an `neatnav ibug --out`), else run it into `out`."""
    from evolution_manager.evaluation.showcase import run_ibug

    names = test.trials.names
    if ibug_dir is None:
        summary = run_ibug(test.trials, out, render=False, write_trajectories=False)
        return Controller("I-Bug 2 (neatnav)", "ibug", "run by this report", summary["per_env"])
    from footbot_sim.experiment_io import read_per_env_csv

    path = Path(ibug_dir) / "per_env.csv"
    by_name = {row["env"]: row for row in read_per_env_csv(path)}
    missing = [name for name in names if name not in by_name]
    if missing:
        raise ValueError(
            f"{path}: no rows for {len(missing)} test maze(s) of the runs (first {missing[0]!r}); "
            "run `neatnav ibug` on the runs' test environments, or leave --ibug out"
        )
    return Controller(f"I-Bug 2 ({Path(ibug_dir).name})", "ibug", str(ibug_dir), [by_name[n] for n in names])


def genome_on(
    path: Path, label: str, kind: str, test: TestSet, out: Path, method: str = "", drive: str = "network"
) -> Controller:
    """Run a genome file on the test set (no renders) into `out`, driven by controller `drive`."""
    from neatgru_controller.formats import load_genome

    from evolution_manager.evaluation.showcase import run_genome

    summary = run_genome(
        load_genome(path),
        test.experiment,
        test.trials,
        out,
        label=label,
        render=False,
        write_trajectories=False,
        controller=drive,
    )
    return Controller(label, kind, str(path), summary["per_env"], method, drive)


def best_label(method: str, path: Path) -> str:
    """'neat-gru best (seed_003/g75_r1)': the run and the genome file."""
    run_dir = path.parent.parent.parent if path.parent.name == "tested" else path.parent.parent
    return printable(f"{method} best ({run_dir.name}/{path.stem})")  # a name may hold non-UTF-8 bytes


def compare_on_test_set(
    runs: list[RunData],
    test: TestSet,
    out: Path,
    *,
    ibug_dir: Path | None,
    paper_genomes: list[Path],
) -> list[Controller]:
    """I-Bug, each bearing method's best genome and the paper's genomes, on the test set."""
    controllers = [ibug_on(test, ibug_dir, out / "ibug")]
    groups: dict[str, list[RunData]] = {}
    for run in runs:
        if run.config.experiment == test.experiment:
            groups.setdefault(run.config.method, []).append(run)
    for method, group in sorted(groups.items()):
        path = best_genome_path(group)
        if path is not None:
            label = best_label(method, path)
            drive = group[0].config.controller  # the runs of one method share a controller
            controllers.append(genome_on(path, label, "best", test, out / slug(label), method, drive))
    for path in paper_genomes:
        label = f"paper genome {path.stem}"
        controllers.append(genome_on(path, label, "paper", test, out / slug(label)))
    return controllers


def render_controllers(controllers: list[Controller], test: TestSet, out: Path, n_envs: int) -> list[Path]:
    """Trajectory grids of each controller on the first `n_envs` test mazes (`out/<slug>/grid.png`)."""
    from neatgru_controller.formats import load_genome

    from evolution_manager.evaluation.showcase import run_genome, run_ibug

    if n_envs <= 0:
        return []
    subset = load_test_set(test.directory, min(n_envs, test.trials.n_trials))
    what = f"first {subset.n_trials} of {test.description}"
    written = []
    for controller in controllers:
        target = out / slug(controller.label)
        if controller.kind == "ibug":
            run_ibug(subset, target, write_trajectories=False)
        else:
            source = Path(controller.source)
            run_genome(
                load_genome(source),
                test.experiment,
                subset,
                target,
                label=controller.label,
                write_trajectories=False,
                grid_title=f"{controller.label}, genome file {source.name}, on the {what}",
                controller=controller.drive,
            )
        written.append(target / "grid.png")
    return written


def render_no_bearing(runs: list[RunData], out: Path, experiment: str) -> list[tuple[str, Path, Path]]:
    """Each method's best genome of an experiment without a test set (no-bearing) on the task's trials
    (generation 1's): (method, genome file, grid.png)."""
    from neatgru_controller.formats import load_genome

    from evolution_manager.evaluation.showcase import run_genome

    written = []
    groups: dict[str, list[RunData]] = {}
    for run in runs:
        if run.config.experiment == experiment:
            groups.setdefault(run.config.method, []).append(run)
    for method, group in sorted(groups.items()):
        path = best_genome_path(group)
        if path is None:
            continue
        drive = group[0].config.controller  # the runs of one method share a controller
        task = make_task(experiment, group[0].config.seed, controller=drive)
        label = f"{method} best ({path.parent.parent.name}/{path.stem})"
        target = out / slug(f"{experiment} {label}")
        trials = get_experiment(experiment).trials_description
        run_genome(
            load_genome(path),
            experiment,
            task.trials(1),
            target,
            label=label,
            success_radius_m=task.success_radius_m,
            time_limit_ticks=task.time_limit_ticks,
            write_trajectories=False,
            grid_title=f"{experiment}, {label}: genome {path.name}, on {trials}",
            controller=drive,
        )
        written.append((method, path, target / "grid.png"))
    return written


def paper_genome_files(directory: Path | None) -> list[Path]:
    """The genome files of a directory (e.g. ../shared/genomes/bearing_neat_gru), in natural order."""
    if directory is None:
        return []
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"--paper-genomes: {directory} is not a directory")
    files = [p for p in directory.iterdir() if p.is_file() and not p.name.startswith(".")]
    if not files:
        raise ValueError(f"--paper-genomes: {directory} holds no genome files")

    def natural(path: Path) -> tuple[Any, ...]:
        return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name))

    return sorted(files, key=natural)
