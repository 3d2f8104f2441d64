"""One evolutionary run: the generation loop, test evaluations, checkpoints and exact resume.

Run directory (all files are plain text, JSON, TOML, CSV, NPZ or MCAP; none is pickled):
- `config.toml`: the resolved configuration (`[run]`, `[neat]`);
- `generations.csv`: one row per generation (fitness columns first, then timing);
- `test_evals.csv`: one row per genome tested on the test set (bearing only);
- `genomes/best.json` + `best.genome` (all-time best, original format too) and `genomes/tested/`;
- `checkpoints/gen_GGGGGG.json` (+ `.npz`): Population state (RNG included) and loop state;
- `runlog.mcap`: the MCAP run log (see runlog.py);
- `DONE`: written when the last generation is finished.
The loop computes each generation's row and test rows; reporters (run.reporters) write them out.
A killed run resumes from its newest checkpoint: rows after it are dropped, the same generations are
recomputed, and the results are identical to an uninterrupted run (nothing depends on wall time).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol, TextIO

import numpy as np
from neatgru_controller.genome import Genome

from evolution_manager.evaluation.evaluator import Evaluation, Evaluator, make_evaluator
from evolution_manager.evaluation.objective import make_objective
from evolution_manager.experiment.registry import get_experiment
from evolution_manager.experiment.tasks import (
    BEARING_TICKS,
    TEST_RADIUS_M,
    Task,
    TrialSet,
    default_test_envs_dir,
    ibug_metrics,
    load_test_set,
    make_task,
)
from evolution_manager.run import population_adapter as popa
from evolution_manager.run.atomic import atomic_write_text
from evolution_manager.run.checkpoint import check_loop_state, load_latest_checkpoint
from evolution_manager.run.config import RunConfig
from evolution_manager.run.csvlog import rewrite, truncated_text
from evolution_manager.run.genome_codec import genome_from_dict, genome_to_dict, write_genome_files
from evolution_manager.run.reporters import (
    CheckpointReporter,
    CsvReporter,
    Reporter,
    RunLogReporter,
    StdoutReporter,
)
from evolution_manager.run.rows import FITNESS_COLUMNS as FITNESS_COLUMNS  # re-exported (tests, callers)
from evolution_manager.run.rows import GENERATION_COLUMNS, TEST_COLUMNS, GenerationRow, TestRow
from evolution_manager.run.rundir import (
    RunDirError,
    check_new_run_dir,
    create_run_dir,
    lock_run_dir,
    refuse_links,
    remove_stale_temporaries,
)
from evolution_manager.run.runlog import RunLog
from evolution_manager.run.stopping import RunStopped, stop_on_signals, stop_requested

WARM_UP_TICKS = 3  # ticks of the warm-up episodes: tick 1, then the controllers act (see _warm_up)
TOPS_KEPT = (3, 2, 1)  # test picks: top 3 of this generation, top 2 of the previous, top 1 two back


class Search(Protocol):
    """The ask/tell search the loop drives (neatgru_controller.population.Population; a toy in tests)."""

    def ask(self) -> Sequence[Genome]:
        """The genomes of the next generation."""
        ...

    def tell(self, fitness: np.ndarray) -> None:
        """Their fitness (float64 [n], in ask order): breed the generation after."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything a resume needs (JSON-able, arrays allowed), RNG included."""
        ...


@dataclass
class Hooks:
    """Factories the loop uses; tests swap in small fakes."""

    new_population: Callable[[RunConfig], Search] = popa.new_population
    restore_population: Callable[[RunConfig, dict[str, Any]], Search] = popa.restore_population
    make_task: Callable[[RunConfig], Task] = field(default=lambda c: task_for(c))
    # the run's settings resolved (NEAT parameters, population, generations, ...): a resolved copy
    resolve: Callable[[RunConfig], RunConfig] = popa.resolve_run_settings


