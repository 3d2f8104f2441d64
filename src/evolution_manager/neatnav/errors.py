"""The one user-facing error type of the `neatnav` tool."""

from __future__ import annotations


class CliError(ValueError):
    """A user-facing error: printed as one line, exit status 2, no traceback."""
