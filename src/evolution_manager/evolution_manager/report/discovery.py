"""Discovery of runs for reports: the run directories under a root, their state, I-Bug, the best genome.

A run is a directory holding config.toml (and generations.csv once a generation finished; test_evals.csv
when it was tested). Every run found is read as far as its files are whole, and marked:
- `complete`: DONE is there and generations.csv holds generations 1..config.generations;
- `incomplete`: still running or killed (no DONE, fewer generations), or a table is cut short or holds
  a malformed row; `notes` says which, naming the file and line. Rows after the first bad one are not
  used, so no figure is drawn from half-read rows; the report lists every incomplete run and says which
  figures include them.
Reading the tables is done only here (`read_table`), for every report input.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from evolution_manager.run.config import RunConfig

PAPER_IBUG = {
    "success_rate": 0.933,
    "traj_astar_mean": 2.4174,
    "traj_astar_median": 1.69,
    "label": "I-Bug 2, paper (ARGoS, 209 mazes)",
}
# Columns a report reads; each must parse as a number in every row used.
GENERATION_NUMERIC = ("generation", "best", "mean", "species", "solved")
TEST_NUMERIC = ("generation", "success_rate", "traj_astar_mean", "traj_astar_median")


@dataclass
class RunData:
    """One run directory as read for a report (rows up to the first damaged one)."""

    path: Path
    config: RunConfig
    generations: list[dict[str, str]]
    tests: list[dict[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # why the run is incomplete (empty = complete)
    name: str = ""  # the path relative to the report root, e.g. "neat-gru/seed_003"

    @property
    def key(self) -> tuple[str, str]:
        """(experiment, method)."""
        return self.config.experiment, self.config.method

    @property
    def complete(self) -> bool:
        """DONE, every planned generation and no damaged table."""
        return not self.notes

    @property
    def status(self) -> str:
        """ "complete" or "incomplete: <why>"."""
        return "complete" if self.complete else "incomplete: " + "; ".join(self.notes)

    def column(self, name: str) -> np.ndarray:
        """A generations.csv column as floats."""
        return np.array([float(r[name]) for r in self.generations], dtype=np.float64)


def read_table(
    path: Path, numeric: tuple[str, ...], *, sequential: bool = False
) -> tuple[list[dict[str, str]], list[str]]:
    """Rows of a run CSV up to the first damaged one, and notes on what was dropped (file and line).

    Damage: a last line without its newline (cut by a kill), a row with the wrong number of fields, a
    value of a `numeric` column that is not a number, or (`sequential`: one row per generation) a
    generation out of sequence.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return [], [f"{path.name}: unreadable ({exc})"]
    lines = text.splitlines(keepends=True)
    notes = []
    if lines and not lines[-1].endswith(("\n", "\r")):
        notes.append(f"{path.name}: line {len(lines)} is cut short (ignored)")
        lines = lines[:-1]
    reader = csv.reader(lines)
    header = next(reader, None)
    if header is None:
        return [], notes + [f"{path.name}: empty"]
    missing = [c for c in numeric if c not in header]
    if missing:
        return [], notes + [f"{path.name}: line 1: column(s) {', '.join(missing)} missing"]
    rows: list[dict[str, str]] = []
    previous = 0
    for line_no, fields in enumerate(reader, start=2):
        problem = ""
        if len(fields) != len(header):
            problem = f"{len(fields)} fields, expected {len(header)}"
        else:
            row = dict(zip(header, fields, strict=True))
            bad = [c for c in numeric if not _is_number(row[c])]
            if bad:
                problem = f"{bad[0]} = {row[bad[0]]!r} is not a number"
            elif sequential and int(float(row["generation"])) != previous + 1:
                problem = f"generation {row['generation']} after {previous}"
        if problem:
            notes.append(f"{path.name}: line {line_no}: {problem} (this and later rows ignored)")
            break
        rows.append(row)
        previous = int(float(row["generation"])) if sequential else previous
    return rows, notes


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))  # inf / nan would break the generation arithmetic
    except ValueError:
        return False


def load_run(run_dir: Path, root: Path) -> RunData:
    """One run directory, read as far as it is whole (see the module docstring)."""
    config = RunConfig.load(run_dir / "config.toml")
    generations: list[dict[str, str]] = []
    notes: list[str] = []
    gens_path = run_dir / "generations.csv"
    if gens_path.exists():
        generations, notes = read_table(gens_path, GENERATION_NUMERIC, sequential=True)
        # a generation row is written once per generation: more of them than planned is damage too
        if len(generations) > config.generations:
            notes.append(f"generations.csv: {len(generations)} rows for {config.generations} generations")
            generations = generations[: config.generations]
    tests: list[dict[str, str]] = []
    tests_path = run_dir / "test_evals.csv"
    if tests_path.exists():
        tests, test_notes = read_table(tests_path, TEST_NUMERIC)
        notes += test_notes
        last = int(generations[-1]["generation"]) if generations else 0
        tests = [t for t in tests if int(float(t["generation"])) <= last]  # never ahead of the table
    done = len(generations)
    if not (run_dir / "DONE").exists():
        notes.insert(0, f"in progress or stopped: {done} of {config.generations} generations")
    elif done < config.generations:
        notes.insert(0, f"DONE, but only {done} of {config.generations} generations readable")
    rel = run_dir.relative_to(root).as_posix() if run_dir != root else run_dir.name
    return RunData(run_dir, config, generations, tests, notes, rel)


def find_runs(root: Path) -> list[RunData]:
    """Every run under `root` (or `root` itself), in path order; ValueError when there is none."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"report: {root} is not a directory")
    runs = []
    for config_path in sorted(root.rglob("config.toml")):
        run_dir = config_path.parent
        if "report" in run_dir.relative_to(root).parts:
            continue  # a report written inside the campaign
        runs.append(load_run(run_dir, root))
    if not runs:
        raise ValueError(f"report: no run directories (config.toml + generations.csv) under {root}")
    return runs


def load_ibug(ibug_dir: Path | None) -> dict[str, Any]:
    """summary.json of an `neatnav ibug --out` directory (label = the directory), or the paper's values."""
    if ibug_dir is None:
        return dict(PAPER_IBUG)
    path = Path(ibug_dir) / "summary.json"
    if not path.exists():
        raise FileNotFoundError(f"report: {path} not found (give an `neatnav ibug --out` directory)")
    try:
        data = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: malformed JSON ({exc})") from None
    for key in ("success_rate", "traj_astar_mean", "traj_astar_median"):
        if not isinstance(data.get(key), int | float):
            raise ValueError(f"{path}: field {key!r} is missing or not a number")
    return {**data, "label": Path(ibug_dir).name}


def test_key(test: dict[str, str]) -> tuple[float, float]:
    """Order of tested genomes: most successes, then the lowest traj/A* mean (how the paper picks)."""
    return float(test["success_rate"]), -float(test["traj_astar_mean"])


def best_genome_path(group: list[RunData]) -> Path | None:
    """The method's best tested genome (see `test_key`), else the best trained one."""
    tested = [(r, t) for r in group for t in r.tests if (r.path / t["genome_file"]).exists()]
    if tested:
        run, test = max(tested, key=lambda rt: test_key(rt[1]))
        return run.path / test["genome_file"]
    trained = [r for r in group if r.generations and (r.path / "genomes" / "best.json").exists()]
    if not trained:
        return None
    best = max(trained, key=lambda r: float(r.column("best").max()) if r.generations else -math.inf)
    return best.path / "genomes" / "best.json"
