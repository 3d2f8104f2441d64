"""`evolve`: a NEAT / NEAT-GRU search on your own fitness function (or one of the paper's tasks), in memory.

    from evolution_manager import evolve
    from neatgru_controller import Network, start_genome

    def eval_genomes(genomes, config):              # neat-python style: set genome.fitness
        for genome_id, genome in genomes:
            genome.fitness = 4.0 - error(Network(genome))

    result = evolve(eval_genomes, generations=50, seed=1, start=start_genome(2, 1))

The fitness function may also take the list of genomes and return their fitnesses (higher is better), or be
a `Task` (`make_task("bearing", seed=1)`), evaluated with `make_evaluator`. Reporters follow the run
loop's protocol (`evolution_manager.run.reporters.Reporter`): `generation(row)` gets the same row as a
run's generations.csv. For run directories (checkpoints, resume, test evaluations) use `neatnav evolve`
or `evolution_manager.run.loop.start_run`.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.run.rows import GenerationRow

# Each row of `EvolveResult.rows` and of `Reporter.generation` has these keys (the run loop's columns).
ROW_KEYS = GenerationRow.columns_where("api")


@dataclass
class EvolveResult:
    """What `evolve` returns: the all-time best genome and fitness, the population, one row per generation."""

    best: Any  # neatgru_controller Genome
    best_fitness: float
    best_generation: int  # 1-based generation in which `best` was evaluated
    population: Any  # the neatgru_controller Population, ready for more ask() / tell()
    rows: list[dict[str, Any]] = field(default_factory=list)


class StatisticsReporter:
    """Keeps every generation's row (best, mean, median, min fitness, species, seconds): `rows`, `best()`."""

    def __init__(self) -> None:
        self.rows: list[dict[str, Any]] = []

    def generation(self, row: Mapping[str, Any]) -> None:
        """Keep the generation's row (a copy)."""
        self.rows.append(dict(row))

    def tested(self, generation: int, rows: Sequence[Mapping[str, Any]], seconds: float) -> None:
        """Test-set rows are not statistics of the search: ignored."""

    def event(self, generation: int, name: str) -> None:
        """Start / resume / finish: nothing to keep."""

    def checkpoint(self, generation: int) -> None:
        """Nothing to write: the rows live in memory."""

    def close(self) -> None:
        """Nothing to release."""

    def best(self) -> list[float]:
        """The best fitness of each generation, in order."""
        return [float(row["best"]) for row in self.rows]

    def mean(self) -> list[float]:
        """The mean fitness of each generation, in order."""
        return [float(row["mean"]) for row in self.rows]


def _neat_config(config: Any) -> Any:
    from neatgru_controller.config import PRESETS, Config, ConfigError, load_config

    if config is None:
        return PRESETS["ap_35"]
    if isinstance(config, Config):
        return config
    if isinstance(config, str) and config in PRESETS:
        return PRESETS[config]
    if isinstance(config, str | Path):
        return load_config(config)
    raise ConfigError(f"evolve: config must be a Config, a preset name or a TOML file, got {config!r}")


def _fitness_caller(fitness: Any, config: Any) -> Callable[[list[Any], int], tuple[np.ndarray, float]]:
    """(fitness float64 [G], robot-steps/s or 0) of `genomes`, whatever the style of `fitness`."""
    if hasattr(fitness, "trials") and hasattr(fitness, "score"):  # a Task of the paper's experiments
        from evolution_manager.evaluation.evaluator import make_evaluator

        evaluator = make_evaluator("inprocess")

        def run_task(genomes: list[Any], generation: int) -> tuple[np.ndarray, float]:
            evaluation = evaluator.evaluate(genomes, fitness, generation)
            return np.asarray(evaluation.fitness, dtype=np.float64), evaluation.robot_steps_per_s

        return run_task
    if not callable(fitness):
        raise TypeError(f"evolve: fitness must be a function or a Task, got {type(fitness).__name__}")
    try:
        neat_python_style = len(inspect.signature(fitness).parameters) >= 2
    except (TypeError, ValueError):  # builtins without a signature: the plain style
        neat_python_style = False

    def call(genomes: list[Any], generation: int) -> tuple[np.ndarray, float]:
        if neat_python_style:
            returned = fitness([(g.id, g) for g in genomes], config)
        else:
            returned = fitness(genomes)
        if returned is None:  # neat-python style: the function set genome.fitness
            missing = [g.id for g in genomes if getattr(g, "fitness", None) is None]
            if missing:
                raise ValueError(f"evolve: generation {generation}: genome {missing[0]} got no fitness")
            values = [g.__dict__.pop("fitness") for g in genomes]  # leave the population's genomes clean
        else:
            values = list(returned)
        result = np.asarray(values, dtype=np.float64)
        if result.shape != (len(genomes),):
            raise ValueError(
                f"evolve: generation {generation}: {result.size} fitnesses for {len(genomes)} genomes"
            )
        return result, 0.0

    return call


def evolve(
    fitness: Any,
    *,
    generations: int,
    seed: int = 0,
    config: Any = None,
    start: Any = None,
    reporters: Sequence[Any] = (),
) -> EvolveResult:
    """Run `generations` generations of NEAT / NEAT-GRU on `fitness`; higher fitness is better.

    fitness: `f(genomes) -> fitnesses` (a list in the genomes' order), or neat-python's
    `f(genomes, config)` receiving (genome_id, genome) pairs and setting `genome.fitness`, or a `Task`.
    config: a `neatgru_controller.Config`, a preset name (default "ap_35") or a TOML file with a [neat]
    table; `pop_size` sets the population. start: the start genome (default: the bearing task's,
    15 inputs and 2 outputs; `start_genome(n_inputs, n_outputs)` for others). Deterministic given `seed`.
    """
    from neatgru_controller.population import Population

    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 1:
        raise ValueError(f"evolve: generations must be an integer >= 1, got {generations!r}")
    neat = _neat_config(config)
    if start is None and hasattr(fitness, "trials") and hasattr(fitness, "experiment"):  # a Task
        from evolution_manager.experiment.registry import get_experiment

        start = get_experiment(fitness.experiment).start_genome()  # the experiment's (facts §1 for the paper)
    population = Population(neat, int(seed), start=start)
    evaluate = _fitness_caller(fitness, neat)
    reporters = list(reporters)
    result = EvolveResult(best=None, best_fitness=-np.inf, best_generation=0, population=population)
    for reporter in reporters:
        reporter.event(0, "start")
    try:
        for generation in range(1, generations + 1):
            started = time.perf_counter()
            genomes = list(population.ask())
            values, steps_per_s = evaluate(genomes, generation)
            eval_s = time.perf_counter() - started
            champion = int(np.argmax(values))
            species = len(population.species)
            population.tell(values.tolist())
            if values[champion] > result.best_fitness:
                result.best, result.best_fitness = population.best, float(values[champion])
                result.best_generation = generation
            row = {
                "generation": generation,
                "best": float(values[champion]),
                "mean": float(values.mean()),
                "median": float(np.median(values)),
                "min": float(values.min()),
                "best_genome_id": genomes[champion].id,
                "species": species,
                "eval_s": eval_s,
                "robot_steps_per_s": steps_per_s,
                "generation_s": time.perf_counter() - started,
            }
            result.rows.append(row)
            for reporter in reporters:
                reporter.generation(row)
        for reporter in reporters:
            reporter.event(generations, "finish")
    finally:
        for reporter in reporters:
            reporter.close()
    return result
