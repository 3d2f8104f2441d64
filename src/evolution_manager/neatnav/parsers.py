"""How every `neatnav` parser formats its help: defaults shown, required options marked."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Appends `(default: X)` to options that have a default and `(required)` to required ones."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.required and action.option_strings:
            return f"{text} (required)"
        # A help text that already explains its default (e.g. "default: by experiment") is left alone.
        no_default = action.default in (None, False, "", argparse.SUPPRESS) or "default" in text
        if no_default or not (action.option_strings or action.nargs in ("?", "*")):
            return text
        return f"{text} (default: %(default)s)"


def new_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """A parser with neatnav's help format (also used for `neatnav bench TARGET`)."""
    return argparse.ArgumentParser(prog=prog, description=description, formatter_class=HelpFormatter)


def apply_help_format(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Give `parser` and its sub-command parsers neatnav's help format (argparse does not pass it on)."""
    parser.formatter_class = HelpFormatter
    for action in parser._actions:  # the sub-command table is only reachable through the actions
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                apply_help_format(child)
    return parser


def add_time_limit_s(
    parser: argparse.ArgumentParser,
    *,
    default: float | None = 300.0,
    help_text: str = "episode limit in seconds",
) -> None:
    """`--time-limit-s S` into `args.time_limit`: an episode limit in seconds, in (0, 3600]."""
    from neatnav.argtypes import time_limit_s

    parser.add_argument(
        "--time-limit-s", dest="time_limit", type=time_limit_s, default=default, metavar="S", help=help_text
    )


# One CLI vocabulary (docs/guide.md, "One vocabulary for every command"): the options below are added by
# these functions only, so each concept has one spelling, one unit and one rule in every command.

RELEASE_NOTE = "it goes in the next release"


def deprecation(prog: str, old: str, new: str) -> None:
    """The one-line notice on stderr for an old spelling that still works for one release."""
    print(f"{prog}: {old} is deprecated ({RELEASE_NOTE}); use {new}", file=sys.stderr)


class DeprecatedOption(argparse.Action):
    """An old spelling of an option: stores into the new option's `dest` (through `convert`) after the
    deprecation line; hidden from --help (docs/guide.md lists the old spellings)."""

    def __init__(
        self,
        option_strings: Sequence[str],
        dest: str,
        *,
        replacement: str,
        convert: Callable[[Any], Any] | None = None,
        **kwargs: Any,
    ) -> None:
        self.replacement = replacement
        self.convert = convert
        super().__init__(option_strings, dest, **kwargs)

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        """Print the deprecation line, then store the (converted) value as the new option would."""
        deprecation(parser.prog, option_string or self.option_strings[0], self.replacement)
        setattr(namespace, self.dest, self.convert(values) if self.convert is not None else values)


def add_deprecated(
    parser: argparse.ArgumentParser,
    old: str,
    *,
    dest: str,
    replacement: str,
    type: Callable[[str], Any] | None = None,  # noqa: A002  (argparse's own name)
    convert: Callable[[Any], Any] | None = None,
    metavar: str | None = None,
) -> None:
    """Keep `old` working for one release: it sets `dest` as `replacement` does, with a deprecation line."""
    typed: dict[str, Any] = {"type": type} if type is not None else {}
    parser.add_argument(
        old,
        **typed,
        dest=dest,
        action=DeprecatedOption,
        replacement=replacement,
        convert=convert,
        metavar=metavar,
        default=argparse.SUPPRESS,
        help=argparse.SUPPRESS,
    )


def add_renamed(parser: argparse.ArgumentParser, new: str, old: str, **options: Any) -> None:
    """Option `new` (argparse `options`, with a `dest`, `type` and `metavar`) and its former name `old`,
    which keeps working for one release with the deprecation line."""
    parser.add_argument(new, **options)
    metavar = options["metavar"]
    add_deprecated(
        parser,
        old,
        dest=options["dest"],
        replacement=f"{new} {metavar}",
        type=options["type"],
        metavar=metavar,
    )


def add_genome(parser: argparse._ActionsContainer, *, many: bool, required: bool, help_text: str) -> None:
    """`--genome FILE` (`many`: one or more files) into `args.genome`: an existing genome file, original
    text or neatnav JSON, in every command that takes a genome among its inputs."""
    from neatnav.argtypes import existing_file

    parser.add_argument(
        "--genome",
        nargs="+" if many else None,
        required=required,
        type=existing_file,
        metavar="FILE",
        help=help_text,
    )


def add_out(
    parser: argparse.ArgumentParser,
    *,
    help_text: str,
    directory: bool = True,
    metavar: str = "DIR",
) -> None:
    """`--out PATH` (required) and `--overwrite`: a new output (an empty directory, or a file that does not
    exist when `directory` is False) that `check_out` refuses to write over unless --overwrite is given."""
    parser.add_argument("--out", type=Path, required=True, metavar=metavar, help=help_text)
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an --out that already holds files (files of the same names are replaced)"
        if directory
        else "replace an existing --out file",
    )


def check_out(path: Path, overwrite: bool, *, directory: bool = True) -> None:
    """Refuse (CliError, one line) an --out that already holds output, unless `overwrite`: a directory
    with files in it, or an existing file for a one-file output (`directory=False`)."""
    from neatnav.errors import CliError

    if directory:
        if path.exists() and not path.is_dir():
            raise CliError(f"--out: {path} is a file, not a directory")
        if path.is_dir() and any(path.iterdir()) and not overwrite:
            raise CliError(f"--out: {path} is not empty (give --overwrite to write into it, or a new one)")
    elif (path.exists() or path.is_symlink()) and not overwrite:
        raise CliError(f"--out: {path} exists (give --overwrite to replace it, or another name)")
    elif path.is_dir():
        raise CliError(f"--out: {path} is a directory, not a file")


def add_envs_limit(parser: argparse.ArgumentParser) -> None:
    """`--envs-limit N`: only the first N environments of --envs (0 = all); evolve's `--test-limit N` is
    the same rule for --test-envs."""
    from neatnav.argtypes import non_negative_int

    parser.add_argument(
        "--envs-limit",
        type=non_negative_int,
        default=0,
        metavar="N",
        help="use only the first N environments, in --envs order (0 = all)",
    )


def add_domain_id(parser: argparse.ArgumentParser, what: str = "the nodes") -> None:
    """`--domain-id N`: the ROS_DOMAIN_ID of `what`; without it $ROS_DOMAIN_ID, else one from the pid."""
    from neatnav.argtypes import domain_id

    parser.add_argument(
        "--domain-id",
        type=domain_id,
        default=None,
        metavar="N",
        help=f"ROS_DOMAIN_ID of {what}, 0..232 (default: $ROS_DOMAIN_ID when it is set, else a domain "
        "derived from this process's id, so that parallel launches never share one)",
    )
