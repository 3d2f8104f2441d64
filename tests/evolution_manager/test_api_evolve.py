"""`evolution_manager.api.evolve`: the in-memory search on a user's fitness function (neat-python style)."""

from __future__ import annotations

import pytest
from evolution_manager.api import StatisticsReporter, evolve
from evolution_manager.experiment.tasks import make_task
from neatgru_controller.config import PRESETS
from neatgru_controller.population import start_genome

SMALL = PRESETS["ap_39"].replace(pop_size=12)


def weight_sum(genome) -> float:
    return sum(c.weight for c in genome.connections if c.enabled)


def test_plain_and_neat_python_styles_agree_and_are_deterministic() -> None:
    def plain(genomes):
        return [weight_sum(g) for g in genomes]

    def neat_python(genomes, config):
        assert config.pop_size == 12
        for _, genome in genomes:
            genome.fitness = weight_sum(genome)

    stats = StatisticsReporter()
    a = evolve(plain, generations=4, seed=3, config=SMALL, start=start_genome(2, 1), reporters=[stats])
    b = evolve(neat_python, generations=4, seed=3, config=SMALL, start=start_genome(2, 1))
    assert [r["best"] for r in a.rows] == [r["best"] for r in b.rows] == stats.best()
    assert a.best_fitness == max(stats.best()) and weight_sum(a.best) == pytest.approx(a.best_fitness)
    assert [r["generation"] for r in a.rows] == [1, 2, 3, 4]
    assert all(not hasattr(g, "fitness") for g in b.population.ask())  # genomes are left clean


def test_a_task_is_evaluated_by_the_simulator() -> None:
    task = make_task("no-bearing", seed=1, n_trials=1, time_limit_s=2.0)
    result = evolve(task, generations=1, seed=1, config=PRESETS["ap_5_nb"].replace(pop_size=4))
    assert result.rows[0]["robot_steps_per_s"] > 0 and result.best_fitness > 0
    assert len(result.best.input_ids) == 2  # bias + range: the no-bearing start genome


def test_bad_fitness_functions_name_the_problem() -> None:
    with pytest.raises(ValueError, match="genome 0 got no fitness"):
        evolve(lambda genomes, config: None, generations=1, config=SMALL, start=start_genome(2, 1))
    with pytest.raises(ValueError, match="3 fitnesses for 12 genomes"):
        evolve(lambda genomes: [1.0, 2.0, 3.0], generations=1, config=SMALL, start=start_genome(2, 1))
    with pytest.raises(ValueError, match="generations must be an integer >= 1"):
        evolve(lambda genomes: [0.0] * len(genomes), generations=0)
    with pytest.raises(ValueError, match="not finite"):
        evolve(lambda genomes: [float("nan")] * len(genomes), generations=1, config=SMALL)
