"""Genome files: the original NEAT-GRU text format (facts §1) and our versioned JSON format.

Both readers validate everything a user could get wrong and raise `GenomeError` (a ValueError) naming the
file, the line (text) or field (JSON) and the problem.
"""

from __future__ import annotations

import builtins
import json
import math
from pathlib import Path
from typing import Any

from neatgru_controller.genome import (
    ConnectionGene,
    Genome,
    GenomeError,
    GruParams,
    NodeGene,
    NodeKind,
    Trait,
)

JSON_FORMAT = "neatnav-genome"
JSON_VERSION = 1
N_TRAIT_PARAMS = 8
MAX_GENOME_BYTES = 64 << 20  # the largest evolved genomes are a few kB

# Original (type, placement) pairs. type: 0 neuron, 1 sensor; placement: 0 hidden, 1 input, 2 output, 3 bias.
_KIND_BY_TYPE_PLACEMENT = {
    (1, 3): NodeKind.BIAS,
    (1, 1): NodeKind.INPUT,
    (0, 2): NodeKind.OUTPUT,
    (0, 0): NodeKind.HIDDEN,
}
_TYPE_PLACEMENT_BY_KIND = {kind: tp for tp, kind in _KIND_BY_TYPE_PLACEMENT.items()}
_GRU_SCALARS = ("b", "b_u", "b_r", "w", "w_r", "w_u")
_GRU_VECTORS = ("U", "U_r", "U_u")


# ----------------------------------------------------------------------------------------------- text


class _Line:
    """Tokens of one line plus where they came from, for error messages."""

    def __init__(self, source: str, number: int, tokens: list[str]) -> None:
        self.source, self.number, self.tokens = source, number, tokens

    def error(self, problem: str) -> GenomeError:
        return GenomeError(f"{self.source}:{self.number}: {problem}")

    def int_at(self, index: int, field: str) -> int:
        try:
            return int(self.tokens[index])
        except ValueError:
            raise self.error(f"{field} must be an integer, got {self.tokens[index]!r}") from None

    def float_at(self, index: int, field: str) -> float:
        try:
            value = float(self.tokens[index])
        except ValueError:
            raise self.error(f"{field} must be a number, got {self.tokens[index]!r}") from None
        if not math.isfinite(value):
            raise self.error(f"{field} must be finite, got {self.tokens[index]!r}")
        return value

    def flag_at(self, index: int, field: str) -> bool:
        value = self.int_at(index, field)
        if value not in (0, 1):
            raise self.error(f"{field} must be 0 or 1, got {value}")
        return bool(value)

    def expect_count(self, count: int, what: str) -> None:
        if len(self.tokens) != count:
            raise self.error(f"{what} needs {count} fields, got {len(self.tokens)}")


def _parse_trait(line: _Line) -> Trait:
    line.expect_count(2 + N_TRAIT_PARAMS, "trait line (trait <id> p1..p8)")
    return Trait(
        id=line.int_at(1, "trait id"),
        params=[line.float_at(i, f"trait parameter {i - 1}") for i in range(2, 2 + N_TRAIT_PARAMS)],
    )


def _parse_node(line: _Line) -> NodeGene:
    line.expect_count(5, "node line (node <id> <trait_id> <type> <placement>)")
    type_code, placement = line.int_at(3, "node type"), line.int_at(4, "node placement")
    kind = _KIND_BY_TYPE_PLACEMENT.get((type_code, placement))
    if kind is None:
        raise line.error(f"node type {type_code} with placement {placement} is not a valid combination")
    return NodeGene(id=line.int_at(1, "node id"), kind=kind, trait_id=line.int_at(2, "node trait id"))


