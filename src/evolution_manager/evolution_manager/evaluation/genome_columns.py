"""A compact genome form for work items: the genome JSON with its genes stored column by column.

Worker messages carry a whole population, and the row form (`genome_codec`) repeats eight key names per
gene and prints every float in decimal, which makes encoding, sending and decoding each genome several
times dearer. Here the integer and flag columns are JSON lists and the bulk floats (gene weights and
mutation numbers, the GRU vectors U, U_r, U_u of each GRU node in node order) one base64 block of
little-endian float64: exact by construction, and encoded and decoded by numpy. A worker rebuilds a
bit-identical genome. Decoding checks the types column by column and then runs `Genome.validate`;
errors name the field.
"""

from __future__ import annotations

import base64
import binascii
import dataclasses
import math
from collections import Counter
from collections.abc import Callable
from typing import Any

import neatgru_controller.genome as model
import numpy as np
from neatgru_controller.formats import N_TRAIT_PARAMS, genome_to_dict
from neatgru_controller.genome import Genome, GenomeError

COLUMNS_FORMAT = "neatnav-genome-columns"
# (column, ConnectionGene field, value check): the row form's keys in the row form's order.
_GENE_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("innovation", "innovation", "int"),
    ("in", "in_id", "int"),
    ("out", "out_id", "int"),
    ("weight", "weight", "block"),
    ("enabled", "enabled", "bool"),
    ("recurrent", "recurrent", "bool"),
    ("trait_id", "trait_id", "int"),
    ("mutation_num", "mutation_num", "block"),
)
_GRU_FIELDS = [f.name for f in dataclasses.fields(model.GruParams)]
_GRU_SCALARS, _GRU_VECTORS = _GRU_FIELDS[:6], _GRU_FIELDS[6:]  # b, b_u, b_r, w, w_r, w_u; U, U_r, U_u


def genome_to_columns(genome: Genome) -> dict[str, Any]:
    """The column form of a genome (format neatnav-genome-columns): genes as parallel lists."""
    genes = genome.connections
    data = genome_to_dict(dataclasses.replace(genome, connections=[]))  # the genes are added as columns
    floats = [c.weight for c in genes] + [c.mutation_num for c in genes]
    for node in data["nodes"]:
        if "gru" in node:
            node["gru"] = dict(node["gru"])  # (the row dict shares the genome's lists)
            for name in _GRU_VECTORS:
                floats += node["gru"].pop(name)
    data["format"] = COLUMNS_FORMAT
    data["connections"] = {
        col: [getattr(c, attr) for c in genes] for col, attr, check in _GENE_COLUMNS if check != "block"
    }
    data["floats"] = base64.b64encode(np.array(floats, dtype="<f8").tobytes()).decode("ascii")
    return data


def _float_block(data: Any, source: str) -> list[float]:
    text = _field(data, "floats", source, "")
    try:
        raw = base64.b64decode(text, validate=True) if isinstance(text, str) else b"?"
    except binascii.Error:
        raw = b"?"
    if len(raw) % 8:
        raise GenomeError(f"{source}: field floats: must be base64 text of little-endian float64 values")
    block = np.frombuffer(raw, dtype="<f8")
    bad = np.flatnonzero(~np.isfinite(block))
    if bad.size:
        raise GenomeError(f"{source}: field floats[{bad[0]}]: must be finite, got {block[bad[0]]!r}")
    return block.tolist()  # Python floats, bit for bit the encoded ones


def _is_int(v: Any) -> bool:
    return type(v) is int  # JSON integers decode as int exactly (never bool)


def _is_bool(v: Any) -> bool:
    return type(v) is bool


def _is_float(v: Any) -> bool:
    return (type(v) is float or type(v) is int) and math.isfinite(v)


_CHECKS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "int": (_is_int, "an integer"),
    "bool": (_is_bool, "true or false"),
    "float": (_is_float, "a finite number"),
}


def _field(obj: Any, key: str, source: str, path: str) -> Any:
    if not isinstance(obj, dict) or key not in obj:
        raise GenomeError(f"{source}: field {path}{key}: missing")
    return obj[key]


def _values(obj: Any, key: str, check: str, source: str, path: str) -> list[Any]:
    """A list field whose items all pass `check` (floats come back as float, ints stay int)."""
    values = _field(obj, key, source, path)
    test, what = _CHECKS[check]
    if not isinstance(values, list):
        raise GenomeError(f"{source}: field {path}{key}: must be a list")
    if not all(map(test, values)):  # the fast path; look for the culprit only on failure
        i, v = next((i, v) for i, v in enumerate(values) if not test(v))
        raise GenomeError(f"{source}: field {path}{key}[{i}]: must be {what}, got {v!r}")
    return list(map(float, values)) if check == "float" else values


