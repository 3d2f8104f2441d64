"""Experiments as objects (issue 18): the registry, the paper's two, and a toy added by one module."""

from __future__ import annotations

import json
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.evaluation.evaluator import InProcessEvaluator
from evolution_manager.experiment.registry import experiment_names, get_experiment, register_experiment
from evolution_manager.experiment.tasks import make_task
from neatgru_controller.formats import genome_to_dict
from neatgru_controller.population import start_genome
from neatgru_controller.task_io import task_io


def test_the_paper_experiments_are_registered_with_their_defaults() -> None:
    assert experiment_names()[:2] == ("bearing", "no-bearing")
    bearing, no_bearing = get_experiment("bearing"), get_experiment("no-bearing")
    assert (bearing.preset("neat-gru"), bearing.preset("neat")) == ("ap_35", "ap_39")
    assert (no_bearing.preset("neat-gru"), no_bearing.preset("neat")) == ("ap_4_nb", "ap_5_nb")
    assert (bearing.trials_per_generation, bearing.time_limit_s, bearing.generations) == (10, 300.0, 1000)
    nb = no_bearing
    assert (nb.trials_per_generation, nb.time_limit_s, nb.generations) == (5, 80.0, 5000)
    assert bearing.test_set and not no_bearing.test_set
    # facts §1: bias + 15 sensors, bias + range; the same genomes as before the experiment objects
    assert genome_to_dict(bearing.start_genome()) == genome_to_dict(start_genome(15, 2))
    assert genome_to_dict(no_bearing.start_genome()) == genome_to_dict(start_genome(1, 2))
    assert get_experiment(bearing) is bearing
    with pytest.raises(ValueError, match="unknown value 'maze'.*bearing, no-bearing"):
        get_experiment("maze")
    with pytest.raises(ValueError, match="no NEAT preset for method 'cma-es'"):
        bearing.preset("cma-es")
    with pytest.raises(ValueError, match="already registered"):
        register_experiment(type(bearing)(**{**vars(bearing)}))


