"""One writer per run directory, created atomically, cleaned of stale temporary files.

- `lock_run_dir(DIR)`: an exclusive `fcntl.flock` on `DIR/.lock` (which holds the writer's pid), held for
  the run's life and released by the OS when the process dies, however it dies. A second writer is
  refused with one line naming the directory and the holder's pid.
- `create_run_dir(DIR, write)`: a new run is built in a hidden sibling `.DIR.tmp-PID` (locked first), its
  first files written by `write(tmp)`, then renamed to DIR in one step. A failure (a full disk, say)
  removes the sibling and leaves no half-made run behind; a kill leaves only the hidden sibling, which
  the next start of the same DIR removes (once its pid is gone and its lock free). The rename also
  settles two starts that race for the same DIR: one wins.
- `refuse_links(DIR)`: a resumed run directory holds only directories and regular files: a planted
  symbolic link (or FIFO) is refused, never followed; the lock file is opened with O_NOFOLLOW.
- `remove_stale_temporaries(DIR)`: the `.NAME.tmp-PID` files that a killed writer of atomic files
  (run.atomic) left behind, removed on resume (the lock guarantees no live writer owns them).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import re
import shutil
import stat
from collections.abc import Callable
from pathlib import Path

LOCK_NAME = ".lock"
_STALE = re.compile(r"^\..+\.tmp-\d+$")


class RunDirError(ValueError):
    """A run directory that cannot be started or resumed (message names the file and problem)."""


class RunDirBusyError(RunDirError):
    """Another live process writes the run directory (the message names it and the holder's pid)."""


class RunDirLock:
    """A held lock on a run directory; `release()` (or process death) lets the next writer in."""

    def __init__(self, fd: int, path: Path) -> None:
        self._fd: int | None = fd
        self.path = path

    def release(self) -> None:
        """Unlock and close (idempotent)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunDirLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def holder_pid(run_dir: Path) -> str:
    """The pid recorded in the lock file ('?' when unreadable)."""
    try:
        return (Path(run_dir) / LOCK_NAME).read_text(encoding="ascii").strip() or "?"
    except (OSError, UnicodeDecodeError):
        return "?"


def lock_run_dir(run_dir: Path, *, shown_as: Path | None = None) -> RunDirLock:
    """Take the run directory's exclusive lock or raise RunDirBusyError (never waits)."""
    run_dir = Path(run_dir)
    shown = shown_as or run_dir
    path = run_dir / LOCK_NAME
    try:  # never through a link: a planted `.lock -> FILE` would be truncated below
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise RunDirError(f"{shown / LOCK_NAME}: is a symbolic link (remove it)") from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise RunDirError(f"{shown / LOCK_NAME}: not a regular file (remove it)")
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise RunDirBusyError(
            f"{shown}: another neatnav process (pid {holder_pid(run_dir)}) is writing this run directory"
        ) from None
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return RunDirLock(fd, path)


def check_new_run_dir(out_dir: Path) -> None:
    """Refuse a directory that holds files: RunDirBusyError while a live writer holds its lock."""
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()):
        if (out_dir / LOCK_NAME).exists():
            lock_run_dir(out_dir).release()  # raises RunDirBusyError while a live writer holds it
        raise RunDirError(f"{out_dir}: directory is not empty (resume it with --resume {out_dir})")


