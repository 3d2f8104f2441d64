"""A genome in numbers (`neatnav genome show`): node kinds, genes, traits; nothing is simulated."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

from neatgru_controller.formats import FORMAT_LABELS, genome_file_format
from neatgru_controller.genome import Genome, NodeKind


def summary(genome: Genome, path: Path) -> dict[str, Any]:
    """JSON-able counts of a genome read from `path`; `format` is the file's, `converted_from` its origin."""
    kinds = Counter(n.kind.value for n in genome.nodes)
    enabled = sum(c.enabled for c in genome.connections)
    file_format = genome_file_format(path)
    origin = genome.meta.get("source_format", file_format)
    converted = {"converted_from": FORMAT_LABELS.get(origin, origin)} if origin != file_format else {}
    return {
        "file": str(path),
        "format": FORMAT_LABELS[file_format],
        **converted,
        "genome_id": genome.id,
        "nodes": len(genome.nodes),
        "nodes_by_kind": {kind.value: kinds.get(kind.value, 0) for kind in NodeKind},
        "gru_nodes": [n.id for n in genome.gru_nodes],
        "inputs": genome.input_ids,
        "outputs": genome.output_ids,
        "genes": len(genome.connections),
        "genes_enabled": enabled,
        "genes_disabled": len(genome.connections) - enabled,
        "genes_recurrent_flag": sum(c.recurrent for c in genome.connections),
        "traits": len(genome.traits),
        "max_innovation": max((c.innovation for c in genome.connections), default=0),
    }