@pytest.fixture
def toy_plugin(monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy experiment module named the way a user names one: $NEATNAV_EXPERIMENTS."""
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    monkeypatch.setenv("NEATNAV_EXPERIMENTS", "toy_experiment")


@pytest.mark.usefixtures("toy_plugin")
def test_a_toy_experiment_needs_one_module() -> None:
    import toy_experiment

    toy = get_experiment("toy")
    assert toy is toy_experiment.EXPERIMENT and "toy" in experiment_names()
    assert task_io("toy") is toy_experiment.TOY_IO  # registered with the controller I/O table too
    task = make_task("toy", seed=4)
    assert (task.n_trials, task.time_limit_ticks, task.spec) == (2, 30, toy)
    genomes = [toy.start_genome() for _ in range(3)]
    for i, genome in enumerate(genomes):
        genome.id = i
        genome.connections[0].weight += 0.5 * i  # three different controllers
    evaluation = InProcessEvaluator().evaluate(genomes, task, generation=1)
    fitness = evaluation.fitness
    assert fitness.shape == (3,) and np.isfinite(fitness).all() and np.unique(fitness).size == 3
    np.testing.assert_array_equal(np.asarray(evaluation), fitness)  # reads as its fitness, as before
    assert evaluation.per_trial.shape == (3, 2) and list(evaluation) == fitness.tolist()


@pytest.mark.usefixtures("toy_plugin")
def test_neatnav_evolve_runs_the_toy_experiment(tmp_path: Path) -> None:
    from neatnav.cli import main

    out = tmp_path / "toy_run"
    argv = ["evolve", "--experiment", "toy", "--method", "neat", "--seed", "1", "--population", "6"]
    assert main([*argv, "--out", str(out), "--quiet"]) == 0
    config = tomllib.loads((out / "config.toml").read_text())
    # the experiment's own defaults: 3 generations of 2 trials x 3 s (its preset, ap_5_nb, says 5000 x 5)
    run = config["run"]
    assert (run["generations"], run["trials"], run["time_limit_s"]) == (3, 2, 3.0)
    assert config["sources"]["run.generations"] == "default of the toy experiment"
    rows = (out / "generations.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 and (out / "DONE").exists()


@pytest.mark.usefixtures("toy_plugin")
def test_a_toy_objective_needs_one_module_and_resumes_exactly(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import FITNESS_COLUMNS, resume_run, start_run
    from evolution_manager.run.rows import GenerationRow
    from neatnav.cli import main

    monkeypatch.setenv("NEATNAV_OBJECTIVES", "toy_objective")
    argv = ["evolve", "--experiment", "toy", "--method", "neat", "--seed", "2", "--population", "6"]
    assert main([*argv, "--objective", "novelty", "--out", str(tmp_path / "whole"), "--quiet"]) == 0

    def config() -> RunConfig:
        return RunConfig("toy", "neat", 2, population=6, checkpoint_every=1, objective="novelty")

    start_run(config(), tmp_path / "cut", stop_after=2, progress=open(tmp_path / "log", "w"))  # noqa: SIM115
    checkpoint = json.loads(sorted((tmp_path / "cut" / "checkpoints").glob("gen_*.json"))[-1].read_text())
    assert len(checkpoint["state"]["objective"]["archive"]) == 2  # the objective's state travels with the run
    resume_run(tmp_path / "cut", progress=open(tmp_path / "log", "w"))  # noqa: SIM115

    def fitness_rows(run: str) -> list[list[str]]:
        lines = (tmp_path / run / "generations.csv").read_text().splitlines()
        header = lines[0].split(",")
        assert header == GenerationRow.columns()
        return [[r.split(",")[header.index(c)] for c in FITNESS_COLUMNS] for r in lines[1:]]

    assert fitness_rows("cut") == fitness_rows("whole") and len(fitness_rows("whole")) == 3
    toml = (tmp_path / "whole" / "config.toml").read_text()
    assert 'objective = "novelty"' in toml
    plain = tmp_path / "plain"
    assert main([*argv, "--out", str(plain), "--quiet"]) == 0
    assert "objective" not in (plain / "config.toml").read_text()  # the default leaves config.toml as before
    assert fitness_rows("plain") != fitness_rows("whole")


@pytest.mark.usefixtures("toy_plugin")
def test_worker_processes_find_the_toy_experiment_too() -> None:
    from evolution_manager.evaluation.evaluator import make_evaluator

    toy = get_experiment("toy")
    task = make_task("toy", seed=5)
    genomes = [toy.start_genome() for _ in range(4)]
    for i, genome in enumerate(genomes):
        genome.id = i
        genome.connections[1].weight -= 0.3 * i
    expected = InProcessEvaluator().evaluate(genomes, task, generation=2)
    with make_evaluator("processes", 2) as processes:  # spawned workers read $NEATNAV_EXPERIMENTS
        got = processes.evaluate(genomes, task, generation=2)
    np.testing.assert_array_equal(got.fitness, expected.fitness)
    np.testing.assert_array_equal(got.outcomes.final_distance_m, expected.outcomes.final_distance_m)


@pytest.fixture
def steer_plugin(monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy controller module named the way a user names one: $NEATNAV_CONTROLLERS."""
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    monkeypatch.setenv("NEATNAV_CONTROLLERS", "toy_controller")


@pytest.mark.usefixtures("steer_plugin")
def test_a_toy_controller_needs_one_module(tmp_path: Path) -> None:
    import toy_controller
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.experiment.controller import controller_names, get_controller
    from neatnav.cli import main

    steer = get_controller("steer")
    assert steer is toy_controller.CONTROLLER and controller_names()[:1] == ("network",)
    with pytest.raises(ValueError, match="controller: unknown value 'joystick'.*network, steer"):
        get_controller("joystick")
    # on a paper experiment, unchanged: the same I/O and start genome, another policy and so other fitness
    task = make_task("no-bearing", seed=3, n_trials=2, time_limit_s=3.0, controller="steer")
    assert task.controller == "steer" and make_task("no-bearing", seed=3).controller == "network"
    spec = get_experiment("no-bearing")
    genomes = [steer.start_genome(spec) for _ in range(3)]
    for i, genome in enumerate(genomes):
        genome.id = i
        genome.connections[0].weight -= 0.4 * i
    steered = InProcessEvaluator().evaluate(genomes, task, generation=1)
    plain = InProcessEvaluator().evaluate(genomes, replace(task, controller="network"), generation=1)
    assert np.isfinite(steered.fitness).all() and not np.array_equal(steered.fitness, plain.fitness)
    with make_evaluator("processes", 2) as processes:  # workers read $NEATNAV_CONTROLLERS, the task names it
        got = processes.evaluate(genomes, task, generation=1)
    np.testing.assert_array_equal(got.fitness, steered.fitness)

    argv = ["evolve", "--experiment", "no-bearing", "--method", "neat", "--seed", "1", "--population", "6"]
    short = ["--generations", "2", "--trials", "1", "--time-limit-s", "3", "--test-envs", "none", "--quiet"]
    assert main([*argv, *short, "--controller", "steer", "--out", str(tmp_path / "steer")]) == 0
    assert main([*argv, *short, "--out", str(tmp_path / "plain")]) == 0
    assert 'controller = "steer"' in (tmp_path / "steer" / "config.toml").read_text()
    assert "controller" not in (tmp_path / "plain" / "config.toml").read_text()  # the default: as before
    rows = {run: (tmp_path / run / "generations.csv").read_text().splitlines() for run in ("steer", "plain")}
    assert len(rows["steer"]) == 3 and rows["steer"][1:] != rows["plain"][1:]

    # `neatnav evaluate` drives a genome file through it too
    from neatgru_controller.formats import save_genome

    save_genome(genomes[1], tmp_path / "g1.json")
    evaluate = ["evaluate", "--genome", str(tmp_path / "g1.json"), "--experiment", "no-bearing"]
    quiet = ["--time-limit-s", "3", "--no-render", "--no-trajectories", "--quiet"]
    finals = {}
    for name in ("steer", "network"):
        assert main([*evaluate, *quiet, "--controller", name, "--out", str(tmp_path / f"eval_{name}")]) == 0
        finals[name] = json.loads((tmp_path / f"eval_{name}" / "g1" / "summary.json").read_text())
    assert finals["steer"]["final_distance_m"] != finals["network"]["final_distance_m"]
