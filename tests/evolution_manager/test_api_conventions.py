"""neat-python's conventions in `evolve`: the fitness threshold, checkpoints, the parallel evaluator and
the reporters' defaults (issue 23, "Library conventions people expect")."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from evolution_manager.api import EvolveStateError, evolve
from evolution_manager.checkpointer import Checkpointer, restore_checkpoint, save_checkpoint
from evolution_manager.evaluation.parallel import ParallelEvaluator, chunks
from evolution_manager.run.reporters import ProgressReporter, StdoutReporter
from evolution_manager.run.rows import GenerationRow
from neatgru_controller.config import PRESETS
from neatgru_controller.formats import genome_to_dict
from neatgru_controller.population import start_genome

SMALL = PRESETS["ap_39"].replace(pop_size=12)
TIMING = set(GenerationRow.columns_where("timing")) | {"robot_steps_per_s"}


def weight_sum(genome) -> float:
    return sum(c.weight for c in genome.connections if c.enabled)


def plain(genomes) -> list[float]:
    return [weight_sum(g) for g in genomes]


def eval_genome(genome, config) -> float:
    """A per-genome fitness (module level: spawned worker processes import it by name)."""
    return weight_sum(genome) * 0.5 + len(genome.connections) + config.pop_size * 1e-3


def search_rows(result) -> list[dict]:
    """The rows without their timing columns (what must be identical between two searches)."""
    return [{k: v for k, v in row.items() if k not in TIMING} for row in result.rows]


def run(fitness=plain, **options):
    return evolve(fitness, seed=3, config=SMALL, start=start_genome(2, 1), **options)


# ---- fitness threshold --------------------------------------------------------------------------------
def test_fitness_threshold_stops_at_the_first_generation_that_reaches_it() -> None:
    full = run(generations=12)
    bests = [row["best"] for row in full.rows]
    threshold = sorted(bests)[len(bests) // 2]  # reached somewhere in the middle of the run
    first = next(g for g, best in enumerate(bests, 1) if best >= threshold)
    stopped = run(generations=12, fitness_threshold=threshold)
    assert stopped.solved and stopped.generation == first == len(stopped.rows) < 12
    assert search_rows(stopped) == search_rows(full)[:first]  # the same search, cut short
    unlimited = run(fitness_threshold=threshold)  # generations=None: until the threshold
    assert search_rows(unlimited) == search_rows(stopped)
    ignored = run(generations=12, fitness_threshold=threshold, no_fitness_termination=True)
    assert not ignored.solved and search_rows(ignored) == search_rows(full)
    means = [row["mean"] for row in full.rows]
    by_mean = run(generations=12, fitness_threshold=max(means), fitness_criterion="mean")
    assert by_mean.generation == means.index(max(means)) + 1


def test_fitness_threshold_is_reported(capsys: pytest.CaptureFixture[str]) -> None:
    events: list[tuple[int, str]] = []

    class Events(StdoutReporter):
        def event(self, generation: int, name: str) -> None:
            events.append((generation, name))
            super().event(generation, name)

    result = run(generations=10, fitness_threshold=-1e9, reporters=[Events()])
    assert result.generation == 1 and events == [(0, "start"), (1, "solved"), (1, "finish")]
    assert "fitness threshold reached at generation 1 (best " in capsys.readouterr().out


def test_bad_threshold_options_are_one_line_errors() -> None:
    with pytest.raises(ValueError, match="give generations, or a fitness_threshold"):
        run()
    with pytest.raises(ValueError, match="give generations, or a fitness_threshold"):
        run(fitness_threshold=1.0, no_fitness_termination=True)
    with pytest.raises(ValueError, match="fitness_criterion must be one of max, mean, min"):
        run(generations=2, fitness_threshold=1.0, fitness_criterion="median")
    with pytest.raises(ValueError, match="fitness_threshold must be a finite number"):
        run(generations=2, fitness_threshold=float("nan"))


# ---- checkpoints --------------------------------------------------------------------------------------
def test_restored_checkpoint_continues_bit_for_bit(tmp_path: Path) -> None:
    whole = run(generations=7)
    saver = Checkpointer(3, time_interval_seconds=None, filename_prefix=tmp_path / "ck-")
    interrupted = run(generations=7, reporters=[saver])
    assert [p.name for p in saver.written] == ["ck-3.json", "ck-6.json", "ck-7.json"]  # and at the end
    assert search_rows(interrupted) == search_rows(whole)
    json.loads((tmp_path / "ck-3.json").read_text())  # plain JSON, nothing pickled

    restored = restore_checkpoint(tmp_path / "ck-3.json")
    assert restored.generation == 3 and len(restored.rows) == 3
    continued = evolve(plain, generations=7, resume=restored)
    assert search_rows(continued) == search_rows(whole)
    assert genome_to_dict(continued.best) == genome_to_dict(whole.best)
    assert (continued.best_fitness, continued.best_generation) == (whole.best_fitness, whole.best_generation)
    assert json.dumps(continued.population.state_dict()) == json.dumps(whole.population.state_dict())
    # neat-python's spelling, and a save of any result
    again = Checkpointer.restore_checkpoint(save_checkpoint(continued, tmp_path / "end.json"))
    assert json.dumps(again.state_dict()) == json.dumps(continued.state_dict())


def test_resume_options_and_bad_checkpoints_are_one_line_errors(tmp_path: Path) -> None:
    saver = Checkpointer(2, None, tmp_path / "c")
    run(generations=2, reporters=[saver])
    restored = restore_checkpoint(saver.written[0])
    with pytest.raises(ValueError, match="start cannot be given with resume"):
        evolve(plain, generations=3, resume=restored, start=start_genome(2, 1))
    with pytest.raises(ValueError, match="config differs"):
        evolve(plain, generations=3, resume=restored, config=SMALL.replace(pop_size=13))
    with pytest.raises(TypeError, match="resume must be an EvolveResult"):
        evolve(plain, generations=3, resume=str(saver.written[0]))  # type: ignore[arg-type]
    bad = tmp_path / "bad.json"
    for text, problem in [
        ("{", "unreadable checkpoint"),
        ('{"format": "x"}', "field 'format'"),
        (json.dumps({**json.loads(saver.written[0].read_text()), "rows": []}), "field 'rows'"),
    ]:
        bad.write_text(text)
        with pytest.raises(EvolveStateError, match=problem) as error:
            restore_checkpoint(bad)
        assert "\n" not in str(error.value) and str(bad) in str(error.value)
    with pytest.raises(ValueError, match="generation_interval"):
        Checkpointer(0)


# ---- the parallel evaluator ---------------------------------------------------------------------------
def test_parallel_evaluator_over_processes_equals_serial() -> None:
    genomes = run(generations=3).population.ask()
    serial = [eval_genome(g, SMALL) for g in genomes]
    with ParallelEvaluator(2, eval_genome) as parallel:
        assert parallel.fitnesses(genomes, SMALL) == serial
        result = run(parallel.evaluate, generations=3)
    with ParallelEvaluator(1, eval_genome, backend="serial") as one:
        reference = run(one.evaluate, generations=3)

    def neat_python(pairs, config) -> None:
        for _, genome in pairs:
            genome.fitness = eval_genome(genome, config)

    by_hand = run(neat_python, generations=3)
    assert search_rows(result) == search_rows(reference) == search_rows(by_hand)


def test_parallel_evaluator_over_ray_equals_serial() -> None:
    genomes = run(generations=2).population.ask()

    def local(genome, config) -> float:  # a local function: Ray ships it by value (the test module is not
        enabled = (c.weight for c in genome.connections if c.enabled)  # importable by Ray's workers)
        return sum(enabled) * 0.5 + len(genome.connections) + config.pop_size * 1e-3

    with ParallelEvaluator(2, local, backend="ray") as parallel:
        assert parallel.fitnesses(genomes, SMALL) == [eval_genome(g, SMALL) for g in genomes]
        assert search_rows(run(parallel.evaluate, generations=2)) == search_rows(
            run(plain_eval, generations=2)
        )


def plain_eval(genomes) -> list[float]:
    return [eval_genome(g, SMALL) for g in genomes]


def test_parallel_evaluator_checks_its_input() -> None:
    assert chunks(10, 4) == [slice(0, 3), slice(3, 6), slice(6, 8), slice(8, 10)]
    assert chunks(2, 8) == [slice(0, 1), slice(1, 2)]
    with pytest.raises(ValueError, match="backend must be one of serial, processes, ray"):
        ParallelEvaluator(2, eval_genome, backend="threads")
    with pytest.raises(ValueError, match="num_workers must be an integer >= 1"):
        ParallelEvaluator(0, eval_genome)
    genomes = run(generations=1).population.ask()
    bad = ParallelEvaluator(1, lambda g, c: "high", backend="serial")
    with pytest.raises(ValueError, match="eval_genome returned 'high' for genome 0, expected a finite"):
        bad.fitnesses(genomes, SMALL)


# ---- reporters ----------------------------------------------------------------------------------------
def test_stdout_reporter_needs_no_arguments(capsys: pytest.CaptureFixture[str]) -> None:
    run(generations=2, reporters=[StdoutReporter()])
    lines = capsys.readouterr().out.splitlines()
    assert [line.split("  ")[0] for line in lines] == ["gen 1/2", "gen 2/2"]  # the count from evolve
    assert all("robot-steps/s" not in line and "ETA" in line for line in lines)  # no robots here
    reporter = StdoutReporter()
    reporter.generation(
        {
            "generation": 4,
            "best": 1.0,
            "mean": 0.5,
            "species": 2,
            "robot_steps_per_s": 2.5e6,
            "generation_s": 1,
        }
    )
    reporter.event(4, "resume")
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("gen 4  best 1  mean 0.5  species 2  2.5e+06 robot-steps/s  1.00 s/gen")
    assert "ETA" not in out[0] and out[1] == "neatnav evolve: resuming after generation 4"


def test_progress_reporter_writes_lines_in_a_log_and_a_bar_on_a_terminal() -> None:
    log = io.StringIO()
    run(generations=2, reporters=[ProgressReporter(log)])
    assert [line.split("  ")[0] for line in log.getvalue().splitlines()] == ["gen 1/2", "gen 2/2"]

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    run(generations=2, reporters=[ProgressReporter(terminal)])
    assert "2/2" in terminal.getvalue() and "gen" in terminal.getvalue() and "\r" in terminal.getvalue()


def test_the_new_names_are_public_and_lazy() -> None:
    probe = (
        "import sys\n"
        "from evolution_manager import Checkpointer, ParallelEvaluator, restore_checkpoint, evolve\n"
        "print(sorted(m for m in ('numba', 'ray', 'gymnasium', 'scipy') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
