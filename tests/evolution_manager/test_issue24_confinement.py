"""Issue 24, writes and reads confined to their directories: evaluate's output names, planted links in
run directories, the report's reads, its replacement of an old report, hidden half-made runs, run
state validated on resume, a damaged newest checkpoint. Each test failed before its fix."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from evolution_manager.report.build import build_report
from evolution_manager.report.discovery import MARKER, find_runs
from evolution_manager.run.checkpoint import CheckpointError, list_checkpoints
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS, TEST_COLUMNS, resume_run, start_run
from evolution_manager.run.rundir import RunDirError, create_run_dir
from neatnav.cli import main
from neatnav.commands.evaluate import genome_names
from toy_components import toy_config, toy_hooks

QUIET = io.StringIO()


def _run(path: Path, generations: int = 6, stop_after: int | None = None, **kw: object) -> Path:
    config = toy_config(generations=generations, checkpoint_every=2, **kw)
    start_run(config, path, hooks=toy_hooks(), progress=QUIET, stop_after=stop_after)
    return path


def _fitness(run_dir: Path) -> list[list[str]]:
    return [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]


def _tree(path: Path) -> dict[str, bytes]:
    return {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


# ---- evaluate: output names from genome stems -----------------------------------------------------------
@pytest.mark.parametrize("stem", ["..", ".", ".hidden", "a/../b"])
def test_genome_names_are_one_safe_component(stem: str) -> None:
    names = genome_names([Path("dir") / f"{stem}.json", Path("x") / "g1"])
    for name in names:
        assert name and "/" not in name and not name.startswith(".") and name not in (".", "..")


def test_evaluate_of_a_genome_named_dots_writes_inside_out(tmp_path: Path, genomes_dir: Path) -> None:
    genome = tmp_path / "g" / "...json"  # its stem is ".."
    genome.parent.mkdir()
    shutil.copyfile(genomes_dir / "bearing_neat_gru" / "g1", genome)
    env = tmp_path / "env.json"
    assert main(["env", "generate", "--seed", "3", "--out", str(env)]) == 0
    out = tmp_path / "OUT" / "x"
    argv = ["evaluate", "--genome", str(genome), "--envs", str(env), "--out", str(out)]
    assert main([*argv, "--time-limit-s", "1", "--no-render", "--quiet"]) == 0
    assert sorted(p.name for p in (tmp_path / "OUT").iterdir()) == ["x"]  # nothing beside --out
    assert (out / "genomes.csv").is_file() and (out / "genome" / "summary.json").is_file()


# ---- planted links in a run directory -------------------------------------------------------------------
@pytest.mark.parametrize("name", [".lock", "DONE", "test_evals.csv", "generations.csv"])
def test_resume_refuses_a_planted_link_and_leaves_its_target_alone(tmp_path: Path, name: str) -> None:
    run = _run(tmp_path / "run", generations=6, stop_after=3)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (run / name).unlink(missing_ok=True)
    (run / name).symlink_to(victim)
    with pytest.raises(RunDirError, match=rf"{name}: a symbolic link"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)
    assert victim.read_text() == "precious\n"


def test_resume_refuses_a_dangling_link(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", generations=6, stop_after=3)
    (run / "test_evals.csv").symlink_to(tmp_path / "created-by-nobody")
    with pytest.raises(RunDirError, match="symbolic link"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)
    assert not (tmp_path / "created-by-nobody").exists()


# ---- resume validates the run's state -------------------------------------------------------------------
def _edit_newest_checkpoint(run: Path, edit: object) -> None:
    path = list_checkpoints(run)[-1][1]
    payload = json.loads(path.read_text())
    edit(payload)  # type: ignore[operator]
    path.write_text(json.dumps(payload))


@pytest.mark.parametrize(
    ("value", "pattern"), [("abc", "loop.generation"), (-5, "loop.generation"), (3.5, "loop.generation")]
)
def test_resume_refuses_a_bad_loop_generation(tmp_path: Path, value: object, pattern: str) -> None:
    run = _run(tmp_path / "run", generations=8, stop_after=4)
    _edit_newest_checkpoint(run, lambda p: p["state"]["loop"].__setitem__("generation", value))
    before = _tree(run)
    with pytest.raises((RunDirError, CheckpointError), match=pattern):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)
    after = _tree(run)
    assert {k: v for k, v in after.items() if k != ".lock"} == {
        k: v for k, v in before.items() if k != ".lock"
    }


def test_resume_refuses_a_deeply_nested_checkpoint_in_one_line(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", generations=8, stop_after=4)
    for _, path in list_checkpoints(run):
        path.write_text("[" * 100_000)
    with pytest.raises(CheckpointError, match="nested too deeply"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)


def test_resume_refuses_generations_lowered_below_the_checkpoint(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", generations=8, stop_after=6)
    config = (run / "config.toml").read_text()
    assert "generations = 8" in config
    (run / "config.toml").write_text(config.replace("generations = 8", "generations = 3"))
    with pytest.raises(CheckpointError, match="plans 3"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)


def test_a_truncated_newest_checkpoint_falls_back_to_the_older_one(tmp_path: Path) -> None:
    reference = _run(tmp_path / "reference", generations=8)
    run = _run(tmp_path / "run", generations=8, stop_after=6)
    (older, _), (newest, path) = list_checkpoints(run)
    assert (older, newest) == (4, 6)
    path.write_text(path.read_text()[:50])  # a full disk cut it
    said = io.StringIO()
    resume_run(run, hooks=toy_hooks(), progress=said)
    assert "gen_000006.json: unreadable" in said.getvalue() and "gen_000004.json" in said.getvalue()
    assert _fitness(run) == _fitness(reference)


def test_checkpoints_as_a_file_is_named(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", generations=8, stop_after=1)
    shutil.rmtree(run / "checkpoints", ignore_errors=True)
    (run / "checkpoints").write_text("not a directory")
    with pytest.raises(CheckpointError, match="checkpoints: exists but is not a directory"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)


def test_time_limit_beyond_the_bound_is_refused_in_config(tmp_path: Path) -> None:
    run = _run(tmp_path / "run", generations=4, stop_after=2)
    text = (run / "config.toml").read_text()
    (run / "config.toml").write_text(text.replace("time_limit_s = 0.0", "time_limit_s = 1e300"))
    with pytest.raises(ValueError, match="time_limit_s"):
        resume_run(run, hooks=toy_hooks(), progress=QUIET)


# ---- half-made runs -------------------------------------------------------------------------------------
def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_a_dead_creation_is_cleaned_and_a_long_name_works(tmp_path: Path) -> None:
    out = tmp_path / "seed_001"
    leftover = tmp_path / f".seed_001.tmp-{_dead_pid()}"
    leftover.mkdir()
    (leftover / "config.toml").write_text("[run]\n")
    with create_run_dir(out, lambda tmp: (tmp / "a").write_text("x")):
        pass
    assert not leftover.exists() and (out / "a").exists()
    long_out = tmp_path / ("r" * 250)  # legal; its hidden sibling must be too
    with create_run_dir(long_out, lambda tmp: (tmp / "a").write_text("x")):
        pass
    assert (long_out / "a").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# ---- the report -----------------------------------------------------------------------------------------
def _campaign(root: Path) -> Path:
    for method in ("neat", "neat-gru"):
        for seed in (1, 2):
            _run(root / method / f"seed_{seed:03d}", generations=4, method=method, seed=seed)
    return root


def _add_test_row(run_dir: Path, genome_file: str) -> None:
    with open(run_dir / "test_evals.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=TEST_COLUMNS)
        writer.writeheader()
        row = {c: 1 for c in TEST_COLUMNS}
        row.update(generation=2, success_rate=0.9, traj_astar_mean=2.0, traj_astar_median=1.5)
        writer.writerow({**row, "label": "g2_r1", "genome_file": genome_file})


def test_report_reads_no_genome_file_outside_the_run(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "camp")
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET-FIRST-LINE x y z\n")
    run = root / "neat" / "seed_001"
    _add_test_row(run, os.path.relpath(secret, run))
    written = build_report(root, tmp_path / "rep", render_envs=0)
    text = "".join(p.read_text(errors="replace") for p in written if p.suffix in (".html", ".md", ".csv"))
    assert "SECRET" not in text
    (loaded,) = [r for r in find_runs(root) if r.path == run]
    assert any("genome_file leads out of the run" in note for note in loaded.notes)


def test_a_bad_best_genome_marks_its_run_only(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "camp")
    bad = root / "neat" / "seed_002"
    (bad / "genomes" / "best.json").write_text('{"format": "neatnav-genome", "nodes": "SECRET"}')
    written = build_report(root, tmp_path / "rep", render_envs=0)
    assert (tmp_path / "rep" / "index.html") in written
    (loaded,) = [r for r in find_runs(root) if r.path == bad]
    assert any("genomes/best.json: not a genome" in n for n in loaded.notes) and loaded.best_file is None
    assert "SECRET" not in (tmp_path / "rep" / "index.html").read_text()


def test_hidden_half_made_runs_are_not_runs_and_report_dirs_are(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "camp")
    shutil.copytree(root / "neat" / "seed_001", root / "neat" / ".seed_003.tmp-12345")
    shutil.copytree(root / "neat", root / "report" / "neat")  # a directory that happens to be named report
    names = sorted(r.name for r in find_runs(root))
    assert names == [
        "neat-gru/seed_001",
        "neat-gru/seed_002",
        "neat/seed_001",
        "neat/seed_002",
        "report/neat/seed_001",
        "report/neat/seed_002",
    ]
    build_report(root, root / "out", render_envs=0)  # the report's own directory is skipped next time
    assert len(find_runs(root)) == 6


def test_report_never_removes_a_directory_holding_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = _campaign(tmp_path / "camp")
    (root / MARKER).write_text("stray\n")
    before = _tree(root)
    assert main(["report", str(root), "--out", str(root), "--render-envs", "0"]) == 2
    assert "holds run data" in capsys.readouterr().err
    assert _tree(root) == before


def _error_lines(stderr: str) -> str:
    """stderr without the report's progress lines (`[report N s] step`)."""
    return "\n".join(line for line in stderr.splitlines() if not line.startswith("[report "))


