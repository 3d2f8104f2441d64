"""`evolve`: a NEAT / NEAT-GRU search on your own fitness function (or one of the paper's tasks), in memory.

    from evolution_manager import evolve
    from neatgru_controller import Network, start_genome

    def eval_genomes(genomes, config):              # neat-python style: set genome.fitness
        for genome_id, genome in genomes:
            genome.fitness = 4.0 - error(Network(genome))

    result = evolve(eval_genomes, generations=50, seed=1, start=start_genome(2, 1), fitness_threshold=3.9)

The fitness function may also take the list of genomes and return their fitnesses (higher is better), or be
a `Task` (`make_task("bearing", seed=1)`), evaluated with `make_evaluator`; for a per-genome
`eval_genome(genome, config)` over processes or Ray, pass `ParallelEvaluator(workers, eval_genome).evaluate`
(evolution_manager.evaluation.parallel). As in neat-python, the search stops early once the best (or
mean, or min: `fitness_criterion`) fitness of a generation reaches `fitness_threshold`, unless
`no_fitness_termination`. Reporters follow the run loop's protocol (`evolution_manager.run.reporters.
Reporter`): `generation(row)` gets the same row as a run's generations.csv. `Checkpointer` and
`restore_checkpoint` (evolution_manager.checkpointer) save and continue a search: `evolve(...,
resume=restore_checkpoint(path))` continues it exactly. For run directories (test evaluations, run logs)
use `neatnav evolve` or `evolution_manager.run.loop.start_run`.
"""

from __future__ import annotations

import inspect
import math
import numbers
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.run.rows import GenerationRow

# Each row of `EvolveResult.rows` and of `Reporter.generation` has these keys (the run loop's columns).
ROW_KEYS = GenerationRow.columns_where("api")
# neat-python's fitness_criterion: what of a generation's fitnesses is compared with fitness_threshold.
FITNESS_CRITERIA: dict[str, Callable[[np.ndarray], float]] = {
    "max": lambda values: float(values.max()),
    "mean": lambda values: float(values.mean()),
    "min": lambda values: float(values.min()),
}
STATE_FORMAT = "neatnav-evolve-state"
STATE_VERSION = 1


class EvolveStateError(ValueError):
    """A saved search state that cannot be continued (the message names the source and the field)."""


@dataclass
class EvolveResult:
    """What `evolve` returns: the all-time best genome and fitness, the population, one row per generation.

    `generation` is the last finished generation and `solved` whether the search stopped on the fitness
    threshold. `state_dict()` / `from_state()` are its JSON form (what `Checkpointer` writes, no pickle):
    `evolve(..., resume=result)` continues the search from it exactly.
    """

    best: Any  # neatgru_controller Genome
    best_fitness: float
    best_generation: int  # 1-based generation in which `best` was evaluated
    population: Any  # the neatgru_controller Population, ready for more ask() / tell()
    rows: list[dict[str, Any]] = field(default_factory=list)
    generation: int = 0
    solved: bool = False

    def state_dict(self) -> dict[str, Any]:
        """Everything `evolve(resume=...)` needs, as JSON data (floats exact, the RNG included)."""
        from neatgru_controller.formats import genome_to_dict

        return {
            "format": STATE_FORMAT,
            "version": STATE_VERSION,
            "generation": self.generation,
            "solved": self.solved,
            "best": None if self.best is None else genome_to_dict(self.best),
            "best_fitness": self.best_fitness if math.isfinite(self.best_fitness) else None,
            "best_generation": self.best_generation,
            "rows": [dict(row) for row in self.rows],
            "population": self.population.state_dict(),
        }

    @classmethod
    def from_state(cls, state: Any, source: str = "<evolve state>") -> EvolveResult:
        """The inverse of `state_dict()` (EvolveStateError naming `source` and the field on a bad state)."""
        from neatgru_controller.formats import genome_from_dict
        from neatgru_controller.population import Population

        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise EvolveStateError(f"{source}: field 'format' is not {STATE_FORMAT!r}")
        if state.get("version") != STATE_VERSION:
            raise EvolveStateError(
                f"{source}: field 'version' is {state.get('version')!r}, this neatnav reads {STATE_VERSION}"
            )
        try:
            generation = state["generation"]
            if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
                raise EvolveStateError(f"{source}: field 'generation' must be an integer >= 0")
            rows = state["rows"]
            if (
                not isinstance(rows, list)
                or len(rows) != generation
                or not all(isinstance(r, dict) for r in rows)
            ):
                raise EvolveStateError(f"{source}: field 'rows' must hold one object per generation")
            best = state["best"]
            fitness = state["best_fitness"]
            return cls(
                best=None if best is None else genome_from_dict(best, f"{source} field 'best'"),
                best_fitness=-math.inf if fitness is None else float(fitness),
                best_generation=int(state["best_generation"]),
                population=Population.from_state(state["population"], f"{source} field 'population'"),
                rows=[dict(row) for row in rows],
                generation=generation,
                solved=bool(state["solved"]),
            )
        except KeyError as exc:
            raise EvolveStateError(f"{source}: missing field {exc.args[0]!r}") from None
        except (TypeError, AttributeError) as exc:
            raise EvolveStateError(f"{source}: malformed state ({exc!s:.200})") from None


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