def _parse_bracketed(line: _Line, start: int, name: str) -> tuple[list[float], int]:
    """Parse `[ v1 v2 … ]` from token `start`; returns the values and the index after `]`."""
    tokens = line.tokens
    if start >= len(tokens) or tokens[start] != "[":
        raise line.error(f"GRU vector {name} must start with '['")
    values: list[float] = []
    index = start + 1
    while index < len(tokens) and tokens[index] != "]":
        if tokens[index] == "[":
            raise line.error(f"GRU vector {name} is missing its closing ']'")
        values.append(line.float_at(index, f"GRU {name}[{len(values)}]"))
        index += 1
    if index >= len(tokens):
        raise line.error(f"GRU vector {name} is missing its closing ']'")
    return values, index + 1


def _parse_nodegru(line: _Line) -> NodeGene:
    if len(line.tokens) < 3 + len(_GRU_SCALARS) + 6:
        raise line.error("nodegru line needs <id> <placement> b b_u b_r w w_r w_u [ U ] [ U_r ] [ U_u ]")
    node_id = line.int_at(1, "nodegru id")
    placement = line.int_at(2, "nodegru placement")
    if placement != 0:
        raise line.error(f"nodegru placement must be 0 (hidden), got {placement}")
    scalars = {name: line.float_at(3 + i, f"GRU {name}") for i, name in enumerate(_GRU_SCALARS)}
    index = 3 + len(_GRU_SCALARS)
    vectors: dict[str, list[float]] = {}
    for name in _GRU_VECTORS:
        vectors[name], index = _parse_bracketed(line, index, name)
    if index != len(line.tokens):
        raise line.error(f"unexpected token {line.tokens[index]!r} after the GRU vectors")
    params: dict[str, Any] = {**scalars, **vectors}
    return NodeGene(id=node_id, kind=NodeKind.GRU, trait_id=0, gru=GruParams(**params))


def _parse_gene(line: _Line) -> ConnectionGene:
    line.expect_count(
        9, "gene line (gene <trait_id> <in> <out> <weight> <recurrent> <innovation> <mutation_num> <enabled>)"
    )
    return ConnectionGene(
        trait_id=line.int_at(1, "gene trait id"),
        in_id=line.int_at(2, "gene input node"),
        out_id=line.int_at(3, "gene output node"),
        weight=line.float_at(4, "gene weight"),
        recurrent=line.flag_at(5, "gene recurrent flag"),
        innovation=line.int_at(6, "gene innovation"),
        mutation_num=line.float_at(7, "gene mutation_num"),
        enabled=line.flag_at(8, "gene enabled flag"),
    )


def parse_original(text: str, source: str = "<genome>") -> Genome:
    """Parse the original text format; `source` names the file in error messages."""
    lines = [_Line(source, i + 1, raw.split()) for i, raw in enumerate(text.splitlines())]
    lines = [line for line in lines if line.tokens]
    if not lines:
        raise GenomeError(f"{source}: empty genome file")
    first, last = lines[0], lines[-1]
    if first.tokens[0] != "genomestart":
        raise first.error(f"expected 'genomestart <id>', got {first.tokens[0]!r}")
    first.expect_count(2, "genomestart line")
    genome_id = first.int_at(1, "genome id")
    if last.tokens[0] != "genomeend" or last is first:
        raise last.error("missing 'genomeend <id>' as the last line")
    last.expect_count(2, "genomeend line")
    if last.int_at(1, "genome id") != genome_id:
        raise last.error(f"genomeend id {last.tokens[1]} does not match genomestart id {genome_id}")

    traits: list[Trait] = []
    nodes: list[NodeGene] = []
    genes: list[ConnectionGene] = []
    node_line: dict[int, _Line] = {}
    gene_line: list[_Line] = []
    for line in lines[1:-1]:
        keyword = line.tokens[0]
        if keyword == "trait":
            traits.append(_parse_trait(line))
        elif keyword in ("node", "nodegru"):
            node = _parse_node(line) if keyword == "node" else _parse_nodegru(line)
            if node.id in node_line:
                raise line.error(f"duplicate node id {node.id} (first on line {node_line[node.id].number})")
            node_line[node.id] = line
            nodes.append(node)
        elif keyword == "gene":
            genes.append(_parse_gene(line))
            gene_line.append(line)
        else:
            raise line.error(f"unknown token {keyword!r} (expected trait, node, nodegru or gene)")

    _check_references(nodes, genes, gene_line, node_line)
    meta = {"source": source, "source_format": "original-text"}
    genome = Genome(id=genome_id, nodes=nodes, connections=genes, traits=traits, meta=meta)
    genome.check_ranges(source)
    # The original library keeps file order; we require the canonical order so that slot order is defined.
    if [n.id for n in nodes] != sorted(n.id for n in nodes):
        raise GenomeError(f"{source}: nodes are not sorted by id")
    return genome


