"""Genomes as JSON-able dicts (for checkpoints and worker messages) and as files, written atomically.

The dict is neatgru_controller's genome JSON (`formats.genome_to_dict`): Python float reprs round-trip
exactly, so a checkpoint or a worker restores bit-identical genomes. No pickle anywhere.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from neatgru_controller.formats import format_original, genome_to_dict
from neatgru_controller.formats import genome_from_dict as _from_dict
from neatgru_controller.genome import Genome

from evolution_manager.run.atomic import atomic_write_text

__all__ = ["genome_from_dict", "genome_to_dict", "write_genome_files"]


def genome_from_dict(data: Any, source: str = "genome") -> Genome:
    """A genome from neatnav genome JSON data (GenomeError naming `source`)."""
    return _from_dict(data, source)


def write_genome_files(genome: Genome, stem: Path) -> tuple[Path, Path]:
    """`<stem>.json` (neatnav JSON) and `<stem>.genome` (the original text format), both atomic."""
    stem = Path(stem)
    json_path, original_path = stem.with_suffix(".json"), stem.with_suffix(".genome")
    genome.validate(str(json_path))
    atomic_write_text(json_path, json.dumps(genome_to_dict(genome), indent=1) + "\n")
    atomic_write_text(original_path, format_original(genome))
    return json_path, original_path