def _scalar(obj: Any, key: str, check: str, source: str, path: str) -> Any:
    value = _field(obj, key, source, path)
    test, what = _CHECKS[check]
    if not test(value):
        raise GenomeError(f"{source}: field {path}{key}: must be {what}, got {value!r}")
    return float(value) if check == "float" else value


def _node(entry: Any, source: str, path: str) -> model.NodeGene:
    try:
        kind = model.NodeKind(_field(entry, "kind", source, path))
    except ValueError:
        raise GenomeError(f"{source}: field {path}kind: unknown node kind {entry['kind']!r}") from None
    gru = None
    if kind is model.NodeKind.GRU:
        g = _field(entry, "gru", source, path)
        gp = f"{path}gru."
        # The vectors come from the float block (see genome_from_columns).
        gru = model.GruParams(**{k: _scalar(g, k, "float", source, gp) for k in _GRU_SCALARS})
    elif "gru" in entry:
        raise GenomeError(f"{source}: field {path}gru: only GRU nodes carry GRU parameters")
    return model.NodeGene(
        id=_scalar(entry, "id", "int", source, path),
        kind=kind,
        trait_id=_scalar(entry, "trait_id", "int", source, path),
        gru=gru,
    )


def genome_from_columns(data: Any, source: str = "genome", *, validate: bool = True) -> Genome:
    """A genome from its column form; `validate=False` checks the structure only (the caller validates)."""
    if _field(data, "format", source, "") != COLUMNS_FORMAT:
        raise GenomeError(f"{source}: field format: must be {COLUMNS_FORMAT!r}, got {data['format']!r}")
    meta = _field(data, "meta", source, "")
    if not isinstance(meta, dict):
        raise GenomeError(f"{source}: field meta: must be an object")
    traits_data = _field(data, "traits", source, "")
    if not isinstance(traits_data, list):
        raise GenomeError(f"{source}: field traits: must be a list")
    traits = []
    for i, t in enumerate(traits_data):
        params = _values(t, "params", "float", source, f"traits[{i}].")
        if len(params) != N_TRAIT_PARAMS:
            raise GenomeError(f"{source}: field traits[{i}].params: must have {N_TRAIT_PARAMS} values")
        traits.append(model.Trait(id=_scalar(t, "id", "int", source, f"traits[{i}]."), params=params))
    nodes_data = _field(data, "nodes", source, "")
    if not isinstance(nodes_data, list):
        raise GenomeError(f"{source}: field nodes: must be a list")
    nodes = [_node(n, source, f"nodes[{i}].") for i, n in enumerate(nodes_data)]
    columns = _field(data, "connections", source, "")
    listed = {
        col: _values(columns, col, check, source, "connections.")
        for col, _, check in _GENE_COLUMNS
        if check != "block"
    }
    if len({len(v) for v in listed.values()}) > 1:
        raise GenomeError(f"{source}: field connections: columns of different lengths")
    n_genes = len(listed["innovation"])
    floats = _float_block(data, source)
    genes_into = Counter(listed["out"])
    gru_nodes = [n for n in nodes if n.gru is not None]
    expected = 2 * n_genes + 3 * sum(genes_into[n.id] for n in gru_nodes)
    if len(floats) != expected:
        raise GenomeError(
            f"{source}: field floats: holds {len(floats)} values, the genes and GRU nodes need {expected}"
        )
    listed["weight"], listed["mutation_num"] = floats[:n_genes], floats[n_genes : 2 * n_genes]
    at = 2 * n_genes
    for node in gru_nodes:
        m = genes_into[node.id]  # one slot per gene into the node, in gene order
        gru = node.gru
        assert gru is not None  # gru_nodes holds the nodes with GRU parameters
        gru.U, gru.U_r, gru.U_u = (
            floats[at : at + m],
            floats[at + m : at + 2 * m],
            floats[at + 2 * m : at + 3 * m],
        )
        at += 3 * m
    values = [listed[col] for col, _, _ in _GENE_COLUMNS]
    genes = [model.ConnectionGene(*row) for row in zip(*values, strict=True)]
    genome = Genome(
        id=_scalar(data, "id", "int", source, ""),
        nodes=nodes,
        connections=genes,
        traits=traits,
        meta=dict(meta),
    )
    if validate:
        genome.validate(source)
    if [n.id for n in nodes] != sorted(n.id for n in nodes):
        raise GenomeError(f"{source}: field nodes: not sorted by id")
    return genome