def _check_references(
    nodes: list[NodeGene], genes: list[ConnectionGene], gene_line: list[_Line], node_line: dict[int, _Line]
) -> None:
    kinds = {n.id: n.kind for n in nodes}
    incoming: dict[int, int] = {}
    for gene, line in zip(genes, gene_line, strict=True):
        for end, role in ((gene.in_id, "input"), (gene.out_id, "output")):
            if end not in kinds:
                raise line.error(f"gene {gene.innovation} {role} node {end} does not exist")
        if kinds[gene.out_id] in (NodeKind.BIAS, NodeKind.INPUT):
            raise line.error(f"gene {gene.innovation} points into sensor node {gene.out_id}")
        incoming[gene.out_id] = incoming.get(gene.out_id, 0) + 1
    for node in nodes:
        if node.gru is None:
            continue
        expected = incoming.get(node.id, 0)
        for name in _GRU_VECTORS:
            got = len(getattr(node.gru, name))
            if got != expected:
                raise node_line[node.id].error(
                    f"GRU node {node.id} vector {name} has {got} values but {expected} genes enter it"
                )


def _check_size(path: Path) -> None:
    size = path.stat().st_size
    if size > MAX_GENOME_BYTES:
        raise GenomeError(f"{path}: {size} bytes, larger than the {MAX_GENOME_BYTES}-byte limit for a genome")


def read_original(path: str | Path) -> Genome:
    """Read a genome in the original NEAT-GRU text format (ASCII; GenomeError naming file and line)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"genome file not found: {path}")
    _check_size(path)
    try:
        text = path.read_text(encoding="ascii")
    except UnicodeDecodeError as exc:
        raise GenomeError(f"{path}: not an ASCII genome text file (byte {exc.start})") from None
    return parse_original(text, str(path))


def _g17(value: float) -> str:
    # The original library writes doubles with 17 significant digits; this makes round trips exact.
    return f"{value:.17g}"


def format_original(genome: Genome) -> str:
    """The original text; byte-identical to the library's output for files it wrote."""
    out = [f"genomestart {genome.id}"]
    for trait in genome.traits:
        # Traits are printed with the default stream precision (6 digits), each value followed by a space.
        out.append(f"trait {trait.id} " + "".join(f"{p:g} " for p in trait.params))
    for node in genome.nodes:
        if node.gru is None:
            type_code, placement = _TYPE_PLACEMENT_BY_KIND[node.kind]
            out.append(f"node {node.id} {node.trait_id} {type_code} {placement}")
        else:
            gru = node.gru
            parts = [f"nodegru {node.id} 0"] + [_g17(getattr(gru, name)) for name in _GRU_SCALARS]
            for name in _GRU_VECTORS:
                parts += ["["] + [_g17(v) for v in getattr(gru, name)] + ["]"]
            out.append(" ".join(parts))
    for c in genome.connections:
        out.append(
            f"gene {c.trait_id} {c.in_id} {c.out_id} {_g17(c.weight)} {int(c.recurrent)} {c.innovation} "
            f"{_g17(c.mutation_num)} {int(c.enabled)}"
        )
    out.append(f"genomeend {genome.id}")
    return "\n".join(out) + "\n"


