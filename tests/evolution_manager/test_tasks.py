"""Tasks on the real simulator: deterministic trials, scoring, test-set loading, backend equality."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.evaluation.evaluator import make_evaluator
from evolution_manager.evaluation.processes import ProcessEvaluator
from evolution_manager.experiment.fitness import bearing_fitness
from evolution_manager.experiment.tasks import ibug_metrics, load_test_set, make_task
from neatgru_controller.formats import load_genome


def _random_starts(genomes_dir: Path, n: int, seed: int) -> list:
    start = load_genome(genomes_dir / "start_genome_bearing")
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        genome = start.copy()
        genome.id = i + 1
        for gene in genome.connections:
            gene.weight = float(rng.uniform(-1, 1))
        out.append(genome)
    return out


def test_bearing_trials_are_fresh_per_generation_and_deterministic() -> None:
    task = make_task("bearing", seed=5, n_trials=3)
    first, again, other = task.trials(1), task.trials(1), task.trials(2)
    assert first.n_trials == 3 and len(first.environments) == 3
    for a, b in zip(first.environments, again.environments, strict=True):
        np.testing.assert_array_equal(a.pixels, b.pixels)
    assert not np.array_equal(first.environments[0].pixels, other.environments[0].pixels)
    assert make_task("bearing", seed=6, n_trials=3).environment_seed(1, 0) != task.environment_seed(1, 0)
    assert np.all((first.astar_m > 10.0) & (first.astar_m < 30.0))


def test_no_bearing_trials_five_orientations_one_arena() -> None:
    trials = make_task("no-bearing", seed=1).trials(7)
    assert trials.n_trials == 5 and len(trials.environments) == 1
    yaws = [0, math.pi / 2, math.pi, 3 * math.pi / 2, 5 * math.pi / 4]
    np.testing.assert_allclose(trials.start[:, 2], yaws)
    assert make_task("no-bearing", seed=1).time_limit_ticks == 800


def test_make_task_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="experiment: unknown value 'maze'"):
        make_task("maze", 1)
    with pytest.raises(ValueError, match="aggregation"):
        make_task("bearing", 1, aggregation="max")


def test_kim_test_set_uses_the_astar_file(kim209_dir: Path, kim209_astar: list[float]) -> None:
    trials = load_test_set(kim209_dir, limit=5)
    assert trials.names[0].endswith("1") and trials.n_trials == 5
    np.testing.assert_allclose(trials.astar_m, kim209_astar[:5])


def test_missing_test_dir_is_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_test_set(tmp_path / "nope")


def test_winner_scores_and_backends_agree(genomes_dir: Path, kim209_dir: Path) -> None:
    genomes = [*_random_starts(genomes_dir, 3, 0), load_genome(genomes_dir / "bearing_neat_gru" / "g1")]
    task = make_task("bearing", seed=2, n_trials=2, time_limit_s=30.0)
    inprocess = make_evaluator("inprocess")
    info = inprocess.evaluate(genomes, task, generation=1)
    fitness = info.fitness
    assert info.outcomes.steps.max() <= 300 and info.robot_steps == info.outcomes.steps.sum()
    trials = task.trials(1)
    expected = bearing_fitness(
        info.outcomes.success, info.outcomes.collided, info.outcomes.path_length_m, trials.astar_m[None, :]
    ).mean(axis=1)
    np.testing.assert_array_equal(fitness, expected)
    with ProcessEvaluator(workers=2) as processes:
        np.testing.assert_array_equal(processes.evaluate(genomes, task, generation=1).fitness, fitness)
    # The paper's winner g1 on the first test environments, radius 1 m: reaches some targets.
    test_set = load_test_set(kim209_dir, limit=4)
    outcomes = inprocess.run(genomes[-1:], make_task("bearing", seed=2), test_set, success_radius_m=1.0)
    metrics = ibug_metrics(outcomes, test_set)
    assert metrics["finishes"][0] >= 1
    assert metrics["success_rate"][0] == metrics["finishes"][0] / 4
    ratios = (outcomes.path_length_m[0] + 1.0) / test_set.astar_m
    assert metrics["traj_astar_median"][0] == pytest.approx(float(np.median(ratios)))
