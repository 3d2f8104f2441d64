"""The column form of genomes in work items: exact round trips, errors that name the field."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.evaluation.genome_columns import genome_from_columns, genome_to_columns
from neatgru_controller.formats import genome_from_dict, genome_to_dict, read_original
from neatgru_controller.genome import GenomeError

NAMES = [f"bearing_neat_gru/g{i}" for i in range(1, 6)] + ["no_bearing/g4", "start_genome_bearing"]


@pytest.mark.parametrize("name", NAMES)
def test_columns_round_trip_exactly_through_json(genomes_dir: Path, name: str) -> None:
    genome = read_original(genomes_dir / name)
    text = json.dumps(genome_to_columns(genome))
    back = genome_from_columns(json.loads(text), "work item genome")
    # What the row form (the former work item genome) gives back, every float bit for bit (no NaN here):
    assert back == genome_from_dict(json.loads(json.dumps(genome_to_dict(genome))), "row form")
    assert (back.nodes, back.connections, back.traits) == (genome.nodes, genome.connections, genome.traits)
    assert len(text) < 0.75 * len(json.dumps(genome_to_dict(genome)))  # the point of the column form


def test_bad_columns_name_the_field(genomes_dir: Path) -> None:
    data = genome_to_columns(read_original(genomes_dir / "bearing_neat_gru/g1"))
    cases = [
        (("connections", "innovation", 3), 1.5, r"connections\.innovation\[3\]: must be an integer"),
        (("connections", "enabled", 1), 1, r"connections\.enabled\[1\]: must be true or false"),
        (("connections", "out", 2), 9999, "missing node 9999"),
        (("nodes", 0, "kind"), "cortex", r"nodes\[0\]\.kind: unknown node kind"),
    ]
    for (top, key, index), value, message in cases:
        broken = json.loads(json.dumps(data))
        broken[top][key][index] = value
        with pytest.raises(GenomeError, match=message):
            genome_from_columns(broken, "work item genome")
    short = json.loads(json.dumps(data))
    short["connections"]["innovation"].pop()
    with pytest.raises(GenomeError, match="columns of different lengths"):
        genome_from_columns(short, "work item genome")
    blocks = [
        ("not base64!", "must be base64 text"),
        (base64.b64encode(np.array([0.5, math.inf]).tobytes()).decode(), r"floats\[1\]: must be finite"),
        (base64.b64encode(np.zeros(3).tobytes()).decode(), "holds 3 values"),
    ]
    for block, message in blocks:
        with pytest.raises(GenomeError, match=message):
            genome_from_columns({**data, "floats": block}, "work item genome")
    with pytest.raises(GenomeError, match="field format"):
        genome_from_columns({**data, "format": "neatnav-genome"}, "work item genome")