def write_original(genome: Genome, path: str | Path) -> None:
    """Validate `genome`, then write it in the original text format (ASCII)."""
    genome.validate(str(path))
    Path(path).write_text(format_original(genome), encoding="ascii")


# ----------------------------------------------------------------------------------------------- JSON


def genome_to_dict(genome: Genome) -> dict[str, Any]:
    """The versioned JSON document of `genome` (format, version, id, meta, traits, nodes, connections)."""
    nodes = []
    for node in genome.nodes:
        entry: dict[str, Any] = {"id": node.id, "kind": node.kind.value, "trait_id": node.trait_id}
        if node.gru is not None:
            entry["gru"] = {name: getattr(node.gru, name) for name in _GRU_SCALARS + _GRU_VECTORS}
        nodes.append(entry)
    return {
        "format": JSON_FORMAT,
        "version": JSON_VERSION,
        "id": genome.id,
        # Provenance: whatever the genome carries (source file, source format, run, generation...).
        "meta": {"written_by": "neatnav", **genome.meta},
        "traits": [{"id": t.id, "params": t.params} for t in genome.traits],
        "nodes": nodes,
        "connections": [
            {
                "innovation": c.innovation,
                "in": c.in_id,
                "out": c.out_id,
                "weight": c.weight,
                "enabled": c.enabled,
                "recurrent": c.recurrent,
                "trait_id": c.trait_id,
                "mutation_num": c.mutation_num,
            }
            for c in genome.connections
        ],
    }


class _Fields:
    """Typed access to a JSON object with errors that name the file and field path."""

    def __init__(self, source: str, path: str, obj: Any) -> None:
        if not isinstance(obj, dict):
            raise GenomeError(f"{source}: field {path or '<top>'} must be an object")
        self.source, self.path, self.obj = source, path, obj

    def error(self, key: str, problem: str) -> GenomeError:
        return GenomeError(f"{self.source}: field {self._name(key)}: {problem}")

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def get(self, key: str) -> Any:
        if key not in self.obj:
            raise self.error(key, "missing")
        return self.obj[key]

    def int(self, key: str) -> int:
        value = self.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {value!r}")
        return value

    def float(self, key: str) -> float:
        return _as_float(self.get(key), lambda problem: self.error(key, problem))

    def bool(self, key: str) -> bool:
        value = self.get(key)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def floats(self, key: str) -> list[builtins.float]:  # `float` here is the method above
        value = self.get(key)
        if not isinstance(value, list):
            raise self.error(key, "must be a list of numbers")
        return [_as_float(v, lambda p, i=i: self.error(f"{key}[{i}]", p)) for i, v in enumerate(value)]

    def objects(self, key: str) -> list[_Fields]:
        value = self.get(key)
        if not isinstance(value, list):
            raise self.error(key, "must be a list")
        return [_Fields(self.source, f"{self._name(key)}[{i}]", item) for i, item in enumerate(value)]


