"""Every example script of docs/guide.md runs (at tiny sizes), and the guide quotes the scripts exactly."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
GUIDE = REPO / "docs" / "guide.md"


def run_example(name: str, *args: str, timeout: float = 300.0) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return done.stdout


def test_ibug_on_four_mazes() -> None:
    out = run_example("ibug_four_mazes.py")
    assert len(re.findall(r"^gen_14m_s\d: (reached|did not reach) the goal", out, re.M)) == 4
    assert re.search(r"^success [0-4]/4$", out, re.M)


def test_evaluate_a_genome(genomes_dir: Path) -> None:
    out = run_example("evaluate_genome.py", str(genomes_dir / "bearing_neat_gru/g1"), "--mazes", "2")
    assert re.match(r"g1: success \d+\.\d % of 2 mazes, trajectory/A\* mean \d", out)


def test_evolve_with_a_custom_fitness_function() -> None:
    out = run_example("evolve_custom_fitness.py", "--generations", "3", "--population", "30")
    assert re.search(r"^gen 3/3  best ", out, re.M)  # StdoutReporter
    best = float(re.search(r"best fitness (\d+\.\d+)", out).group(1))
    per_generation = re.search(r"best per generation: \[(.*)\]", out).group(1)
    assert 0 < best <= 16 and len(per_generation.split(",")) == 3  # StatisticsReporter: one per generation


def test_a_numpy_function_policy() -> None:
    out = run_example("numpy_policy.py", "--mazes", "3")
    assert re.match(r"seek_goal: success [0-3]/3, crashed [0-3]/?", out)


def test_read_a_run_directory() -> None:
    out = run_example("read_run_dir.py")
    assert "bearing / neat-gru, seed 1, 12 genomes x 3 generations" in out
    assert "run.population from option --population" in out
    assert len(re.findall(r"^  generation \d: best ", out, re.M)) == 3
    assert re.search(r"best genome: \d+ nodes", out)


def test_cmaes_through_the_vector_env() -> None:
    out = run_example(
        "cmaes_vector_env.py",
        "--generations",
        "2",
        "--train-mazes",
        "2",
        "--test-mazes",
        "2",
        "--time-limit-s",
        "10",
    )
    assert len(re.findall(r"^CMA-ES generation \d/2: best ", out, re.M)) == 2
    assert re.search(r"^  CMA-ES policy: success \d", out, re.M) and re.search(
        r"^  I-Bug 2: +success", out, re.M
    )


def _sections() -> list[tuple[str, str]]:
    """(heading, body) of each section of the guide."""
    parts = re.split(r"^(#{2,3} .*)$", GUIDE.read_text(encoding="utf-8"), flags=re.M)
    return list(zip(parts[1::2], parts[2::2], strict=True))


@pytest.mark.parametrize(("heading", "body"), _sections(), ids=[h for h, _ in _sections()])
def test_the_guide_quotes_the_example_scripts(heading: str, body: str) -> None:
    blocks = re.findall(r"```python\n(.*?)```", body, flags=re.S)
    examples = sorted(set(re.findall(r"examples/(\w+\.py)", body)))
    for block in blocks:
        if not examples:
            compile(block, heading, "exec")  # a stand-alone snippet must at least be valid Python
            continue
        assert len(examples) == 1, f"{heading}: one example script per section"
        script = {line.strip() for line in (EXAMPLES / examples[0]).read_text().splitlines()}
        missing = [line for line in block.splitlines() if line.strip() and line.strip() not in script]
        assert not missing, f"{heading}: lines not in examples/{examples[0]}: {missing}"
