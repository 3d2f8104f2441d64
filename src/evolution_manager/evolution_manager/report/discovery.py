"""Discovery of runs for reports: the run directories under a root, their state, I-Bug, the best genome.

A run is a directory holding config.toml (and generations.csv once a generation finished; test_evals.csv
when it was tested). Every run found is read as far as its files are whole, and marked:
- `complete`: DONE is there and generations.csv holds generations 1..config.planned_generations;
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
MARKER = ".neatnav-report"  # the file that marks a directory as a report (report.build writes it)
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
    best_file: Path | None = None  # genomes/best.json when it is a genome file of the run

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
    if path.is_symlink() or not path.is_file():  # never read through a link out of the run
        return [], [f"{path.name}: not a regular file of the run (not read)"]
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
    if gens_path.exists() or gens_path.is_symlink():
        generations, notes = read_table(gens_path, GENERATION_NUMERIC, sequential=True)
        # a generation row is written once per generation: more of them than planned is damage too
        if len(generations) > config.planned_generations:
            notes.append(
                f"generations.csv: {len(generations)} rows for {config.planned_generations} generations"
            )
            generations = generations[: config.planned_generations]
    tests: list[dict[str, str]] = []
    tests_path = run_dir / "test_evals.csv"
    if tests_path.exists() or tests_path.is_symlink():
        tests, test_notes = read_table(tests_path, TEST_NUMERIC)
        notes += test_notes
        last = int(generations[-1]["generation"]) if generations else 0
        tests = [t for t in tests if int(float(t["generation"])) <= last]  # never ahead of the table
    tests, test_notes = _tests_inside(run_dir, tests)
    notes += test_notes
    best_file, best_notes = _best_genome_file(run_dir)
    notes += best_notes
    done = len(generations)
    if not (run_dir / "DONE").exists():
        notes.insert(0, f"in progress or stopped: {done} of {config.planned_generations} generations")
    elif done < config.planned_generations:
        notes.insert(0, f"DONE, but only {done} of {config.planned_generations} generations readable")
    rel = run_dir.relative_to(root).as_posix() if run_dir != root else run_dir.name
    return RunData(run_dir, config, generations, tests, notes, printable(rel), best_file)


def printable(text: str) -> str:
    """A file name as text that can be written anywhere: bytes that are not UTF-8 (kept by Python as
    surrogates) become U+FFFD."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "replace")


def _leads_outside(run_dir: Path, relative: str) -> bool:
    """A path read from a run file that is empty, absolute, climbs out ('..') or passes through a link."""
    path = Path(relative)
    if not relative or path.is_absolute() or ".." in path.parts:
        return True
    target = run_dir
    for part in path.parts:
        target = target / part
        if target.is_symlink():
            return True
    return False


def inside_run(run_dir: Path, relative: str) -> Path | None:
    """`run_dir/relative` when it is a regular file inside the run reached through no link, else None:
    paths read from run files never lead out of the run."""
    if _leads_outside(run_dir, relative):
        return None
    target = run_dir / relative
    return target if target.is_file() else None


def _tests_inside(run_dir: Path, tests: list[dict[str, str]]) -> tuple[list[dict[str, str]], list[str]]:
    """Test rows up to the first whose genome_file leads out of the run (that row marks the run)."""
    for index, test in enumerate(tests):
        if _leads_outside(run_dir, test.get("genome_file") or ""):
            line = index + 2
            return tests[:index], [
                f"test_evals.csv: line {line}: genome_file leads out of the run (this and later rows ignored)"
            ]
    return tests, []


def _best_genome_file(run_dir: Path) -> tuple[Path | None, list[str]]:
    """genomes/best.json when it is a readable genome of the run; else None and a note (no content
    of the file is repeated)."""
    from neatgru_controller.formats import load_genome

    if (
        not (run_dir / "genomes" / "best.json").exists()
        and not (run_dir / "genomes" / "best.json").is_symlink()
    ):
        return None, []
    path = inside_run(run_dir, "genomes/best.json")
    if path is None:
        return None, ["genomes/best.json: not a regular file of the run (not used)"]
    try:
        load_genome(path)
    except (ValueError, OSError, RecursionError) as exc:
        return None, [f"genomes/best.json: not a genome ({type(exc).__name__}; not used)"]
    return path, []


def _in_report(run_dir: Path, root: Path) -> bool:
    """A directory inside a hidden one (a half-made run `.seed_001.tmp-PID`, a report being written) or
    inside a report (a directory holding the report marker)."""
    rel = run_dir.relative_to(root)
    if any(part.startswith(".") for part in rel.parts):
        return True
    return any((root / Path(*rel.parts[:i]) / MARKER).exists() for i in range(1, len(rel.parts) + 1))


def find_runs(root: Path) -> list[RunData]:
    """Every run under `root` (or `root` itself), in path order; ValueError when there is none.

    Hidden directories (half-made runs, reports being written) and reports (the report marker) are
    not searched; a directory of any other name, `report` included, is.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"report: {root} is not a directory")
    runs = []
    for config_path in sorted(root.rglob("config.toml")):
        run_dir = config_path.parent
        if config_path.is_symlink() or (run_dir != root and _in_report(run_dir, root)):
            continue  # a linked config.toml is not a run neatnav wrote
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
    """The method's best tested genome (see `test_key`), else the best trained one.

    Only genome files inside their run are candidates; one that does not read as a genome is skipped
    (its run is marked) and the next best is taken.
    """
    from neatgru_controller.formats import load_genome

    tested = [(r, t) for r in group for t in r.tests]
    for run, test in sorted(tested, key=lambda rt: test_key(rt[1]), reverse=True):
        path = inside_run(run.path, test["genome_file"])
        if path is None:
            continue
        try:
            load_genome(path)
        except (ValueError, OSError, RecursionError) as exc:
            note = f"{test['genome_file']}: not a genome ({type(exc).__name__}; not used)"
            if note not in run.notes:
                run.notes.append(printable(note))
            continue
        return path
    trained = [r for r in group if r.generations and r.best_file is not None]
    if not trained:
        return None
    best = max(trained, key=lambda r: float(r.column("best").max()) if r.generations else -math.inf)
    return best.best_file