def test_a_failed_report_keeps_the_previous_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import errno

    import evolution_manager.report.build as build

    root = _campaign(tmp_path / "camp")
    out = tmp_path / "rep"
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0"]) == 0
    before = _tree(out)

    def full_disk(path: Path, *args: object) -> Path:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(build, "write_markdown", full_disk)
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0"]) == 2
    err = _error_lines(capsys.readouterr().err)
    assert "No space left on device" in err and str(out) in err and len(err.strip().splitlines()) == 1
    assert _tree(out) == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_full_disk_during_a_report_write_names_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A write that fails after its file opened (the disk fills: an OSError with no file name) names the
    file it was writing, under --out (not the hidden directory the report is built in)."""
    import errno

    root = _campaign(tmp_path / "camp")
    out = tmp_path / "rep"
    real_write_text = Path.write_text

    def fills_up(self: Path, *args: Any, **kwargs: Any) -> int:
        if self.name == "summary.md":
            raise OSError(errno.ENOSPC, "No space left on device")  # as a failing write(2): no file name
        return real_write_text(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", fills_up)
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0"]) == 2
    err = _error_lines(capsys.readouterr().err).strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err
    assert str(out / "summary.md") in err
    assert not out.exists()
    # the same for a figure and a CSV table
    import matplotlib.figure
    from evolution_manager.report import tables

    real_savefig = matplotlib.figure.Figure.savefig
    monkeypatch.setattr(Path, "write_text", real_write_text)

    def figure_fills_up(self: Any, path: Any, *args: Any, **kwargs: Any) -> None:
        if Path(path).name == "fitness_bearing.png":
            raise OSError(errno.ENOSPC, "No space left on device")
        real_savefig(self, path, *args, **kwargs)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", figure_fills_up)
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0"]) == 2
    assert str(out / "fitness_bearing.png") in capsys.readouterr().err
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", real_savefig)
    real_writerows = tables.csv.writer

    def csv_fills_up(handle: Any, *args: Any, **kwargs: Any) -> Any:
        if Path(handle.name).name == "runs.csv":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_writerows(handle, *args, **kwargs)

    monkeypatch.setattr(tables.csv, "writer", csv_fills_up)
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0"]) == 2
    assert str(out / "runs.csv") in capsys.readouterr().err


def test_report_of_a_run_dir_with_non_utf8_name(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "camp")
    os.rename(root / "neat" / "seed_002", os.fsencode(root / "neat") + b"/seed_\xff")
    written = build_report(root, tmp_path / "rep", render_envs=0)
    assert "seed_\ufffd" in (tmp_path / "rep" / "index.html").read_text(encoding="utf-8")
    assert written


def test_report_reads_no_run_table_through_a_link(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "camp")
    secret = tmp_path / "secret.csv"
    secret.write_text("generation,best,mean,species,solved\r\n1,SECRET,0,1,0\r\n")
    run = root / "neat" / "seed_001"
    (run / "generations.csv").unlink()
    (run / "generations.csv").symlink_to(secret)
    (loaded,) = [r for r in find_runs(root) if r.path == run]
    assert loaded.generations == [] and any("not a regular file of the run" in n for n in loaded.notes)
