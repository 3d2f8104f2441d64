"""Issue 15 item 13 (and the fuzz findings): genome, config and trajectory loaders refuse overflowing
values with their own one-line errors instead of crashing later (OverflowError, kernels, tracebacks)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from footbot_sim.trajectory import TrajectoryFormatError, read_trajectory_csv
from neatgru_controller.config import ConfigError, load_config
from neatgru_controller.formats import genome_to_dict, load_genome, read_original
from neatgru_controller.genome import MAX_ID, GenomeError


@pytest.fixture()
def g1(genomes_dir: Path) -> Path:
    return genomes_dir / "bearing_neat_gru" / "g1"


@pytest.mark.parametrize("value", [2**63, 2**31, -1])
def test_node_id_outside_the_int32_range_is_refused_in_text(g1: Path, tmp_path: Path, value: int) -> None:
    lines = g1.read_text().splitlines()
    genome = read_original(g1)
    last = genome.nodes[-1].id
    out = []
    for line in lines:  # renumber the last node everywhere it appears (its line and its genes)
        tokens = line.split()
        if tokens[:2] in (["node", str(last)], ["nodegru", str(last)]):
            tokens[1] = str(value)
        elif tokens[:1] == ["gene"]:
            tokens[2:4] = [str(value) if t == str(last) else t for t in tokens[2:4]]
        out.append(" ".join(tokens))
    path = tmp_path / "g"
    path.write_text("\n".join(out) + "\n")
    with pytest.raises(GenomeError, match=rf"must be an integer in \[0, {MAX_ID}\]"):
        load_genome(path)


def test_json_genome_with_overflowing_numbers(g1: Path, tmp_path: Path) -> None:
    data = genome_to_dict(read_original(g1))
    data["connections"][0]["innovation"] = 2**63
    path = tmp_path / "g.json"
    path.write_text(json.dumps(data))
    with pytest.raises(GenomeError, match="innovation must be an integer in"):
        load_genome(path)
    data = genome_to_dict(read_original(g1))
    data["connections"][0]["weight"] = 2**1100  # float() of it raised OverflowError
    path.write_text(json.dumps(data))
    with pytest.raises(GenomeError, match="weight: must be finite, got a 1101-bit integer"):
        load_genome(path)
    path.write_text('{"a": ' + "[" * 100000 + "]" * 100000 + "}")
    with pytest.raises(GenomeError, match="nested too deeply"):
        load_genome(path)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("pop_size = 100000000000", "must be <= 1000000000"),
        ("weight_cap = 1" + "0" * 400, "must be finite, got a"),
        ("x = " + "[" * 5000 + "]" * 5000, "not valid TOML"),
    ],
)
def test_config_overflow_is_a_config_error(tmp_path: Path, table: str, message: str) -> None:
    path = tmp_path / "c.toml"
    path.write_text(f"[neat]\n{table}\n")
    with pytest.raises(ConfigError, match=message):
        load_config(path)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"tick,x_m,y_m\n0,1,\xff\n", "not UTF-8"),
        (b"tick,x_m,y_m\n0," + b"9" * 200000 + b",1\n", "line 2: position must be finite"),
        (b"tick,x_m,y_m\n" + b"1" * 5000 + b",0,0\n", "line 2: not numbers"),
    ],
)
def test_trajectory_errors_are_its_own_type(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "t.csv"
    path.write_bytes(content)
    with pytest.raises(TrajectoryFormatError, match=message):
        read_trajectory_csv(path)
