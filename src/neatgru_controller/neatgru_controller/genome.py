"""The NEAT / NEAT-GRU genome data model (docs/interfaces.md, facts §1).

Plain dataclasses shared by the network code (formats, network, batched) and the search code
(mutation, crossover, species). Nothing here simulates or reads files.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from enum import StrEnum


class NodeKind(StrEnum):
    """The role of a node: bias and input are sensors, output and hidden are neurons, gru a GRU unit."""

    BIAS = "bias"
    INPUT = "input"
    OUTPUT = "output"
    HIDDEN = "hidden"
    GRU = "gru"


# The kinds that are loaded from the sensors (never computed).
SENSOR_KINDS = (NodeKind.BIAS, NodeKind.INPUT)

# Ids, innovations and trait ids are C ints in the original library and int32/int64 in the network
# kernels: anything outside [0, MAX_ID] is refused when a genome is validated (read or written).
MAX_ID = 2**31 - 1


@dataclass
class GruParams:
    """GRU scalars and per-incoming-gene weight vectors (facts §1/§2)."""

    b: float  # candidate bias
    b_u: float  # update-gate bias
    b_r: float  # reset-gate bias
    w: float  # candidate recurrent weight
    w_r: float  # reset-gate recurrent weight
    w_u: float  # update-gate recurrent weight
    # One slot per gene into this node (enabled or not), in gene order.
    U: list[float] = field(default_factory=list)
    U_r: list[float] = field(default_factory=list)
    U_u: list[float] = field(default_factory=list)


@dataclass
class NodeGene:
    """A node gene: id, kind, trait, and the GRU parameters when it is a GRU node."""

    id: int
    kind: NodeKind
    trait_id: int = 0  # 0 = no trait
    gru: GruParams | None = None  # set iff kind is GRU

    @property
    def is_sensor(self) -> bool:
        """True for bias and input nodes (their values are the network inputs, never computed)."""
        return self.kind in SENSOR_KINDS


@dataclass
class ConnectionGene:
    """A connection gene `in_id` -> `out_id`, identified by its innovation number (the historical marking)."""

    innovation: int
    in_id: int
    out_id: int
    weight: float
    enabled: bool = True
    recurrent: bool = False  # kept for the file format; activation ignores it
    trait_id: int = 1
    mutation_num: float = 0.0


@dataclass
class Trait:
    """A NEAT trait: an id and 8 parameters, carried through evolution and the files only."""

    id: int
    params: list[float]  # 8 reals, never affect activation


@dataclass
class Genome:
    """Nodes sorted by id, connections by innovation (the original files keep that order)."""

    id: int
    nodes: list[NodeGene]
    connections: list[ConnectionGene]
    traits: list[Trait] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def copy(self) -> Genome:
        """A deep copy (genes, traits and meta)."""
        return copy.deepcopy(self)

    @property
    def input_ids(self) -> list[int]:
        """Bias and input node ids in node order (bias first in all original files)."""
        return [n.id for n in self.nodes if n.kind in SENSOR_KINDS]

    @property
    def output_ids(self) -> list[int]:
        """Output node ids in node order (left wheel, then right wheel for the controllers)."""
        return [n.id for n in self.nodes if n.kind is NodeKind.OUTPUT]

    @property
    def gru_nodes(self) -> list[NodeGene]:
        """The GRU node genes in node order."""
        return [n for n in self.nodes if n.kind is NodeKind.GRU]

    def node(self, node_id: int) -> NodeGene:
        """The node gene with this id (KeyError if there is none)."""
        for n in self.nodes:
            if n.id == node_id:
                return n
        raise KeyError(node_id)

    def incoming(self, node_id: int) -> list[ConnectionGene]:
        """Genes into `node_id`, enabled or not, in gene order (= GRU slot order)."""
        return [c for c in self.connections if c.out_id == node_id]

    def incoming_map(self) -> dict[int, list[ConnectionGene]]:
        """`incoming(n)` of every node at once (one pass over the genes instead of one per node)."""
        genes: dict[int, list[ConnectionGene]] = {n.id: [] for n in self.nodes}
        for c in self.connections:
            genes.setdefault(c.out_id, []).append(c)
        return genes

    def sort(self) -> None:
        """Restore the canonical order after edits (nodes by id, genes by innovation)."""
        self.nodes.sort(key=lambda n: n.id)
        self.connections.sort(key=lambda c: c.innovation)

    def check_ranges(self, source: str = "genome") -> None:
        """Raise GenomeError for an integer field outside [0, MAX_ID] (they would overflow the kernels)."""
        fields: list[tuple[str, int]] = [("genome id", self.id)]
        fields += [(f"trait {t.id} id", t.id) for t in self.traits]
        for n in self.nodes:
            fields += [(f"node {n.id} id", n.id), (f"node {n.id} trait id", n.trait_id)]
        for c in self.connections:
            label = f"gene {c.innovation}"
            fields += [
                (f"{label} innovation", c.innovation),
                (f"{label} input node", c.in_id),
                (f"{label} output node", c.out_id),
                (f"{label} trait id", c.trait_id),
            ]
        for label, value in fields:
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_ID:
                big = isinstance(value, int) and value.bit_length() > 64
                shown = f"a {value.bit_length()}-bit integer" if big else repr(value)
                raise GenomeError(f"{source}: {label} must be an integer in [0, {MAX_ID}], got {shown}")

    def validate(self, source: str = "genome") -> None:
        """Raise GenomeError if the genome is not self-consistent (or holds an id outside [0, MAX_ID])."""
        self.check_ranges(source)
        ids = [n.id for n in self.nodes]
        if len(set(ids)) != len(ids):
            raise GenomeError(f"{source}: duplicate node id")
        by_id = {n.id: n for n in self.nodes}  # dict lookups: validation stays linear in the genome size
        for c in self.connections:
            for end in (c.in_id, c.out_id):
                if end not in by_id:
                    raise GenomeError(f"{source}: gene {c.innovation} refers to missing node {end}")
            if by_id[c.out_id].is_sensor:
                raise GenomeError(f"{source}: gene {c.innovation} points into sensor node {c.out_id}")
        incoming = self.incoming_map()
        for n in self.nodes:
            if (n.kind is NodeKind.GRU) != (n.gru is not None):
                raise GenomeError(f"{source}: node {n.id} GRU parameters do not match its kind")
            if n.gru is not None:
                m = len(incoming[n.id])
                for name in ("U", "U_r", "U_u"):
                    if len(getattr(n.gru, name)) != m:
                        raise GenomeError(
                            f"{source}: GRU node {n.id} vector {name} has {len(getattr(n.gru, name))} "
                            f"values but {m} genes enter it"
                        )


class GenomeError(ValueError):
    """A malformed or inconsistent genome (message names the file, line and problem)."""
