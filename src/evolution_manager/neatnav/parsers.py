"""How every `neatnav` parser formats its help: defaults shown, required options marked."""

from __future__ import annotations

import argparse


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
