"""The `neatnav` CLI as a user meets it: every --help works, every option is explained, --version."""

from __future__ import annotations

import argparse
import importlib
import re
import subprocess
import sys

import pytest
from neatnav.cli import SUBCOMMANDS, main
from neatnav.commands.bench import TARGETS
from neatnav.parsers import apply_help_format, new_parser

# Words that belong to the project's internal notes, not to a user's screen.
JARGON = re.compile(r"§|\bHEAD\b|facts|\btarget\b|issue \d")


def _parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    """(command line, parser) of every command, sub-action and bench target."""
    found = []

    def walk(prefix: str, parser: argparse.ArgumentParser) -> None:
        found.append((prefix, parser))
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, child in action.choices.items():
                    walk(f"{prefix} {name}", child)

    for name, (module, help_text) in SUBCOMMANDS.items():
        parser = new_parser(f"neatnav {name}", help_text)
        importlib.import_module(module).add_arguments(parser)
        walk(f"neatnav {name}", apply_help_format(parser))
    for name, (module, help_text) in TARGETS.items():
        parser = new_parser(f"neatnav bench {name}", help_text)
        importlib.import_module(module).add_arguments(parser)
        walk(f"neatnav bench {name}", apply_help_format(parser))
    return found


PARSERS = _parsers()


@pytest.mark.parametrize("command", [c for c, _ in PARSERS])
def test_help_exits_0_without_traceback(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*command.split()[1:], "--help"]) == 0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and captured.out.startswith("usage: ")
    assert not JARGON.search(captured.out), JARGON.search(captured.out)


@pytest.mark.parametrize(("command", "parser"), PARSERS, ids=[c for c, _ in PARSERS])
def test_every_option_has_help(command: str, parser: argparse.ArgumentParser) -> None:
    missing = [
        "/".join(a.option_strings) or a.dest
        for a in parser._actions
        if not isinstance(a, argparse._HelpAction | argparse._SubParsersAction) and not a.help
    ]
    assert not missing, f"{command}: options without help: {missing}"


def test_defaults_and_required_options_are_shown(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--runs N seeds per method (default: 20)" in text
    assert "or no-bearing (required unless --status)" in text  # --experiment
    assert main(["evolve", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "a new run (required unless --resume DIR):" in text
    assert "--checkpoint-every N checkpoint period in generations (default: 10)" in text
    # Units are in the names of the options that could be read either way.
    assert "--time-limit-s" in text
    assert main(["launch", "--help"]) == 0
    launch = capsys.readouterr().out
    assert "--time-limit-s" in launch and "--time-limit-ticks" not in launch  # one unit (seconds) everywhere


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert re.fullmatch(r"neatnav \d+\.\d+\.\d+\n", capsys.readouterr().out)
    done = subprocess.run([sys.executable, "-m", "neatnav.cli", "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith("neatnav ")


def test_unknown_command_and_bad_values_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evolv"]) == 2
    assert "unknown command 'evolv'" in capsys.readouterr().err
    assert main(["ibug", "--generate", "0", "--out", "x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "neatnav ibug: error: argument --generate: must be an integer >= 1, got '0'"