def _stop_rule(
    fitness_threshold: float | None,
    fitness_criterion: str,
    no_fitness_termination: bool,
    generations: int | None,
) -> Callable[[np.ndarray], bool]:
    """Whether a generation's fitnesses end the search (neat-python's threshold rule); checks the options."""
    if fitness_criterion not in FITNESS_CRITERIA:
        raise ValueError(
            f"evolve: fitness_criterion must be one of {', '.join(FITNESS_CRITERIA)}, "
            f"got {fitness_criterion!r}"
        )
    if fitness_threshold is not None:
        ok = isinstance(fitness_threshold, numbers.Real) and not isinstance(fitness_threshold, bool)
        if not (ok and math.isfinite(fitness_threshold)):
            raise ValueError(f"evolve: fitness_threshold must be a finite number, got {fitness_threshold!r}")
    if generations is None and (fitness_threshold is None or no_fitness_termination):
        raise ValueError("evolve: give generations, or a fitness_threshold to stop at")
    if fitness_threshold is None or no_fitness_termination:
        return lambda values: False
    criterion, threshold = FITNESS_CRITERIA[fitness_criterion], float(fitness_threshold)
    return lambda values: criterion(values) >= threshold


def _resumed(resume: Any, config: Any, start: Any) -> EvolveResult:
    """A fresh EvolveResult continuing `resume` (its population; rows copied), checked against the options."""
    if not isinstance(resume, EvolveResult):
        raise TypeError(
            f"evolve: resume must be an EvolveResult (restore_checkpoint(path)), got {type(resume).__name__}"
        )
    if start is not None:
        raise ValueError("evolve: start cannot be given with resume (the population exists already)")
    if config is not None and _neat_config(config).to_dict() != resume.population.config.to_dict():
        raise ValueError("evolve: config differs from the resumed search's (it keeps its own configuration)")
    return EvolveResult(
        best=resume.best,
        best_fitness=resume.best_fitness,
        best_generation=resume.best_generation,
        population=resume.population,
        rows=[dict(row) for row in resume.rows],
        generation=resume.generation,
        solved=resume.solved,
    )


def evolve(
    fitness: Any,
    *,
    generations: int | None = None,
    seed: int = 0,
    config: Any = None,
    start: Any = None,
    reporters: Sequence[Any] = (),
    fitness_threshold: float | None = None,
    fitness_criterion: str = "max",
    no_fitness_termination: bool = False,
    resume: EvolveResult | None = None,
    progress: bool = False,
) -> EvolveResult:
    """Run up to `generations` generations of NEAT / NEAT-GRU on `fitness`; higher fitness is better.

    fitness: `f(genomes) -> fitnesses` (a list in the genomes' order), or neat-python's
    `f(genomes, config)` receiving (genome_id, genome) pairs and setting `genome.fitness`, or a `Task`.
    config: a `neatgru_controller.Config`, a preset name (default "ap_35") or a TOML file with a [neat]
    table; `pop_size` sets the population. start: the start genome (default: the bearing task's,
    15 inputs and 2 outputs; `start_genome(n_inputs, n_outputs)` for others). Deterministic given `seed`.
    fitness_threshold: stop after the first generation whose `fitness_criterion` ("max", "mean" or "min"
    of its fitnesses) is >= it (`result.solved`), unless `no_fitness_termination`; with a threshold,
    `generations` may be None (no limit). resume: an `EvolveResult` (e.g. `restore_checkpoint(path)`) to
    continue, up to generation `generations` in all; the result is identical to an uninterrupted search
    (its config, RNG and start are the saved ones; `seed` and `start` are not used).
    progress: add a `ProgressReporter` (a tqdm bar on a terminal, else one line per generation, stderr).
    Reporters with an `attach(generations, state)` method get it first (`state()` is the current
    EvolveResult: `Checkpointer` saves it); `checkpoint(generation)` is called after every generation.
    """
    from neatgru_controller.population import Population

    if generations is not None and (
        isinstance(generations, bool) or not isinstance(generations, int) or generations < 1
    ):
        raise ValueError(f"evolve: generations must be an integer >= 1, got {generations!r}")
    solved = _stop_rule(fitness_threshold, fitness_criterion, no_fitness_termination, generations)
    if resume is not None:
        result = _resumed(resume, config, start)
        population = result.population
    else:
        neat = _neat_config(config)
        if start is None and hasattr(fitness, "trials") and hasattr(fitness, "experiment"):  # a Task
            from evolution_manager.experiment.registry import get_experiment

            start = get_experiment(
                fitness.experiment
            ).start_genome()  # the experiment's (facts §1 for the paper)
        population = Population(neat, int(seed), start=start)
        result = EvolveResult(best=None, best_fitness=-np.inf, best_generation=0, population=population)
    evaluate = _fitness_caller(fitness, population.config)
    reporters = list(reporters)
    if progress:
        from evolution_manager.run.reporters import ProgressReporter

        reporters.append(ProgressReporter())
    for reporter in reporters:
        if callable(getattr(reporter, "attach", None)):
            reporter.attach(generations, lambda: result)
    for reporter in reporters:
        reporter.event(result.generation, "resume" if resume is not None else "start")
    try:
        while generations is None or result.generation < generations:
            generation = result.generation + 1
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
            result.generation = generation
            result.solved = solved(values)
            for reporter in reporters:
                reporter.generation(row)
            for reporter in reporters:
                reporter.checkpoint(generation)
            if result.solved:
                for reporter in reporters:
                    reporter.event(generation, "solved")
                break
        for reporter in reporters:
            reporter.event(result.generation, "finish")
    finally:
        for reporter in reporters:
            reporter.close()
    return result
