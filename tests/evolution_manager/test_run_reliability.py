"""Issue 15 items 1, 2, 3, 5: one writer per run directory, no orphaned workers, SIGTERM = a clean stop,
a run log that survives a kill right after a checkpoint, atomic run directories, stale temporaries.

Every test kills or races real processes on toy components (tests/evolution_manager/toy_components.py)
and is bounded in time. Each failed before the fix.
"""

from __future__ import annotations

import errno
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from evolution_manager.run.campaign import make_spec
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS, resume_run, start_run
from evolution_manager.run.rundir import RunDirBusyError
from evolution_manager.run.runlog import read_topic
from toy_components import toy_config, toy_hooks

HERE = Path(__file__).resolve().parent
QUIET = io.StringIO()

_CHILD = """
import os, sys
sys.path.insert(0, {here!r})
from toy_components import toy_config, toy_hooks
from evolution_manager.run.loop import resume_run, start_run
mode, out, backend = sys.argv[1], sys.argv[2], sys.argv[3]
if mode == "die-after-checkpoint-6":  # a kill right after a checkpoint is written, before anything else
    import evolution_manager.run.reporters as reporters
    save = reporters.save_checkpoint
    def save_then_die(run_dir, generation, *args):
        path = save(run_dir, generation, *args)
        if generation == 6:
            os._exit(9)
        return path
    reporters.save_checkpoint = save_then_die
config = toy_config(generations=40, checkpoint_every=3, backend=backend, workers=2)
try:
    if mode == "resume":
        resume_run(out, hooks=toy_hooks(0.02))
    else:
        start_run(config, out, hooks=toy_hooks(0.02))
except ValueError as exc:
    print(exc, file=sys.stderr)
    sys.exit(2)
"""


def _child(mode: str, out: Path, backend: str = "inprocess", **kw: object) -> subprocess.Popen[str]:
    script = _CHILD.format(here=str(HERE))
    return subprocess.Popen(
        [sys.executable, "-c", script, mode, str(out), backend], text=True, stderr=subprocess.PIPE, **kw
    )


def _wait_for(predicate: object, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():  # type: ignore[operator]
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.01)


def _fitness_rows(run_dir: Path) -> list[list[str]]:
    return [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]


def _reference(tmp_path: Path) -> Path:
    reference = tmp_path / "reference"
    start_run(toy_config(generations=40, checkpoint_every=3), reference, hooks=toy_hooks(), progress=QUIET)
    return reference


