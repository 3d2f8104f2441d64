"""One CLI vocabulary (docs/guide.md, "One vocabulary for every command"): a genome is `--genome FILE`,
an episode limit `--time-limit-s S`, a maze limit `--envs-limit N` / `--test-limit N`, an `--out` that holds
files is refused unless `--overwrite`; the old spellings still work for one release with one line on
stderr; `--domain-id` says that $ROS_DOMAIN_ID comes first; `evolve` defaults its seed and ends with a
closing line."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from neatnav.cli import main
from neatnav.commands import evolve, ibug, launch
from test_cli_help import PARSERS
from test_cli_reliability import TINY as RELIABILITY_TINY

# Outputs that are state rather than results: a campaign resumes its --out, a demo replaces its own.
OUT_IS_STATE = {"campaign", "demo"}
# `neatnav report` reads runs rather than running episodes; its options are held by its own tests.
NOT_HELD_HERE = {"report"}


# Every command, sub-action and bench target by its command line without `neatnav ` ("env generate", ...).
COMMANDS = {line.removeprefix("neatnav "): parser for line, parser in PARSERS}


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """The options a user sees in --help (old spellings are hidden)."""
    return {
        option: action
        for action in parser._actions
        if action.help != argparse.SUPPRESS
        for option in action.option_strings
    }


def _parse(command: str, argv: list[str]) -> argparse.Namespace:
    return COMMANDS[command].parse_args(argv)


def test_each_concept_has_one_spelling_in_every_command() -> None:
    for command, parser in COMMANDS.items():
        if command.split()[0] in NOT_HELD_HERE:
            continue
        options = _options(parser)
        # a genome among the inputs is --genome FILE (the genome actions take it as their subject)
        genome_like = [o for o in options if "genome" in o and o != "--genome" and o != "--paper-genomes"]
        assert not genome_like, f"{command}: {genome_like}"
        if "--genome" in options:
            assert options["--genome"].metavar == "FILE", command
        # episode limits are in seconds, and only spelled --time-limit-s
        limits = [o for o in options if "time-limit" in o]
        assert limits in ([], ["--time-limit-s"]), f"{command}: {limits}"
        assert "--timeout" not in options, command  # wall-clock limits carry their unit too: --timeout-s
        # a maze list can be cut to its first N
        # (fidelity's --envs is where its logged mazes are, a benchmark's its fixed workload)
        if "--envs" in options and not command.startswith(("fidelity", "bench ")):
            assert "--envs-limit" in options, command
        if "--test-envs" in options:
            assert "--test-limit" in options, command
        # an output that holds files is refused unless --overwrite
        if "--out" in options and command.split()[0] not in OUT_IS_STATE:
            assert "--overwrite" in options, command
        if "--domain-id" in options:
            text = " ".join((options["--domain-id"].help or "").split())
            assert "$ROS_DOMAIN_ID when it is set, else" in text, command
    assert "--test-limit" in _options(COMMANDS["demo"])  # the demo's test-maze count follows evolve's name


def test_help_texts_show_the_rules(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["launch", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--genome FILE" in text and "--params-file YAML" in text and "--timeout-s S" in text
    assert "(default: $ROS_DOMAIN_ID when it is set, else a domain derived from this process's id" in text
    assert "--controller genome:" not in text and "--time-limit-ticks" not in text
    assert main(["evaluate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--envs-limit N use only the first N environments, in --envs order (0 = all)" in text
    assert "--overwrite write into an --out that already holds files" in text
    assert main(["evolve", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 1, printed)" in text and "--overwrite replace the run that --out holds" in text


@pytest.mark.parametrize(
    ("command", "argv", "dest", "value", "notice"),
    [
        ("launch", ["--time-limit-ticks", "50"], "time_limit", 5.0, "--time-limit-ticks is deprecated"),
        ("launch", ["--timeout", "30"], "timeout", 30.0, "--timeout is deprecated"),
        ("demo", ["--n-test", "5"], "n_test", 5, "--n-test is deprecated"),
    ],
)
def test_old_spellings_work_with_one_deprecation_line(
    command: str, argv: list[str], dest: str, value: object, notice: str, capsys: pytest.CaptureFixture[str]
) -> None:
    args = _parse(command, ["--env", "e.png", "--controller", "ibug", *argv] if command == "launch" else argv)
    assert getattr(args, dest) == value
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and notice in err[0] and "next release" in err[0], err
    new = {"launch": ["--env", "e.png", "--controller", "ibug"], "demo": []}[command]
    defaults = _parse(command, new)
    assert getattr(defaults, dest) == {"time_limit": 300.0, "timeout": 600.0, "n_test": 48}[dest]
    assert capsys.readouterr().err == ""  # the new spellings print nothing


def test_launch_takes_a_genome_as_every_command_does(
    genomes_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    g1, g4 = genomes_dir / "bearing_neat_gru" / "g1", genomes_dir / "no_bearing" / "g4"
    spec = launch.controller_spec(_parse("launch", ["--env", "e.png", "--genome", str(g4)]))
    assert (spec.kind, spec.genome, spec.experiment) == ("genome", g4, "no-bearing")  # by its inputs
    spec = launch.controller_spec(_parse("launch", ["--env", "e", "--genome", str(g1)]))
    assert (spec.kind, spec.experiment, spec.sensors) == ("genome", "bearing", "evolved_12")
    assert capsys.readouterr().err == ""
    old = _parse("launch", ["--env", "e", "--controller", f"genome:{g4}@no-bearing"])
    spec = launch.controller_spec(old)
    assert (spec.kind, spec.genome, spec.experiment) == ("genome", g4, "no-bearing")
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "neatnav launch: --controller genome:FILE[@EXPERIMENT] is deprecated (it goes in the next release); "
        "use --genome FILE [--experiment E]"
    ]
    assert (
        launch.controller_spec(_parse("launch", ["--env", "e", "--controller", "alg2"])).algorithm == "alg2"
    )
    assert main(["launch", "--env", "e", "--genome", str(g1), "--controller", "ibug"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err.strip().splitlines()[-1]
    assert main(["launch", "--env", "e"]) == 2
    assert capsys.readouterr().err.strip() == (
        "neatnav launch: error: give --genome FILE or --controller ibug|wf|com|com1|bug2|alg1|alg2|ibug2"
    )


def test_an_out_that_holds_files_is_refused_unless_overwrite(
    tmp_path: Path, genomes_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    full = tmp_path / "full"
    full.mkdir()
    (full / "keep.txt").write_text("mine")
    genome = str(genomes_dir / "bearing_neat_gru" / "g1")
    refused = {
        "evaluate": ["evaluate", "--genome", genome, "--experiment", "no-bearing", "--out", str(full)],
        "ibug": ["ibug", "--generate", "1", "--out", str(full)],
        "bugs": ["bugs", "--generate", "1", "--out", str(full)],
    }
    for argv in refused.values():
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].endswith(
            f"--out: {full} is not empty (give --overwrite to write into it, or a new one)"
        )
        assert "Traceback" not in "\n".join(err)
    assert sorted(p.name for p in full.iterdir()) == ["keep.txt"]  # nothing was written
    # one-file outputs: an existing file is refused, --overwrite replaces it
    converted = tmp_path / "g1.json"
    assert main(["genome", "convert", genome, "--out", str(converted)]) == 0
    first = converted.read_bytes()
    assert main(["genome", "convert", genome, "--out", str(converted)]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"neatnav genome: error: --out: {converted} exists (give --overwrite to replace it, or another name)"
    )
    assert main(["genome", "convert", genome, "--out", str(converted), "--overwrite"]) == 0
    assert converted.read_bytes() == first
    maze = tmp_path / "maze.json"
    assert main(["env", "generate", "--seed", "3", "--out", str(maze)]) == 0
    assert main(["env", "generate", "--seed", "4", "--out", str(maze)]) == 2
    assert "exists (give --overwrite" in capsys.readouterr().err
    bag = tmp_path / "ep.mcap"
    bag.write_bytes(b"not read: the --out check comes first")
    assert main(["replay", str(bag), "--out", str(maze)]) == 2
    assert "exists (give --overwrite" in capsys.readouterr().err


def test_envs_limit_keeps_the_first_environments(kim209_dir: Path) -> None:
    from neatnav.commands import evaluate

    args = _parse("ibug", ["--envs", str(kim209_dir), "--envs-limit", "3", "--out", "unused"])
    envs, astar = ibug.environments(args)
    assert [e.name for e in envs] == ["rand_env_1", "rand_env_2", "rand_env_3"] and astar is None
    args = _parse(
        "evaluate", ["--genome", __file__, "--envs", str(kim209_dir), "--envs-limit", "2", "--out", "o"]
    )
    assert [e.name for e in evaluate._load_envs(args, "bearing")] == ["rand_env_1", "rand_env_2"]
    everything = _parse("ibug", ["--envs", str(kim209_dir), "--out", "unused"])
    assert len(ibug.environments(everything)[0]) == 209


def test_closing_line_names_fitness_genome_test_and_wall_time(tmp_path: Path) -> None:
    (tmp_path / "generations.csv").write_text("generation,best,mean\n1,0.5,0.1\n2,0.75,0.2\n3,0.625,0.3\n")
    best = tmp_path / "genomes" / "best.json"
    assert evolve.closing_line(tmp_path, 12.34) == (
        f"neatnav evolve: done: 3 generations; best fitness 0.75; best genome {best}; no test evaluation; "
        "wall time 12.3 s"
    )
    (tmp_path / "test_evals.csv").write_text(
        "generation,label,n_envs,success_rate,traj_astar_mean\n"
        "1,g1_r1,209,0.5,3.0\n3,g3_r1,209,0.8,2.5\n3,g3_r2,209,0.9,2.25\n"
    )
    assert "; test at generation 3: 90.0 % of 209 environments, traj/A* mean 2.2500; " in evolve.closing_line(
        tmp_path, 1.0
    )


_SEED = RELIABILITY_TINY.index("--seed")
TINY = [*RELIABILITY_TINY[:_SEED], *RELIABILITY_TINY[_SEED + 2 :], "--generations", "2"]  # without --seed


def test_evolve_defaults_its_seed_ends_with_a_closing_line_and_overwrites_only_a_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main(["evolve", *TINY, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert err[0] == "neatnav evolve: seed 1 (the default; --seed N for another run)"
    assert err[-1].startswith("neatnav evolve: done: 2 generations; best fitness ")
    assert f"; best genome {out / 'genomes' / 'best.json'}; no test evaluation; wall time " in err[-1]
    assert (out / "genomes" / "best.json").is_file() and "seed = 1" in (out / "config.toml").read_text()
    first = (out / "generations.csv").read_text()
    # the same --out again: refused (resume it, or --overwrite it); with --overwrite: the same run again
    assert main(["evolve", *TINY, "--seed", "1", "--out", str(out)]) == 2
    assert "is not empty (resume it with --resume" in capsys.readouterr().err
    assert main(["evolve", *TINY, "--seed", "1", "--out", str(out), "--overwrite"]) == 0
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("neatnav evolve: done: 2 generations")
    fitness = [line.split(",")[:3] for line in (out / "generations.csv").read_text().splitlines()]
    assert fitness == [line.split(",")[:3] for line in first.splitlines()]  # deterministic given the seed
    # a folder that holds something other than a run is never emptied
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert main(["evolve", *TINY, "--out", str(other), "--overwrite"]) == 2
    assert "holds files but no run (config.toml)" in capsys.readouterr().err
    assert (other / "notes.txt").read_text() == "mine"