def _as_float(value: Any, error: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise error(f"must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        raise error(f"must be finite, got a {int(value).bit_length()}-bit integer") from None
    if not math.isfinite(number):
        raise error(f"must be finite, got {value!r}")
    return number


def genome_from_dict(data: Any, source: str = "<genome>") -> Genome:
    """The genome of a JSON document, validated; GenomeError naming `source` and the bad field."""
    top = _Fields(source, "", data)
    if top.get("format") != JSON_FORMAT:
        raise top.error("format", f"must be {JSON_FORMAT!r}, got {top.get('format')!r}")
    if top.int("version") != JSON_VERSION:
        raise top.error("version", f"unsupported version {top.get('version')} (this reader: {JSON_VERSION})")
    meta = top.get("meta")
    if not isinstance(meta, dict):
        raise top.error("meta", "must be an object")
    traits = []
    for t in top.objects("traits"):
        params = t.floats("params")
        if len(params) != N_TRAIT_PARAMS:
            raise t.error("params", f"must have {N_TRAIT_PARAMS} values, got {len(params)}")
        traits.append(Trait(id=t.int("id"), params=params))
    nodes = [_node_from_fields(n) for n in top.objects("nodes")]
    connections = [
        ConnectionGene(
            innovation=c.int("innovation"),
            in_id=c.int("in"),
            out_id=c.int("out"),
            weight=c.float("weight"),
            enabled=c.bool("enabled"),
            recurrent=c.bool("recurrent"),
            trait_id=c.int("trait_id"),
            mutation_num=c.float("mutation_num"),
        )
        for c in top.objects("connections")
    ]
    genome = Genome(id=top.int("id"), nodes=nodes, connections=connections, traits=traits, meta=dict(meta))
    genome.validate(source)
    if [n.id for n in nodes] != sorted(n.id for n in nodes):
        raise GenomeError(f"{source}: field nodes: not sorted by id")
    return genome


def _node_from_fields(n: _Fields) -> NodeGene:
    try:
        kind = NodeKind(n.get("kind"))
    except ValueError:
        raise n.error("kind", f"unknown node kind {n.get('kind')!r}") from None
    gru = None
    if kind is NodeKind.GRU:
        g = _Fields(n.source, f"{n.path}.gru", n.get("gru"))
        params: dict[str, Any] = {name: g.float(name) for name in _GRU_SCALARS}
        params.update({name: g.floats(name) for name in _GRU_VECTORS})
        gru = GruParams(**params)
    elif "gru" in n.obj:
        raise n.error("gru", f"only GRU nodes carry GRU parameters (kind is {kind.value})")
    return NodeGene(id=n.int("id"), kind=kind, trait_id=n.int("trait_id"), gru=gru)


def read_json(path: str | Path) -> Genome:
    """Read a genome in the neatnav JSON format (GenomeError naming the file and the problem)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"genome file not found: {path}")
    _check_size(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise GenomeError(f"{path}:{exc.lineno}: invalid JSON: {exc.msg}") from None
    except UnicodeDecodeError as exc:
        raise GenomeError(f"{path}: not UTF-8 text ({exc.reason})") from None
    except RecursionError:
        raise GenomeError(f"{path}: invalid JSON: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer literal longer than Python converts
        raise GenomeError(f"{path}: invalid JSON: {exc}") from None
    return genome_from_dict(data, str(path))


def write_json(genome: Genome, path: str | Path) -> None:
    """Validate `genome`, then write it as indented JSON (floats round-trip exactly)."""
    genome.validate(str(path))
    # Python floats print as the shortest repr that parses back exactly, so JSON round trips are lossless.
    Path(path).write_text(json.dumps(genome_to_dict(genome), indent=1) + "\n", encoding="utf-8")


# ----------------------------------------------------------------------------------------------- either


# What `neatnav genome show` calls each format (the keys are those of meta["source_format"]).
FORMAT_LABELS = {
    JSON_FORMAT: "neatnav JSON (neatnav-genome)",
    "original-text": "original NEAT-GRU text (genomestart ... genomeend)",
}


def genome_file_format(path: str | Path) -> str:
    """`JSON_FORMAT` or "original-text", sniffed from the first non-blank character of the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"genome file not found: {path}")
    with path.open("rb") as handle:
        head = handle.read(256).lstrip()
    return JSON_FORMAT if head.startswith(b"{") else "original-text"


def load_genome(path: str | Path) -> Genome:
    """Read a genome in either format (original text or neatnav JSON), sniffing the file."""
    return read_json(path) if genome_file_format(path) == JSON_FORMAT else read_original(path)


def save_genome(genome: Genome, path: str | Path) -> None:
    """Write JSON for *.json, the original text format otherwise."""
    if Path(path).suffix.lower() == ".json":
        write_json(genome, path)
    else:
        write_original(genome, path)
