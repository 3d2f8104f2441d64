"""The reference NEAT-GRU activation of one network, in pure Python (facts §2).

This is the executable specification: it follows the original library step by step (Phase A / Phase B
passes, activation counts, the GRU slot quirk) and is what the compiled kernel in `batched.py` is tested
against. It is slow; use `batched.compile_networks` to run populations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from neatgru_controller.genome import ConnectionGene, Genome, GenomeError, GruParams, NodeKind

STEEPNESS = 4.924273  # the original steepened sigmoid, no shift
MAX_PASSES = 19  # the original gives up silently after 19 passes without every output active


def sigmoid(s: float) -> float:
    """The original's steepened sigmoid 1 / (1 + exp(-4.924273·s)), 0 where exp overflows."""
    try:
        return 1.0 / (1.0 + math.exp(-STEEPNESS * s))
    except OverflowError:  # exp overflows to inf in C (and in the compiled kernel): the sigmoid is 0
        return 0.0


@dataclass
class _Link:
    source: int  # index into the node list
    weight: float  # neuron targets only
    # GRU targets: the slot coefficients the i-th enabled link uses, already multiplied by gene i's
    # enabled flag (the positional quirk, facts §2).
    c_u: float = 0.0
    c_r: float = 0.0
    c_z: float = 0.0


@dataclass
class _Node:
    node_id: int
    kind: NodeKind
    links: list[_Link]
    gru: GruParams | None


def gru_link_coefficients(
    genome: Genome, node_id: int, genes: list[ConnectionGene] | None = None, gru: GruParams | None = None
) -> list[tuple[float, float, float]]:
    """(U, U_r, U_u) coefficient for each *enabled* link into GRU `node_id`, in gene order.

    The i-th enabled input reads slot i, and is dropped when gene i (counting all genes into the node)
    is disabled: coefficient = enabled(gene i) · V[i]. `genes` (= genome.incoming(node_id)) and `gru`
    (the node's parameters) may be passed by callers that already have them (saves two linear scans).
    """
    gru = gru if gru is not None else genome.node(node_id).gru
    assert gru is not None
    genes = genes if genes is not None else genome.incoming(node_id)
    if not len(gru.U) == len(gru.U_r) == len(gru.U_u) == len(genes):
        raise GenomeError(f"genome {genome.id}: GRU {node_id} vectors do not match its {len(genes)} genes")
    n_enabled = sum(g.enabled for g in genes)
    coefficients = []
    for i in range(n_enabled):
        keep = 1.0 if genes[i].enabled else 0.0
        coefficients.append((keep * gru.U[i], keep * gru.U_r[i], keep * gru.U_u[i]))
    return coefficients


class Network:
    """One network with its activation state (a, c, f per node)."""

    def __init__(self, genome: Genome) -> None:
        genome.validate(f"genome {genome.id}")
        index = {n.id: i for i, n in enumerate(genome.nodes)}
        self.nodes: list[_Node] = []
        for n in genome.nodes:
            enabled = [g for g in genome.incoming(n.id) if g.enabled]
            if n.kind is NodeKind.GRU:
                coefficients = gru_link_coefficients(genome, n.id)
                links = [_Link(index[g.in_id], 0.0, *coefficients[i]) for i, g in enumerate(enabled)]
            else:
                links = [_Link(index[g.in_id], g.weight) for g in enabled]
            self.nodes.append(_Node(n.id, n.kind, links, n.gru))
        self.is_sensor = [n.kind in (NodeKind.BIAS, NodeKind.INPUT) for n in self.nodes]
        self.inputs = [i for i, sensor in enumerate(self.is_sensor) if sensor]
        self.outputs = [i for i, n in enumerate(self.nodes) if n.kind is NodeKind.OUTPUT]
        if not self.outputs:
            raise GenomeError(f"genome {genome.id}: no output nodes")
        self.a = [0.0] * len(self.nodes)
        self.c = [0] * len(self.nodes)
        self.f = [False] * len(self.nodes)
        self.passes_last_step = 0

    @property
    def n_inputs(self) -> int:
        """Number of sensor (bias and input) nodes."""
        return len(self.inputs)

    @property
    def n_outputs(self) -> int:
        """Number of output nodes."""
        return len(self.outputs)

    def flush(self) -> None:
        """Zero every activation and GRU state (a new episode)."""
        n = len(self.nodes)
        self.a, self.c, self.f = [0.0] * n, [0] * n, [False] * n

    def _out(self, i: int) -> float:
        return self.a[i] if self.c[i] > 0 else 0.0

    def activate(self, inputs: Sequence[float]) -> list[float]:
        """One control tick: load the (float32) sensors, run the passes, return the outputs' activations."""
        if len(inputs) != len(self.inputs):
            raise ValueError(f"network expects {len(self.inputs)} inputs, got {len(inputs)}")
        for node_index, value in zip(self.inputs, inputs, strict=True):
            self.a[node_index] = float(np.float32(value))  # the controller stores its inputs as float
            self.c[node_index] += 1
        sums = [0.0] * len(self.nodes)
        passes = 0
        while passes == 0 or (passes < MAX_PASSES and any(self.c[o] == 0 for o in self.outputs)):
            passes += 1
            self._phase_a(sums)
            self._phase_b(sums)
        self.passes_last_step = passes
        return [self.a[o] for o in self.outputs]

    def _phase_a(self, sums: list[float]) -> None:
        for i, node in enumerate(self.nodes):
            if self.is_sensor[i]:
                continue
            # Earlier nodes already carry this pass's flag; later ones still carry the previous pass's.
            self.f[i] = any(self.is_sensor[link.source] or self.f[link.source] for link in node.links)
            if node.gru is None:
                total = 0.0
                for link in node.links:
                    total += link.weight * self._out(link.source)
                sums[i] = total
            else:
                self.a[i] = self._gru_update(node, self.a[i])

    def _gru_update(self, node: _Node, h: float) -> float:
        gru = node.gru
        assert gru is not None
        s_u = s_r = s_z = 0.0
        for link in node.links:
            x = self._out(link.source)
            s_u += link.c_u * x
            s_r += link.c_r * x
            s_z += link.c_z * x
        r = sigmoid(s_r + gru.w_r * h + gru.b_r)
        h_candidate = math.tanh(s_u + gru.w * r * h + gru.b)
        z = sigmoid(s_z + gru.w_u * h + gru.b_u)
        return (1.0 - z) * h_candidate + z * h

    def _phase_b(self, sums: list[float]) -> None:
        for i, node in enumerate(self.nodes):
            if self.is_sensor[i] or not self.f[i]:
                continue
            if node.gru is None:
                self.a[i] = sigmoid(sums[i])
            self.c[i] += 1