@dataclass(frozen=True)
class TestPick:
    """One genome chosen for a test-set evaluation."""

    __test__ = False  # not a pytest test class

    label: str  # file stem under genomes/tested/, e.g. g25_r1 or best_g17
    source_generation: int  # the generation it was evaluated in
    rank: int  # its rank in that generation (1 = best)
    train_fitness: float
    genome: dict[str, Any]  # neatnav genome JSON


def task_for(config: RunConfig) -> Task:
    """The experiment's task with the run's trials, time limit and aggregation."""
    return make_task(
        config.experiment,
        config.seed,
        aggregation=config.aggregation,
        n_trials=config.trials,
        time_limit_s=config.time_limit_s,
        controller=config.controller,
    )


def top_pick(generation: int, rank: int, fitness: float, genome: dict[str, Any]) -> TestPick:
    """A generation's rank-th genome as a test pick (label gG_rR)."""
    return TestPick(f"g{generation}_r{rank}", int(generation), int(rank), float(fitness), genome)


def best_pick(generation: int, fitness: float, genome: dict[str, Any]) -> TestPick:
    """The all-time best genome (found in `generation`) as a test pick (label best_gG)."""
    return TestPick(f"best_g{generation}", int(generation), 1, float(fitness), genome)


@dataclass
class LoopState:
    """Everything besides the Population that a resume needs; `to_state()` is its JSON-able form."""

    generation: int = 0  # last finished generation
    recent_tops: list[list[TestPick]] = field(default_factory=list)  # newest last; each generation's tops
    best: TestPick | None = None  # the all-time best
    tested_best_generation: int | None = None
    elapsed_s: float = 0.0

    def to_state(self) -> dict[str, Any]:
        """The checkpoint's `loop` object: tops as [generation, rank, fitness, genome], best as
        [generation, fitness, genome] (the format of every checkpoint so far)."""
        return {
            "generation": self.generation,
            "recent_tops": [
                [[p.source_generation, p.rank, p.train_fitness, p.genome] for p in tops]
                for tops in self.recent_tops
            ],
            "best": None
            if self.best is None
            else [self.best.source_generation, self.best.train_fitness, self.best.genome],
            "tested_best_generation": self.tested_best_generation,
            "elapsed_s": self.elapsed_s,
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> LoopState:
        """The inverse of `to_state` (KeyError / TypeError / ValueError on a malformed state)."""
        values = dict(state)
        values["recent_tops"] = [[top_pick(*top) for top in tops] for tops in values.get("recent_tops", [])]
        best = values.get("best")
        values["best"] = None if best is None else best_pick(*best)
        return cls(**values)


# ---- entry points ---------------------------------------------------------------------------------------
def start_run(
    config: RunConfig,
    out_dir: Path,
    *,
    hooks: Hooks | None = None,
    progress: TextIO | None = None,
    stop_after: int | None = None,
    reporters: Sequence[Reporter] = (),
) -> Path:
    """Create `out_dir` and run. Refuses a directory that already holds files (use resume).

    `reporters`: more outputs of your own (`run.reporters.Reporter`), called after the run's files are
    written for the same step (its CSV rows, run log and checkpoint come first).
    """
    hooks = hooks or Hooks()
    out_dir = Path(out_dir)
    check_new_run_dir(out_dir)  # not empty: RunDirBusyError naming a live writer, else a plain refusal
    config = hooks.resolve(config.validate("command line"))
    run = Evolution(config, out_dir, hooks, progress, reporters)
    run.begin_fresh()  # builds the population before anything is written: a bad config leaves no dir

    def first_files(tmp: Path) -> None:  # written in a hidden sibling, renamed to out_dir when complete
        config.save(tmp / "config.toml")
        atomic_write_text(tmp / "generations.csv", ",".join(GENERATION_COLUMNS) + "\r\n")

    with create_run_dir(out_dir, first_files), stop_on_signals():  # one writer, for the run's life
        for reporter in reporters:
            reporter.event(0, "start")
        return run.loop(stop_after)


def resume_run(out_dir: Path, **options: Any) -> Path:
    """`_resume_run` under the run directory's lock (one writer; stale temporary files removed first).

    Options: hooks, progress, backend, workers, stop_after, generations, reporters (see `_resume_run`).
    """
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise FileNotFoundError(f"{out_dir}: run directory does not exist")
    refuse_links(out_dir)  # a planted link is refused, never followed (the lock is opened O_NOFOLLOW)
    with lock_run_dir(out_dir), stop_on_signals():
        remove_stale_temporaries(out_dir)
        return _resume_run(out_dir, **options)


def _resume_run(
    out_dir: Path,
    *,
    hooks: Hooks | None = None,
    progress: TextIO | None = None,
    backend: str | None = None,
    workers: int | None = None,
    stop_after: int | None = None,
    generations: int | None = None,
    reporters: Sequence[Reporter] = (),
) -> Path:
    """Continue a killed run from its newest checkpoint (validates everything before touching files).

    `generations` above the run's own extends it (a finished run too): the generation count is not in
    the config digest and nothing before the last generation depends on it, so the extended run is
    identical to one that asked for that many generations from the start.
    """
    hooks = hooks or Hooks()
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise FileNotFoundError(f"{out_dir}: run directory does not exist")
    config = RunConfig.load(out_dir / "config.toml")
    if backend:
        config = replace(config, backend=backend)
    if workers is not None:
        config = replace(config, workers=workers or None)  # 0: all cores
    planned = config.planned_generations
    if generations is not None and generations != planned:
        if generations < planned:
            raise RunDirError(
                f"{out_dir}: the run plans {planned} generations; --generations {generations} "
                "cannot shorten it"
            )
        config = extend_generations(config, generations)
    run = Evolution(config, out_dir, hooks, progress, reporters)
    run.begin_resume()
    if config.planned_generations != planned:  # validated: now record the new length
        config.save(out_dir / "config.toml")
        (out_dir / "DONE").unlink(missing_ok=True)
        RunLogReporter(run.runlog).event(run.state.generation, f"extend to {generations}")
        run.out.say(f"neatnav evolve: {out_dir}: extended from {planned} to {generations} generations")
    return run.loop(stop_after)


def extend_generations(config: RunConfig, generations: int) -> RunConfig:
    """`config` with the generation count (and its NEAT alias num_gens) set to `generations`."""
    neat = {**config.neat, "num_gens": int(generations)} if "num_gens" in config.neat else dict(config.neat)
    reason = "option --generations (extension of the run)"
    sources = {
        k: reason if k in ("run.generations", "neat.num_gens") else v for k, v in config.sources.items()
    }
    return replace(config, generations=int(generations), neat=neat, sources=sources)


# ---- the loop -------------------------------------------------------------------------------------------
class Evolution:
    """The generation loop of one run directory (see `start_run` / `resume_run`)."""

    def __init__(
        self,
        config: RunConfig,
        out_dir: Path,
        hooks: Hooks,
        progress: TextIO | None,
        reporters: Sequence[Reporter] = (),
    ) -> None:
        self.config = config
        self.dir = out_dir
        self.hooks = hooks
        stream = progress if progress is not None else sys.stderr
        self.out = StdoutReporter(stream, out_dir, config.planned_generations)
        self.task = hooks.make_task(config)
        self.state = LoopState()
        self.population: Search | None = None
        self.runlog = RunLog(out_dir / "runlog.mcap")
        self._test_set: TrialSet | None = None
        self._evaluator: Evaluator | None = None
        self.objective = make_objective(config.objective)  # what the search is told, from each Evaluation
        self._reporters: list[Reporter] = []
        self._user_reporters = list(reporters)

    def _check_test_envs(self) -> None:
        """Fail at the start, not at generation 25, when the test environments are missing."""
        if self._tests_enabled and not self.test_envs_dir.is_dir():
            raise FileNotFoundError(
                f"test environments: directory {self.test_envs_dir} does not exist "
                "(give --test-envs DIR, or --test-envs none to skip test evaluations)"
            )
        if self._tests_enabled:
            self.test_set()  # loads (and validates) every file now: an empty dir or a bad maze fails here

    @property
    def test_envs_dir(self) -> Path:
        """The test environments directory (config test_envs, else kim209 from ../shared)."""
        return Path(self.config.test_envs) if self.config.test_envs else default_test_envs_dir()

    def begin_fresh(self) -> None:
        """Build the first population (nothing is written yet)."""
        self._check_test_envs()
        self.population = self.hooks.new_population(self.config)
        RunLogReporter(self.runlog).event(0, "start")

    def begin_resume(self) -> None:
        """Load the newest checkpoint and cut every file back to it (validating all before rewriting)."""
        self._check_test_envs()
        digest = self.config.digest()
        found = load_latest_checkpoint(self.dir, digest, say=self.out.say)
        generation = found[0] if found else 0
        if found:  # every loop field against the checkpoint and config.toml, before any file is touched
            where = f"{self.dir}/checkpoints"
            check_loop_state(found[1].get("loop"), generation, self.config.planned_generations, where)
        # Validate every file first; only then rewrite anything (a corrupt run dir stays untouched).
        generations_text = truncated_text(
            self.dir / "generations.csv", GENERATION_COLUMNS, generation, required=generation
        )
        tests_text = truncated_text(self.dir / "test_evals.csv", TEST_COLUMNS, generation, required=None)
        runlog = RunLog.load(self.dir / "runlog.mcap")
        if found:
            state = found[1]
            try:
                population = self.hooks.restore_population(self.config, state["population"])
                loop = LoopState.from_state(state["loop"])
                self.objective.load_state_dict(state.get("objective", {}))
            except (KeyError, TypeError, ValueError, IndexError, AttributeError, RecursionError) as exc:
                problem = f"incompatible checkpoint state ({exc!s:.200})"
                raise RunDirError(f"{self.dir}/checkpoints: {problem}") from None
        else:
            population, loop = self.hooks.new_population(self.config), LoopState()
        if (self.dir / "DONE").exists() and loop.generation >= self.config.planned_generations:
            self.population, self.state = population, loop
            return
        rewrite(self.dir / "generations.csv", generations_text)
        if tests_text:
            rewrite(self.dir / "test_evals.csv", tests_text)
        runlog.truncate_after(generation)
        self.runlog, self.population, self.state = runlog, population, loop
        RunLogReporter(runlog).event(generation, "resume")
        self.out.event(generation, "resume")
        for reporter in self._user_reporters:
            reporter.event(generation, "resume")

    def _make_reporters(self) -> list[Reporter]:
        """CSV rows, then the run log, then checkpoints, then progress (the order of a checkpoint).

        Every file is written before the checkpoint that points past it: a kill at any moment leaves
        the CSV files and the run log at least as far as the newest checkpoint (resume cuts them back).
        """
        return [
            CsvReporter(self.dir, GENERATION_COLUMNS, TEST_COLUMNS if self._tests_enabled else None),
            RunLogReporter(self.runlog),
            CheckpointReporter(self.dir, self.config.digest(), self._checkpoint_state),
            self.out,
            *self._user_reporters,
        ]

    def loop(self, stop_after: int | None = None) -> Path:
        """Run the remaining generations; `stop_after` (tests) stops early after that generation."""
        config = self.config
        if self.state.generation >= config.planned_generations:
            self.out.say(
                f"neatnav evolve: {self.dir} is already complete ({config.planned_generations} generations)"
            )
            return self.dir
        self._reporters = self._make_reporters()
        try:
            self._evaluator = make_evaluator(config.backend, config.workers)
            self._warm_up()
            while self.state.generation < config.planned_generations:
                generation = self.state.generation + 1
                self._one_generation(generation)
                if generation % config.checkpoint_every == 0 and generation < config.planned_generations:
                    self._checkpoint()
                if stop_after is not None and generation >= stop_after:
                    return self.dir
                if stop_requested() and generation < config.planned_generations:  # SIGINT / SIGTERM
                    self._checkpoint()
                    self.out.say(
                        f"neatnav evolve: stopped after generation {generation}; "
                        f"continue with --resume {self.dir}"
                    )
                    raise RunStopped(f"stopped after generation {generation}")
            for reporter in self._reporters:
                reporter.event(self.state.generation, "finish")
            self._checkpoint()
            (self.dir / "DONE").write_text(f"{self.state.generation}\n")
        finally:
            for reporter in self._reporters:
                reporter.close()
            if self._evaluator is not None:
                self._evaluator.close()
        return self.dir

    def _warm_up(self) -> None:
        """Compile (or load from numba's cache) the kernels before the first generation, so that its time
        (generation_s) and the ETA do not include the one-time compile: a few ticks of the next
        generation's batch run the same kernels. Episodes depend only on their inputs: nothing changes."""
        assert self.population is not None and self._evaluator is not None
        started = time.perf_counter()
        trials = self.task.trials(self.state.generation + 1)
        self._evaluator.run(list(self.population.ask()), self.task, trials, time_limit_ticks=WARM_UP_TICKS)
        self.out.say(
            f"neatnav evolve: kernels ready in {time.perf_counter() - started:.1f} s (compile or "
            "cache load, not counted in the generation times)"
        )

    @property
    def _tests_enabled(self) -> bool:
        return get_experiment(self.config.experiment).test_set and self.config.tests_wanted

    def _one_generation(self, generation: int) -> None:
        started = time.perf_counter()
        assert self.population is not None and self._evaluator is not None
        genomes = list(self.population.ask())
        evaluation = self._evaluator.evaluate(genomes, self.task, generation)
        # The objective plugs in after the evaluation (the task's fitness by default): backends never see it.
        evaluation = replace(evaluation, fitness=self.objective.scores(evaluation, genomes, generation))
        fitness = np.asarray(evaluation.fitness, dtype=np.float64)
        order = np.argsort(-fitness, kind="stable")  # ties keep population order: deterministic
        # Record the evaluated genomes (and their species count) before tell() breeds the next generation.
        self._remember(generation, genomes, fitness, order)
        species = popa.species_count(self.population)
        self.population.tell(fitness)
        if self._tests_enabled and generation % self.config.test_every == 0:
            self._test_evaluation(generation)
        seconds = time.perf_counter() - started
        row = generation_row(generation, genomes, evaluation, order, species, seconds)
        self.state.generation = generation
        self.state.elapsed_s += row.generation_s
        for reporter in self._reporters:
            reporter.generation(row)

    def _remember(
        self, generation: int, genomes: list[Genome], fitness: np.ndarray, order: np.ndarray
    ) -> None:
        tops = [
            top_pick(generation, rank + 1, float(fitness[i]), genome_to_dict(genomes[i]))
            for rank, i in enumerate(order[: TOPS_KEPT[0]])
        ]
        self.state.recent_tops = (self.state.recent_tops + [tops])[-len(TOPS_KEPT) :]
        champion = int(order[0])
        # Only a strictly higher aggregate replaces the all-time best (facts §7).
        if self.state.best is None or float(fitness[champion]) > self.state.best.train_fitness:
            self.state.best = best_pick(
                generation, float(fitness[champion]), genome_to_dict(genomes[champion])
            )
            write_genome_files(genomes[champion], self.dir / "genomes" / "best")

    # ---- test-set evaluation ------------------------------------------------------------------------------
    def _test_picks(self, generation: int) -> list[TestPick]:
        """The genomes to test: the recent tops (TOPS_KEPT), and the all-time best if not tested yet."""
        picks: list[TestPick] = []
        for back, count in enumerate(TOPS_KEPT):
            index = len(self.state.recent_tops) - 1 - back
            if index < 0:
                break
            picks += self.state.recent_tops[index][:count]
        best = self.state.best
        if best is not None and best.source_generation != self.state.tested_best_generation:
            picked = {(p.source_generation, p.rank) for p in picks}
            if (best.source_generation, 1) not in picked:  # the all-time best may be this or a recent top
                picks.append(best)
            self.state.tested_best_generation = best.source_generation
        return picks

    def test_set(self) -> TrialSet:
        """The test environments, loaded once."""
        if self._test_set is None:
            self._test_set = load_test_set(self.test_envs_dir, self.config.test_limit)
        return self._test_set

    def _test_evaluation(self, generation: int) -> None:
        picks = self._test_picks(generation)
        if not picks:
            return
        trials = self.test_set()
        genomes = [genome_from_dict(p.genome, source=f"{self.dir}/checkpoints") for p in picks]
        assert self._evaluator is not None
        started = time.perf_counter()
        # The test protocol is fixed (1 m radius, 300 s) whatever the training time limit is.
        outcomes = self._evaluator.run(
            genomes, self.task, trials, success_radius_m=TEST_RADIUS_M, time_limit_ticks=BEARING_TICKS
        )
        metrics = ibug_metrics(outcomes, trials)
        rows = []
        for i, pick in enumerate(picks):
            write_genome_files(genomes[i], self.dir / "genomes" / "tested" / pick.label)
            rows.append(
                TestRow(
                    generation=generation,
                    label=pick.label,
                    source_generation=pick.source_generation,
                    rank=pick.rank,
                    genome_id=getattr(genomes[i], "id", -1),
                    train_fitness=pick.train_fitness,
                    finishes=int(metrics["finishes"][i]),
                    n_envs=trials.n_trials,
                    success_rate=float(metrics["success_rate"][i]),
                    traj_astar_mean=float(metrics["traj_astar_mean"][i]),
                    traj_astar_median=float(metrics["traj_astar_median"][i]),
                    mean_fitness=float(metrics["mean_fitness"][i]),
                    crashes=int(metrics["crashes"][i]),
                    genome_file=f"genomes/tested/{pick.label}.json",
                )
            )
        seconds = time.perf_counter() - started
        for reporter in self._reporters:
            reporter.tested(generation, rows, seconds)

    # ---- checkpoint ----------------------------------------------------------------------------------------
    def _checkpoint_state(self) -> dict[str, Any]:
        objective = self.objective.state_dict()  # only an objective with state adds its key
        return {
            "population": popa.population_state(self.population),
            "loop": self.state.to_state(),
            **({"objective": objective} if objective else {}),
        }

    def _checkpoint(self) -> None:
        for reporter in self._reporters:
            reporter.checkpoint(self.state.generation)


def generation_row(
    generation: int,
    genomes: list[Genome],
    evaluation: Evaluation,
    order: np.ndarray,
    species: int,
    seconds: float,
) -> GenerationRow:
    """The generations.csv row of an evaluated generation (`order`: genomes by fitness, best first)."""
    fitness = evaluation.fitness
    successes = evaluation.successes
    n_trials = evaluation.outcomes.success.shape[1]
    return GenerationRow(
        generation=generation,
        best=float(fitness[order[0]]),
        mean=float(fitness.mean()),
        median=float(np.median(fitness)),
        min=float(fitness.min()),
        best_genome_id=getattr(genomes[int(order[0])], "id", int(order[0])),
        max_successes=int(successes.max()),
        mean_successes=float(successes.mean()),
        solved=int(n_trials > 0 and bool((successes == n_trials).any())),
        species=species,
        **_genome_sizes(genomes),
        eval_s=float(evaluation.seconds),
        robot_steps=int(evaluation.robot_steps),
        robot_steps_per_s=float(evaluation.robot_steps_per_s),
        generation_s=seconds,
    )


def _genome_sizes(genomes: Sequence[Genome]) -> dict[str, float]:
    nodes = [len(getattr(g, "nodes", [])) for g in genomes]
    hidden = [
        sum(1 for n in getattr(g, "nodes", []) if getattr(n.kind, "value", "") in ("hidden", "gru"))
        for g in genomes
    ]
    gru = [sum(1 for n in getattr(g, "nodes", []) if getattr(n.kind, "value", "") == "gru") for g in genomes]
    conns = [sum(1 for c in getattr(g, "connections", []) if c.enabled) for g in genomes]
    return {
        "mean_nodes": float(np.mean(nodes)),
        "mean_hidden_nodes": float(np.mean(hidden)),
        "mean_gru_nodes": float(np.mean(gru)),
        "mean_connections": float(np.mean(conns)),
    }
