"""Report files: an OSError while writing one names that file.

`open()` puts the file name in its OSError, but a write that fails later (the disk fills, `[Errno 28] No
space left on device`) does not: without this, the one-line error of `neatnav report` could only name the
report directory. Every writer of the report wraps its writes in `naming(path)`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def naming(path: Path) -> Iterator[None]:
    """Re-raise an OSError that names no file as the same error naming `path`."""
    try:
        yield
    except OSError as exc:
        if exc.filename:
            raise
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