def create_run_dir(out_dir: Path, write_first_files: Callable[[Path], None]) -> RunDirLock:
    """Build a new run directory atomically (see the module docstring); returns its held lock.

    Refuses an `out_dir` that holds anything (or that another process is creating or running).
    """
    out_dir = Path(out_dir)
    check_new_run_dir(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    remove_dead_creations(out_dir)
    tmp = hidden_sibling(out_dir)
    shutil.rmtree(tmp, ignore_errors=True)  # our own pid: a leftover of this very process
    tmp.mkdir()
    lock = lock_run_dir(tmp, shown_as=out_dir)
    try:
        write_first_files(tmp)
        os.rename(tmp, out_dir)  # replaces an empty out_dir; fails on a non-empty one
    except OSError as exc:
        lock.release()
        shutil.rmtree(tmp, ignore_errors=True)
        if exc.errno in (errno.ENOTEMPTY, errno.EEXIST) and exc.filename == str(tmp):
            raise RunDirBusyError(
                f"{out_dir}: another neatnav process (pid {holder_pid(out_dir)}) created this run "
                "directory first"
            ) from None
        # Name the file as the run will know it (e.g. a full disk while writing generations.csv).
        name = str(exc.filename or out_dir).replace(str(tmp), str(out_dir))
        raise OSError(exc.errno, exc.strerror or str(exc), name) from None
    except BaseException:
        lock.release()
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    lock.path = out_dir / LOCK_NAME
    return lock


NAME_MAX = 255


def _hidden_stem(name: str) -> str:
    """`.NAME`, shortened (with a digest of the whole name) when `.NAME.tmp-PID` would not fit NAME_MAX."""
    if len(os.fsencode(name)) <= NAME_MAX - 40:
        return f".{name}"
    digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:12]
    return f".{os.fsdecode(os.fsencode(name)[:150]).rstrip()}-{digest}"


def hidden_sibling(path: Path, tag: str = "tmp") -> Path:
    """The hidden `.NAME.TAG-PID` sibling a directory is built in (or moved to) before a rename; a legal
    NAME of up to 255 bytes gets a legal sibling."""
    path = Path(path)
    return path.with_name(f"{_hidden_stem(path.name)}.{tag}-{os.getpid()}")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it exists, owned by someone else
        return True
    return True


def remove_dead_creations(out_dir: Path) -> list[Path]:
    """Remove the hidden `.DIR.tmp-PID` siblings of `out_dir` that a killed `create_run_dir` left: those
    whose pid is gone and whose lock nobody holds. Returns what was removed."""
    out_dir = Path(out_dir)
    pattern = re.compile(rf"^{re.escape(_hidden_stem(out_dir.name))}\.tmp-(\d+)$")
    removed: list[Path] = []
    parent = out_dir.parent
    if not parent.is_dir():
        return removed
    for path in sorted(parent.iterdir()):
        match = pattern.match(path.name)
        if not match or path.is_symlink() or not path.is_dir() or _pid_alive(int(match.group(1))):
            continue
        try:
            lock_run_dir(path).release()
        except (RunDirError, OSError):
            continue  # a live writer (or an unreadable leftover): not ours to remove
        shutil.rmtree(path, ignore_errors=True)  # rmtree never follows links
        removed.append(path)
    return removed


def refuse_links(run_dir: Path) -> None:
    """RunDirError naming the first entry of the run directory that is not a plain directory or regular
    file (a symbolic link, a FIFO, a device): a resume never opens, truncates or appends through one.
    The run directory itself may be reached through a link; nothing inside it is followed."""
    run_dir = Path(run_dir)
    for parent, dirs, files in os.walk(run_dir):  # os.walk does not descend into linked directories
        for name in sorted(dirs + files):
            path = Path(parent) / name
            mode = path.lstat().st_mode
            if stat.S_ISLNK(mode):
                raise RunDirError(
                    f"{path}: a symbolic link in the run directory (neatnav follows none; remove it)"
                )
            if not (stat.S_ISDIR(mode) or stat.S_ISREG(mode)):
                raise RunDirError(f"{path}: not a regular file or directory (remove it)")


def remove_stale_temporaries(run_dir: Path) -> list[Path]:
    """Delete `.NAME.tmp-PID` files anywhere in the run directory; returns what was removed."""
    removed = []
    for path in sorted(Path(run_dir).rglob(".*.tmp-*")):
        if path.is_file() and _STALE.match(path.name):
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed
