"""One source of truth per run setting: defaults < preset < --config file < options, recorded with sources."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from evolution_manager.run.checkpoint import load_latest_checkpoint
from evolution_manager.run.config import RunConfig
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.settings import resolve_settings
from neatnav.cli import main

FAST = ["--trials", "1", "--time-limit-s", "3", "--test-envs", "none", "--quiet"]


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_config_file_pop_size_and_num_gens_are_obeyed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = _write(tmp_path / "my.toml", "[neat]\npop_size = 24\nnum_gens = 3\n")
    out = tmp_path / "run"
    args = [
        "evolve",
        "--experiment",
        "bearing",
        "--method",
        "neat-gru",
        "--seed",
        "2",
        "--config",
        str(config),
    ]
    assert main([*args, *FAST, "--out", str(out)]) == 0
    assert "overrides" not in capsys.readouterr().err  # no option contradicts the file
    assert [int(row["generation"]) for row in read_rows(out / "generations.csv")] == [1, 2, 3]
    saved = tomllib.loads((out / "config.toml").read_text())
    assert saved["run"]["population"] == saved["neat"]["pop_size"] == 24
    assert saved["run"]["generations"] == saved["neat"]["num_gens"] == 3
    assert saved["run"]["trials"] == saved["neat"]["num_trials"] == 1  # the option wins, both tables agree
    assert saved["sources"]["run.population"] == str(config)
    assert saved["sources"]["run.trials"] == "option --trials"
    assert saved["sources"]["neat.weight_mut_power"] == "preset ap_35"
    loaded = RunConfig.load(out / "config.toml")
    generation, state = load_latest_checkpoint(out, loaded.digest())
    assert generation == 3
    assert sum(len(s["members"]) for s in state["population"]["species"]) == 24  # 24 genomes every generation


def test_an_option_overriding_the_file_prints_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = _write(tmp_path / "my.toml", "[neat]\npop_size = 24\nnum_gens = 3\n")
    out = tmp_path / "run"
    args = ["evolve", "--experiment", "bearing", "--method", "neat", "--seed", "1", "--config", str(config)]
    assert main([*args, "--population", "6", "--generations", "1", *FAST, "--out", str(out)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "overrides" in line]
    assert err == [
        f"neatnav evolve: --population 6 overrides pop_size = 24 from {config}",
        f"neatnav evolve: --generations 1 overrides num_gens = 3 from {config}",
    ]
    saved = tomllib.loads((out / "config.toml").read_text())
    assert saved["run"]["population"] == saved["neat"]["pop_size"] == 6


def test_precedence_layers_without_a_file() -> None:
    # The paper's preset of the method is the base: NEAT on the bearing task = ap_39.
    resolved = resolve_settings(RunConfig("bearing", "neat", seed=1))
    assert resolved.run == {"population": 150, "generations": 1000, "trials": 10, "time_limit_s": 300.0}
    assert resolved.neat["mutate_add_gru_node_prob"] == 0.0
    assert resolved.sources["run.generations"] == "preset ap_39"
    assert resolved.sources["run.time_limit_s"] == "default of the bearing experiment"
    nb = resolve_settings(RunConfig("no-bearing", "neat-gru", seed=1, generations=7))
    assert nb.run["generations"] == nb.neat["num_gens"] == 7 and nb.run["trials"] == 5
    assert nb.sources["run.generations"] == "option --generations"


def test_a_file_without_preset_key_takes_the_methods_preset(tmp_path: Path) -> None:
    config = _write(tmp_path / "c.toml", "[neat]\nweight_mut_power = 2.0\n")
    resolved = resolve_settings(RunConfig("bearing", "neat", seed=1, neat_config=str(config)))
    assert resolved.neat["weight_mut_power"] == 2.0
    assert resolved.neat["mutate_add_gru_node_prob"] == 0.0  # from ap_39, not ap_35
    with_key = _write(tmp_path / "d.toml", '[neat]\npreset = "ap_35"\n')
    assert resolve_settings(RunConfig("bearing", "neat", seed=1, neat_config=str(with_key))).neat[
        "mutate_add_gru_node_prob"
    ] == pytest.approx(0.003)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[neat]\npop_size = "many"\n', "key 'pop_size' must be a number"),
        ("[neat]\npop_size = 0\n", "key 'pop_size' must be >= 1"),
        ("[neat]\npop_size = -3\n", "key 'pop_size' must be >= 1"),
        ("[neat]\npop_size = 1\n", "a population needs at least 2 genomes"),
        ("[neat]\nnum_gens = 0\n", "key 'num_gens' must be >= 1"),
        ('[neat]\npreset = "ap_99"\n', "key 'preset' must be one of"),
    ],
)
def test_bad_config_values_are_one_line_errors_naming_key_and_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    config = _write(tmp_path / "bad.toml", text)
    args = ["evolve", "--experiment", "bearing", "--method", "neat", "--seed", "1", "--config", str(config)]
    assert main([*args, *FAST, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(config) in err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--population", "0", "argument --population: must be an integer >= 1"),
        ("--population", "-5", "argument --population: must be an integer >= 1"),
        ("--generations", "0", "argument --generations: must be an integer >= 1"),
        ("--time-limit-s", "inf", "argument --time-limit-s: must be a finite number"),
        ("--config", "ap_99", "'ap_99' is neither a preset"),
    ],
)
def test_bad_options_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, value: str, message: str
) -> None:
    args = ["evolve", "--experiment", "bearing", "--method", "neat", "--seed", "1", option, value]
    try:
        status = main([*args, "--out", str(tmp_path / "run")])
    except SystemExit as exc:  # argparse rejects the value itself
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and "Traceback" not in "\n".join(err)
