"""Genome files: original text and JSON round trips, and errors that name the file, line/field and problem."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from neatgru_controller.formats import (
    format_original,
    genome_to_dict,
    load_genome,
    parse_original,
    read_json,
    read_original,
    save_genome,
    write_json,
    write_original,
)
from neatgru_controller.genome import Genome, GenomeError, NodeKind

WINNERS = [f"bearing_neat_gru/g{i}" for i in range(1, 6)] + ["no_bearing/g4"]
ALL_SHARED = WINNERS + ["start_genome_bearing"]


def _semantics(genome: Genome) -> tuple:
    """Everything but provenance meta."""
    return genome.id, genome.nodes, genome.connections, genome.traits


@pytest.mark.parametrize("name", WINNERS)
def test_winners_round_trip_byte_identical(genomes_dir: Path, name: str, tmp_path: Path) -> None:
    path = genomes_dir / name
    genome = read_original(path)
    out = tmp_path / "copy.txt"
    write_original(genome, out)
    assert out.read_bytes() == path.read_bytes()


@pytest.mark.parametrize("name", ALL_SHARED)
def test_text_and_json_round_trips_are_semantically_identical(
    genomes_dir: Path, name: str, tmp_path: Path
) -> None:
    genome = read_original(genomes_dir / name)
    write_original(genome, tmp_path / "g.txt")
    assert _semantics(read_original(tmp_path / "g.txt")) == _semantics(genome)
    write_json(genome, tmp_path / "g.json")
    again = read_json(tmp_path / "g.json")
    assert _semantics(again) == _semantics(genome)
    assert again.meta["source"] == str(genomes_dir / name)  # provenance survives the conversion
    # and JSON -> text reproduces the original text of files the library wrote
    if name in WINNERS:
        assert format_original(again) == (genomes_dir / name).read_text()


def test_g1_structure_matches_facts(genomes_dir: Path) -> None:
    genome = read_original(genomes_dir / "bearing_neat_gru/g1")
    assert (len(genome.nodes), len(genome.gru_nodes), len(genome.connections)) == (37, 7, 108)
    assert genome.input_ids == list(range(1, 17))
    assert genome.output_ids == [17, 18]
    assert genome.node(1).kind is NodeKind.BIAS
    gru = genome.node(35).gru
    assert gru is not None and gru.b == pytest.approx(0.31042204904855325, abs=0)
    assert len(gru.U) == len(genome.incoming(35))


def test_start_genome_innovations_follow_the_generator_rule(genomes_dir: Path) -> None:
    genome = read_original(genomes_dir / "start_genome_bearing")
    assert genome.gru_nodes == [] and len(genome.traits) == 3
    for gene in genome.connections:
        output_index = genome.output_ids.index(gene.out_id)
        # innovation = source + (inputs + 1) * output index, with 15 inputs besides the bias
        assert gene.innovation == gene.in_id + 16 * output_index
        assert gene.weight == 0.0 and gene.enabled and not gene.recurrent


def test_load_genome_sniffs_the_format(genomes_dir: Path, tmp_path: Path) -> None:
    genome = read_original(genomes_dir / "no_bearing/g4")
    save_genome(genome, tmp_path / "g.json")
    save_genome(genome, tmp_path / "g.txt")
    assert (tmp_path / "g.json").read_text().lstrip().startswith("{")
    assert _semantics(load_genome(tmp_path / "g.json")) == _semantics(load_genome(tmp_path / "g.txt"))


def test_json_header_is_versioned(genomes_dir: Path) -> None:
    data = genome_to_dict(read_original(genomes_dir / "no_bearing/g4"))
    assert data["format"] == "neatnav-genome" and data["version"] == 1
    assert data["meta"]["source_format"] == "original-text"


# ---- malformed text: (how to break the no-bearing g4 file, line that must be named, words in the message)
G4_LINES = {
    "node 7": "node 7 3 0 0",
    "gene 4": "gene 3 2 4 4.4337374578154352 0 4 4.4337374578154352 1",
    "gru 538": "nodegru 538 0 -0.1913701699540811 0.7867851855870267 0.89203462418729196 0.85875889885181511 "
    "-1.0663914511987902 0.95460386374248363 [ 0.47487271191779185 ] [ 1.5674904819193718 ] "
    "[ 0.45539263389324425 ]",
}


def _broken(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


def _line_of(text: str, prefix: str) -> int:
    return next(i + 1 for i, line in enumerate(text.splitlines()) if line.startswith(prefix))


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        (G4_LINES["node 7"], "neuron 7 3 0 0", "unknown token 'neuron'"),
        (G4_LINES["node 7"], "node 7 3 0", "needs 5 fields, got 4"),
        (G4_LINES["node 7"], "node 7 3 1 2", "not a valid combination"),
        (G4_LINES["gene 4"], "gene 3 2 99 4.43 0 4 4.43 1", "output node 99 does not exist"),
        (G4_LINES["gene 4"], "gene 3 2 4 abc 0 4 4.43 1", "gene weight must be a number"),
        (G4_LINES["gene 4"], "gene 3 2 4 4.43 0 4 4.43 2", "enabled flag must be 0 or 1"),
        (G4_LINES["gene 4"], "gene 3 2 4 4.43 0 4 4.43", "needs 9 fields, got 8"),
        (G4_LINES["gene 4"], "gene 3 2 1 4.43 0 4 4.43 1", "points into sensor node 1"),
        (G4_LINES["gene 4"], "gene 3 2 4 nan 0 4 4.43 1", "must be finite"),
        (G4_LINES["node 7"], "node 3 3 0 0", "duplicate node id 3"),
    ],
)
def test_malformed_text_names_file_line_and_problem(
    genomes_dir: Path, tmp_path: Path, old: str, new: str, words: str
) -> None:
    text = _broken((genomes_dir / "no_bearing/g4").read_text(), old, new)
    path = tmp_path / "bad_genome"
    path.write_text(text)
    with pytest.raises(GenomeError) as info:
        read_original(path)
    message = str(info.value)
    edited_line = text.splitlines().index(new) + 1
    assert message.startswith(f"{path}:{edited_line}: ")
    assert words in message


def test_gru_vector_length_mismatch_is_reported_on_the_gru_line(genomes_dir: Path) -> None:
    text = (genomes_dir / "no_bearing/g4").read_text()
    broken = _broken(text, "[ 0.47487271191779185 ]", "[ 0.47487271191779185 0.5 ]")
    problem = "GRU node 538 vector U has 2 values but 1 genes enter it"
    with pytest.raises(GenomeError, match=rf"g4:\d+: {problem}") as info:
        parse_original(broken, "g4")
    assert f"g4:{_line_of(text, 'nodegru 538')}:" in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("[ 0.47487271191779185 ]", "[ 0.47487271191779185", "missing its closing ']'"),
        ("[ 0.47487271191779185 ]", "0.47487271191779185 ]", "must start with '['"),
        ("[ 0.45539263389324425 ]", "[ 0.45539263389324425 ] 7", "unexpected token '7'"),
        ("nodegru 538 0", "nodegru 538 2", "placement must be 0"),
    ],
)
def test_malformed_gru_lines(genomes_dir: Path, old: str, new: str, words: str) -> None:
    text = _broken((genomes_dir / "no_bearing/g4").read_text(), old, new)
    with pytest.raises(GenomeError, match=r"^g4:\d+: ") as info:
        parse_original(text, "g4")
    assert words in str(info.value)


def test_missing_start_or_end_and_missing_file(genomes_dir: Path, tmp_path: Path) -> None:
    text = (genomes_dir / "no_bearing/g4").read_text()
    with pytest.raises(GenomeError, match="missing 'genomeend"):
        parse_original(text.replace("genomeend 1", ""), "g")
    with pytest.raises(GenomeError, match="^g:1: expected 'genomestart"):
        parse_original(text.replace("genomestart 1", "genome 1"), "g")
    with pytest.raises(GenomeError, match="empty genome file"):
        parse_original("\n\n", "g")
    with pytest.raises(FileNotFoundError, match="nope.txt"):
        load_genome(tmp_path / "nope.txt")


# ---- malformed JSON: the message names the field path
@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda d: d.update(format="other"), "field format: must be 'neatnav-genome'"),
        (lambda d: d.update(version=2), "field version: unsupported version 2"),
        (lambda d: d["nodes"][0].update(kind="sensor"), "field nodes[0].kind: unknown node kind 'sensor'"),
        (lambda d: d["connections"][1].pop("weight"), "field connections[1].weight: missing"),
        (lambda d: d["connections"][1].update(enabled=1), "field connections[1].enabled: must be true or"),
        (lambda d: d["nodes"][6]["gru"].update(U=[1.0, "x"]), "field nodes[6].gru.U[1]: must be a number"),
        (lambda d: d["nodes"][6]["gru"].update(U=[1.0]), "GRU node 245 vector U has 1 values but 2 genes"),
        (lambda d: d["connections"][0].update(out=12345), "refers to missing node 12345"),
        (lambda d: d["traits"][0].update(params=[0.0]), "field traits[0].params: must have 8 values"),
    ],
)
def test_malformed_json_names_the_field(genomes_dir: Path, tmp_path: Path, edit, words: str) -> None:
    data = genome_to_dict(read_original(genomes_dir / "no_bearing/g4"))
    assert data["nodes"][6]["id"] == 245  # the indices used above
    edit(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(GenomeError) as info:
        read_json(path)
    assert str(info.value).startswith(str(path)) and words in str(info.value)


def test_invalid_json_syntax_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{\n "format": "neatnav-genome",\n "version": 1,,\n}')
    with pytest.raises(GenomeError, match=r"bad.json:3: invalid JSON"):
        load_genome(path)
