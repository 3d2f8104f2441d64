"""One evolutionary run: the generation loop, test evaluations, checkpoints and exact resume.

Run directory (all files are plain text, JSON, TOML, CSV, NPZ or MCAP; none is pickled):
- `config.toml`: the resolved configuration (`[run]`, `[neat]`);
- `generations.csv`: one row per generation (fitness columns first, then timing);
- `test_evals.csv`: one row per genome tested on the test set (bearing only);
- `genomes/best.json` + `best.genome` (all-time best, original format too) and `genomes/tested/`;
- `checkpoints/gen_GGGGGG.json` (+ `.npz`): Population state (RNG included) and loop state;
- `runlog.mcap`: the MCAP run log (see runlog.py);
- `DONE`: written when the last generation is finished.
A killed run resumes from its newest checkpoint: rows after it are dropped, the same generations are
recomputed, and the results are identical to an uninterrupted run (nothing depends on wall time).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from evolution_manager.evaluation.evaluator import Evaluator, make_evaluator
from evolution_manager.experiment.tasks import (
    Task,
    TrialSet,
    default_test_envs_dir,
    ibug_metrics,
    load_test_set,
    make_task,
)
from evolution_manager.run import population_adapter as popa
from evolution_manager.run.checkpoint import load_latest_checkpoint, save_checkpoint
from evolution_manager.run.config import RunConfig
from evolution_manager.run.csvlog import CsvLog, rewrite, truncated_text
from evolution_manager.run.runlog import RunLog

GENERATION_COLUMNS = [
    "generation",
    "best",
    "mean",
    "median",
    "min",
    "best_genome_id",
    "max_successes",
    "mean_successes",
    "solved",
    "species",
    "mean_nodes",
    "mean_hidden_nodes",
    "mean_gru_nodes",
    "mean_connections",
    "eval_s",
    "robot_steps",
    "robot_steps_per_s",
    "generation_s",
]
FITNESS_COLUMNS = GENERATION_COLUMNS[: GENERATION_COLUMNS.index("eval_s")]  # identical after a resume
TEST_COLUMNS = [
    "generation",
    "label",
    "source_generation",
    "rank",
    "genome_id",
    "train_fitness",
    "finishes",
    "n_envs",
    "success_rate",
    "traj_astar_mean",
    "traj_astar_median",
    "mean_fitness",
    "crashes",
    "genome_file",
]
TOPS_KEPT = (3, 2, 1)  # test picks: top 3 of this generation, top 2 of the previous, top 1 two back


class RunDirError(ValueError):
    """A run directory that cannot be started or resumed (message names the file and problem)."""


@dataclass
class Hooks:
    """Factories the loop uses; tests swap in small fakes."""

    new_population: Callable[[RunConfig], Any] = popa.new_population
    restore_population: Callable[[RunConfig, dict[str, Any]], Any] = popa.restore_population
    make_task: Callable[[RunConfig], Any] = field(default=lambda c: task_for(c))
    resolve_neat: Callable[[RunConfig], dict[str, Any]] = popa.resolve_neat_params
    encode_genome: Callable[[Any], dict[str, Any]] | None = None
    decode_genome: Callable[[dict[str, Any]], Any] | None = None
    write_genome: Callable[[Any, Path], Any] | None = None


def task_for(config: RunConfig) -> Task:
    return make_task(
        config.experiment,
        config.seed,
        aggregation=config.aggregation,
        n_trials=config.trials or None,
        time_limit_s=config.time_limit_s or None,
    )


@dataclass
class LoopState:
    """Everything besides the Population that a resume needs (all JSON-able)."""

    generation: int = 0  # last finished generation
    # newest last; each entry lists [generation, rank, fitness, genome dict] of that generation's tops
    recent_tops: list[list[list[Any]]] = field(default_factory=list)
    best: list[Any] | None = None  # [generation, fitness, genome dict]
    tested_best_generation: int | None = None
    elapsed_s: float = 0.0


# ---- entry points ---------------------------------------------------------------------------------------
def start_run(
    config: RunConfig,
    out_dir: Path,
    *,
    hooks: Hooks | None = None,
    progress: TextIO | None = None,
    stop_after: int | None = None,
) -> Path:
    """Create `out_dir` and run. Refuses a directory that already holds files (use resume)."""
    hooks = hooks or Hooks()
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()):
        raise RunDirError(f"{out_dir}: directory is not empty (resume it with --resume {out_dir})")
    config.validate("command line")
    config.neat = hooks.resolve_neat(config)
    run = Evolution(config, out_dir, hooks, progress)
    run.begin_fresh()  # builds the population before anything is written: a bad config leaves no dir
    out_dir.mkdir(parents=True, exist_ok=True)
    config.save(out_dir / "config.toml")
    return run.loop(stop_after)


def resume_run(
    out_dir: Path,
    *,
    hooks: Hooks | None = None,
    progress: TextIO | None = None,
    backend: str | None = None,
    workers: int | None = None,
    stop_after: int | None = None,
) -> Path:
    """Continue a killed run from its newest checkpoint (validates everything before touching files)."""
    hooks = hooks or Hooks()
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise FileNotFoundError(f"{out_dir}: run directory does not exist")
    config = RunConfig.load(out_dir / "config.toml")
    if backend:
        config.backend = backend
    if workers is not None:
        config.workers = workers
    run = Evolution(config, out_dir, hooks, progress)
    run.begin_resume()
    return run.loop(stop_after)


# ---- the loop -------------------------------------------------------------------------------------------
class Evolution:
    def __init__(self, config: RunConfig, out_dir: Path, hooks: Hooks, progress: TextIO | None) -> None:
        self.config = config
        self.dir = out_dir
        self.hooks = hooks
        self.progress = progress if progress is not None else sys.stderr
        self.task = hooks.make_task(config)
        self.state = LoopState()
        self.population: Any = None
        self.runlog = RunLog(out_dir / "runlog.mcap")
        self._test_set: TrialSet | None = None
        self._evaluator: Evaluator | None = None
        self._session_start = time.perf_counter()
        self._session_generations = 0

    # genome (de)serialisation: neatnav genome JSON unless a hook replaces it
    def _encode(self, genome: Any) -> dict[str, Any]:
        if self.hooks.encode_genome:
            return self.hooks.encode_genome(genome)
        from evolution_manager.run.genome_codec import genome_to_dict

        return genome_to_dict(genome)

    def _decode(self, data: dict[str, Any]) -> Any:
        if self.hooks.decode_genome:
            return self.hooks.decode_genome(data)
        from evolution_manager.run.genome_codec import genome_from_dict

        return genome_from_dict(data, source=f"{self.dir}/checkpoints")

    def _write_genome(self, genome: Any, stem: Path) -> None:
        if self.hooks.write_genome:
            self.hooks.write_genome(genome, stem)
            return
        from evolution_manager.run.genome_codec import write_genome_files

        write_genome_files(genome, stem)

    def _check_test_envs(self) -> None:
        """Fail at the start, not at generation 25, when the test environments are missing."""
        if self._tests_enabled and not self.test_envs_dir.is_dir():
            raise FileNotFoundError(
                f"test environments: directory {self.test_envs_dir} does not exist "
                "(give --test-envs DIR, or --test-envs none to skip test evaluations)"
            )

    @property
    def test_envs_dir(self) -> Path:
        return Path(self.config.test_envs) if self.config.test_envs else default_test_envs_dir()

    def begin_fresh(self) -> None:
        self._check_test_envs()
        self.population = self.hooks.new_population(self.config)
        self.runlog.add("/neatnav/event", {"generation": 0, "event": "start"})

    def begin_resume(self) -> None:
        self._check_test_envs()
        digest = self.config.digest()
        found = load_latest_checkpoint(self.dir, digest)
        generation = found[0] if found else 0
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
                loop = LoopState(**state["loop"])
            except (KeyError, TypeError) as exc:
                raise RunDirError(f"{self.dir}/checkpoints: incompatible checkpoint state ({exc})") from None
        else:
            population, loop = self.hooks.new_population(self.config), LoopState()
        if (self.dir / "DONE").exists() and loop.generation >= self.config.generations:
            self.population, self.state = population, loop
            return
        rewrite(self.dir / "generations.csv", generations_text)
        if tests_text:
            rewrite(self.dir / "test_evals.csv", tests_text)
        runlog.truncate_after(generation)
        runlog.add("/neatnav/event", {"generation": generation, "event": "resume"})
        self.runlog, self.population, self.state = runlog, population, loop
        print(f"neatnav evolve: resuming {self.dir} after generation {generation}", file=self.progress)

    def loop(self, stop_after: int | None = None) -> Path:
        """Run the remaining generations; `stop_after` (tests) stops early after that generation."""
        config = self.config
        if self.state.generation >= config.generations:
            print(
                f"neatnav evolve: {self.dir} is already complete ({config.generations} generations)",
                file=self.progress,
            )
            return self.dir
        gens = CsvLog(self.dir / "generations.csv", GENERATION_COLUMNS)
        tests = CsvLog(self.dir / "test_evals.csv", TEST_COLUMNS) if self._tests_enabled else None
        try:
            self._evaluator = make_evaluator(config.backend, config.workers or None)
            while self.state.generation < config.generations:
                generation = self.state.generation + 1
                self._one_generation(generation, gens, tests)
                if generation % config.checkpoint_every == 0 and generation < config.generations:
                    self._checkpoint(gens, tests)
                if stop_after is not None and generation >= stop_after:
                    return self.dir
            self.runlog.add("/neatnav/event", {"generation": self.state.generation, "event": "finish"})
            self._checkpoint(gens, tests)
            (self.dir / "DONE").write_text(f"{self.state.generation}\n")
        finally:
            gens.close()
            if tests:
                tests.close()
            if self._evaluator is not None:
                self._evaluator.close()
        return self.dir

    @property
    def _tests_enabled(self) -> bool:
        return self.config.experiment == "bearing" and self.config.test_envs.lower() != "none"

    def _one_generation(self, generation: int, gens: CsvLog, tests: CsvLog | None) -> None:
        started = time.perf_counter()
        genomes = list(self.population.ask())
        assert self._evaluator is not None
        fitness = np.asarray(self._evaluator.evaluate(genomes, self.task, generation), dtype=np.float64)
        info = self._evaluator.last
        order = np.argsort(-fitness, kind="stable")  # ties keep population order: deterministic
        # Record the evaluated genomes (and their species count) before tell() breeds the next generation.
        self._remember(generation, genomes, fitness, order)
        row = self._generation_row(generation, genomes, fitness, order, info)
        self.population.tell(fitness)
        if tests is not None and generation % self.config.test_every == 0:
            self._test_evaluation(generation, tests)
        row["generation_s"] = time.perf_counter() - started
        gens.write(row)
        self.runlog.add(
            "/neatnav/generation",
            {
                "generation": generation,
                "best": row["best"],
                "mean": row["mean"],
                "species": row["species"],
                "mean_nodes": row["mean_nodes"],
                "mean_gru_nodes": row["mean_gru_nodes"],
                "eval_s": row["eval_s"],
                "robot_steps_per_s": row["robot_steps_per_s"],
            },
        )
        self.state.generation = generation
        self.state.elapsed_s += row["generation_s"]
        self._session_generations += 1
        self._print_progress(row)

    def _remember(self, generation: int, genomes: list[Any], fitness: np.ndarray, order: np.ndarray) -> None:
        tops = [
            [generation, rank + 1, float(fitness[i]), self._encode(genomes[i])]
            for rank, i in enumerate(order[: TOPS_KEPT[0]])
        ]
        self.state.recent_tops = (self.state.recent_tops + [tops])[-len(TOPS_KEPT) :]
        champion = int(order[0])
        # Only a strictly higher aggregate replaces the all-time best (facts §7).
        if self.state.best is None or float(fitness[champion]) > float(self.state.best[1]):
            self.state.best = [generation, float(fitness[champion]), self._encode(genomes[champion])]
            self._write_genome(genomes[champion], self.dir / "genomes" / "best")

    def _generation_row(
        self, generation: int, genomes: list[Any], fitness: np.ndarray, order: np.ndarray, info: Any
    ) -> dict[str, Any]:
        successes = info.outcomes.success.sum(axis=1) if info is not None else np.zeros(len(genomes))
        n_trials = info.outcomes.success.shape[1] if info is not None else 0
        sizes = _genome_sizes(genomes)
        return {
            "generation": generation,
            "best": float(fitness[order[0]]),
            "mean": float(fitness.mean()),
            "median": float(np.median(fitness)),
            "min": float(fitness.min()),
            "best_genome_id": getattr(genomes[int(order[0])], "id", int(order[0])),
            "max_successes": int(successes.max()),
            "mean_successes": float(successes.mean()),
            "solved": int(n_trials > 0 and bool((successes == n_trials).any())),
            "species": popa.species_count(self.population),
            **sizes,
            "eval_s": float(info.seconds) if info else 0.0,
            "robot_steps": int(info.robot_steps) if info else 0,
            "robot_steps_per_s": float(info.robot_steps_per_s) if info else 0.0,
        }

    # ---- test-set evaluation ------------------------------------------------------------------------------
    def _test_picks(self, generation: int) -> list[tuple[str, int, int, float, dict[str, Any]]]:
        """(label, source generation, rank, train fitness, genome dict) per genome to test."""
        picks = []
        for back, count in enumerate(TOPS_KEPT):
            index = len(self.state.recent_tops) - 1 - back
            if index < 0:
                break
            for gen, rank, fit, genome in self.state.recent_tops[index][:count]:
                picks.append((f"g{gen}_r{rank}", int(gen), int(rank), float(fit), genome))
        best = self.state.best
        if best is not None and best[0] != self.state.tested_best_generation:
            picked = {(p[1], p[2]) for p in picks}
            if (best[0], 1) not in picked:  # the all-time best may already be this or a recent top
                picks.append((f"best_g{best[0]}", int(best[0]), 1, float(best[1]), best[2]))
            self.state.tested_best_generation = int(best[0])
        return picks

    def test_set(self) -> TrialSet:
        if self._test_set is None:
            self._test_set = load_test_set(self.test_envs_dir, self.config.test_limit or None)
        return self._test_set

    def _test_evaluation(self, generation: int, tests: CsvLog) -> None:
        picks = self._test_picks(generation)
        if not picks:
            return
        trials = self.test_set()
        genomes = [self._decode(p[4]) for p in picks]
        assert self._evaluator is not None
        started = time.perf_counter()
        from evolution_manager.experiment.tasks import BEARING_TICKS, TEST_RADIUS_M

        # The test protocol is fixed (1 m radius, 300 s) whatever the training time limit is.
        outcomes = self._evaluator.run(
            genomes, self.task, trials, success_radius_m=TEST_RADIUS_M, time_limit_ticks=BEARING_TICKS
        )
        metrics = ibug_metrics(outcomes, trials)
        for i, (label, source_gen, rank, fit, _) in enumerate(picks):
            stem = self.dir / "genomes" / "tested" / label
            self._write_genome(genomes[i], stem)
            row = {
                "generation": generation,
                "label": label,
                "source_generation": source_gen,
                "rank": rank,
                "genome_id": getattr(genomes[i], "id", -1),
                "train_fitness": fit,
                "finishes": int(metrics["finishes"][i]),
                "n_envs": trials.n_trials,
                "success_rate": float(metrics["success_rate"][i]),
                "traj_astar_mean": float(metrics["traj_astar_mean"][i]),
                "traj_astar_median": float(metrics["traj_astar_median"][i]),
                "mean_fitness": float(metrics["mean_fitness"][i]),
                "crashes": int(metrics["crashes"][i]),
                "genome_file": f"genomes/tested/{label}.json",
            }
            tests.write(row)
            self.runlog.add(
                "/neatnav/test_eval",
                {
                    k: row[k]
                    for k in ("generation", "label", "success_rate", "traj_astar_mean", "traj_astar_median")
                },
            )
        print(
            f"  test @ gen {generation}: {len(picks)} genomes x {trials.n_trials} envs in "
            f"{time.perf_counter() - started:.1f} s; best success "
            f"{100 * float(metrics['success_rate'].max()):.1f} %",
            file=self.progress,
        )

    # ---- checkpoint and progress ---------------------------------------------------------------------------
    def _checkpoint(self, gens: CsvLog, tests: CsvLog | None) -> None:
        gens.sync()
        if tests:
            tests.sync()
        state = {"population": popa.population_state(self.population), "loop": vars(self.state).copy()}
        save_checkpoint(self.dir, self.state.generation, self.config.digest(), state)
        self.runlog.flush()

    def _print_progress(self, row: dict[str, Any]) -> None:
        remaining = self.config.generations - self.state.generation
        per_gen = (time.perf_counter() - self._session_start) / max(1, self._session_generations)
        print(
            f"gen {row['generation']}/{self.config.generations}  best {row['best']:.4g}  "
            f"mean {row['mean']:.4g}  species {row['species']}  "
            f"{row['robot_steps_per_s']:.3g} robot-steps/s  {row['generation_s']:.2f} s/gen  "
            f"ETA {_duration(remaining * per_gen)}",
            file=self.progress,
            flush=True,
        )


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m" if hours else f"{minutes}m{secs:02d}s"


def _genome_sizes(genomes: list[Any]) -> dict[str, float]:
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