def _children_of(pid: int) -> list[int]:
    """Live (not zombie) processes whose parent is `pid`, other than multiprocessing's resource tracker."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z" and b"resource_tracker" not in cmdline:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


# --------------------------------------------------------------------------------- item 1: one writer


def test_two_writers_started_together_one_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first, second = _child("start", out), _child("start", out)
    codes = sorted(p.wait(timeout=120) for p in (first, second))
    errors = [p.stderr.read() for p in (first, second) if p.returncode]  # type: ignore[union-attr]
    assert codes == [0, 2], errors
    assert str(out) in errors[0] and "pid" in errors[0] and len(errors[0].strip().splitlines()) == 1
    generations = [int(r["generation"]) for r in read_rows(out / "generations.csv")]
    assert generations == list(range(1, 41))  # every generation once, from one seed
    assert _fitness_rows(out) == _fitness_rows(_reference(tmp_path))


def test_resume_while_the_run_is_alive_is_refused_with_its_pid(tmp_path: Path) -> None:
    out = tmp_path / "run"
    child = _child("start", out)
    try:
        _wait_for(lambda: (out / "checkpoints").is_dir())
        with pytest.raises(RunDirBusyError, match=rf"{out}: another neatnav process \(pid {child.pid}\)"):
            resume_run(out, hooks=toy_hooks(), progress=QUIET)
        with pytest.raises(RunDirBusyError, match=rf"pid {child.pid}"):
            start_run(toy_config(), out, hooks=toy_hooks(), progress=QUIET)
    finally:
        child.kill()
        child.wait()
    resume_run(out, hooks=toy_hooks(), progress=QUIET)  # the OS released the dead writer's lock
    assert (out / "DONE").exists()


def test_campaign_refuses_duplicate_methods() -> None:
    with pytest.raises(ValueError, match="neat listed more than once"):
        make_spec("bearing", ["neat", "neat"], 2, 1)


# ------------------------------------------------------------------------- item 2: orphans and SIGTERM


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_die_with_the_run(tmp_path: Path, sig: signal.Signals) -> None:
    out = tmp_path / "run"
    child = _child("start", out, backend="processes")
    try:
        _wait_for(lambda: (out / "checkpoints").is_dir() and len(_children_of(child.pid)) >= 2)
        workers = _children_of(child.pid)
        os.kill(child.pid, sig)
        child.wait(timeout=60)
        _wait_for(lambda: not any(_alive(w) for w in workers), timeout_s=15)
    finally:
        child.kill()
        child.wait()


def test_sigterm_stops_at_a_generation_boundary_and_resumes_identically(tmp_path: Path) -> None:
    out = tmp_path / "run"
    child = _child("start", out)
    _wait_for(lambda: len(list((out / "checkpoints").glob("gen_*.json"))) >= 1)
    os.kill(child.pid, signal.SIGTERM)
    child.wait(timeout=60)
    rows = read_rows(out / "generations.csv")
    checkpoints = sorted((out / "checkpoints").glob("gen_*.json"))
    # A clean stop: the last row's generation has its checkpoint, nothing half-done after it.
    assert checkpoints[-1].name == f"gen_{int(rows[-1]['generation']):06d}.json"
    assert not (out / "DONE").exists()
    assert "stopped after generation" in child.stderr.read()  # type: ignore[union-attr]
    resume_run(out, hooks=toy_hooks(), progress=QUIET)
    assert _fitness_rows(out) == _fitness_rows(_reference(tmp_path))


# --------------------------------------------------------------------------------- item 3: the run log


def test_kill_right_after_a_checkpoint_loses_no_run_log_generation(tmp_path: Path) -> None:
    out = tmp_path / "run"
    child = _child("die-after-checkpoint-6", out)
    assert child.wait(timeout=120) == 9
    assert (out / "checkpoints" / "gen_000006.json").exists()
    resume_run(out, hooks=toy_hooks(), progress=QUIET)
    logged = [m["generation"] for m in read_topic(out / "runlog.mcap", "/neatnav/generation")]
    assert logged == list(range(1, 41))
    reference = _reference(tmp_path)
    assert logged == [m["generation"] for m in read_topic(reference / "runlog.mcap", "/neatnav/generation")]


# --------------------------------------------------------------------------- item 5: atomic, disk full


def test_disk_full_at_the_start_leaves_nothing_and_names_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    fsync = os.fsync

    def full_disk(fd: int) -> None:
        if os.readlink(f"/proc/self/fd/{fd}").endswith(("/generations.csv", f".csv.tmp-{os.getpid()}")):
            raise OSError(errno.ENOSPC, "No space left on device")
        fsync(fd)

    out = tmp_path / "run"
    monkeypatch.setattr(os, "fsync", full_disk)
    with pytest.raises(OSError, match=rf"No space left on device: '{out}/generations.csv'"):
        start_run(toy_config(), out, hooks=toy_hooks(), progress=QUIET)
    assert not out.exists() and list(tmp_path.iterdir()) == []  # no half-made run, no stale sibling
    monkeypatch.setattr(os, "fsync", fsync)
    start_run(toy_config(), out, hooks=toy_hooks(), progress=QUIET)  # the same directory starts
    assert (out / "DONE").exists()


def test_resume_treats_an_empty_first_write_as_a_fresh_start(tmp_path: Path) -> None:
    out = tmp_path / "run"
    start_run(toy_config(), out, hooks=toy_hooks(), progress=QUIET, stop_after=1)
    # The state a full disk left at the start: config.toml, a 0-byte generations.csv, nothing else.
    for path in sorted(out.rglob("*"), reverse=True):
        if path.name not in ("config.toml", "generations.csv", ".lock"):
            path.rmdir() if path.is_dir() else path.unlink()
    (out / "generations.csv").write_bytes(b"")
    resume_run(out, hooks=toy_hooks(), progress=QUIET)
    reference = tmp_path / "reference"
    start_run(toy_config(), reference, hooks=toy_hooks(), progress=QUIET)
    assert _fitness_rows(out) == _fitness_rows(reference)


def test_resume_removes_stale_temporary_files(tmp_path: Path) -> None:
    out = tmp_path / "run"
    start_run(toy_config(), out, hooks=toy_hooks(), progress=QUIET, stop_after=5)
    stale = [out / ".generations.csv.tmp-4242", out / "checkpoints" / ".gen_000004.json.tmp-77"]
    for path in stale:
        path.write_text("half")
    resume_run(out, hooks=toy_hooks(), progress=QUIET)
    assert not any(p.exists() for p in stale)
    assert (out / "DONE").exists()


_CAMPAIGN = """
import sys
from evolution_manager.run.campaign import make_spec, run_campaign
spec = make_spec("bearing", ["neat"], 2, 1, generations=1000, population=6, trials=1, time_limit_s=5.0,
                 test_envs="none")
run_campaign(spec, sys.argv[1], jobs=2, progress_every_s=0.5)
"""


def test_campaign_workers_die_with_the_campaign(tmp_path: Path) -> None:
    child = subprocess.Popen(
        [sys.executable, "-c", _CAMPAIGN, str(tmp_path / "campaign")], stderr=subprocess.DEVNULL
    )
    try:
        _wait_for(lambda: len(_children_of(child.pid)) >= 2)
        workers = _children_of(child.pid)
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=30)
        _wait_for(lambda: not any(_alive(w) for w in workers), timeout_s=15)
    finally:
        child.kill()
        child.wait()
