"""The settled program of each network in a batch: what one tick runs once the active flags are fixed.

The flags after a flush evolve by the same map in every pass (f_j = OR over the sources of "is a sensor or
f is true", in node order), independently of the input values, so their fixed point is a property of the
topology; `settled_flags` iterates that map from all-false. The kernel switches a robot to this program
after a pass that changed no flag and checks its flags against `active` when it does. A never-active node
passes on 0 for good, so links from one read the state's zero column.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from neatgru_controller.batched_kernel import KIND_GRU, KIND_NEURON, KIND_SENSOR, OP_GRU, OP_NEURON
from neatgru_controller.network import MAX_PASSES


@dataclass(frozen=True)
class SettledProgram:
    """Flat over the G networks of a batch; node indices are local to their network.

    Indices are unsigned: numba then indexes without the negative-index wraparound test, which took more
    time than the arithmetic in the link loops.
    """

    active: np.ndarray  # bool[total nodes]: the fixed point of f (sensors true)
    input_nodes: np.ndarray  # uint32[G, n_inputs]: as in NetworkBatch
    op_start: np.ndarray  # uint32[G + 1]: Phase A ops of network g are op_start[g]:op_start[g+1]
    op_node: np.ndarray  # uint32[P]: the node an op updates, in node order
    op_kind: np.ndarray  # uint8[P]: OP_* (inactive neurons have no op: their sums are never read)
    op_gru: np.ndarray  # uint32[P]: row in gru_params (0 for neurons); inactive GRUs update their h too
    op_link_start: np.ndarray  # uint32[P]: first link of op p, in the neuron or the GRU link arrays
    op_link_end: np.ndarray  # uint32[P]
    neuron_source: np.ndarray  # uint32[Ln]: source of each neuron link, in gene order (or the zero column)
    neuron_weight: np.ndarray  # float64[Ln]
    gru_source: np.ndarray  # uint32[Lg]: source node of each GRU link, in gene order
    gru_coef: np.ndarray  # float64[Lg, 3]: U, U_r, U_u slot coefficients (positional quirk applied)
    fire_start: np.ndarray  # uint32[G + 1]: Phase B nodes of network g are fire_start[g]:fire_start[g+1]
    fire_node: np.ndarray  # uint32[F]: the active non-sensor nodes, in node order
    fire_is_neuron: np.ndarray  # bool[F]: the node is a neuron (sets a = sigmoid(S)); GRUs only count
    passes: np.ndarray  # int32[G]: passes per settled tick: 1, or 19 when some output is never active

    @cached_property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The kernel's program group (batched_kernel.Program), in its order."""
        return (
            self.input_nodes,
            self.active,
            self.op_start,
            self.op_node,
            self.op_kind,
            self.op_gru,
            self.op_link_start,
            self.op_link_end,
            self.neuron_source,
            self.neuron_weight,
            self.gru_source,
            self.gru_coef,
            self.fire_start,
            self.fire_node,
            self.fire_is_neuron,
            self.passes,
        )


def settled_flags(kinds: list[int], incoming: list[list[int]]) -> list[bool]:
    """Fixed point of the Phase A flag map of one network (node kinds, sources of each node's links)."""
    active = [kind == KIND_SENSOR for kind in kinds]
    changed = True
    while changed:
        changed = False
        for j, kind in enumerate(kinds):
            if kind != KIND_SENSOR:
                flag = any(active[s] for s in incoming[j])
                if flag != active[j]:
                    active[j] = flag
                    changed = True
    return active


def compile_settled(
    n_nodes: np.ndarray,
    node_start: np.ndarray,
    node_kind: np.ndarray,
    node_gru: np.ndarray,
    link_start: np.ndarray,
    link_source: np.ndarray,
    link_coef: np.ndarray,
    input_nodes: np.ndarray,
    output_nodes: np.ndarray,
    zero_column: int,
) -> SettledProgram:
    """The settled program of every network of a flattened batch (arrays as in `NetworkBatch`)."""
    all_kinds, all_gru, starts, sources = (a.tolist() for a in (node_kind, node_gru, link_start, link_source))
    active_all: list[bool] = []
    op_start, op_node, op_kind, op_gru, op_link_start, op_link_end = [0], [], [], [], [], []
    neuron_links: list[int] = []
    gru_links: list[int] = []
    live_source = list(sources)  # the zero column replaces never-active sources
    fire_start, fire_node, fire_is_neuron, passes = [0], [], [], []
    for g, (base, n) in enumerate(zip(node_start.tolist(), n_nodes.tolist(), strict=True)):
        kinds = all_kinds[base : base + n]
        links_of = [range(starts[base + j], starts[base + j + 1]) for j in range(n)]
        active = settled_flags(kinds, [[sources[li] for li in links] for links in links_of])
        active_all += active
        for li in range(starts[base], starts[base + n]):
            if not active[sources[li]]:
                live_source[li] = zero_column
        for j, kind in enumerate(kinds):
            if kind == KIND_SENSOR or (kind == KIND_NEURON and not active[j]):
                continue
            links = neuron_links if kind == KIND_NEURON else gru_links
            op_node.append(j)
            op_link_start.append(len(links))
            links += links_of[j]
            op_link_end.append(len(links))
            op_kind.append(OP_NEURON if kind == KIND_NEURON else OP_GRU)
            op_gru.append(0 if kind == KIND_NEURON else all_gru[base + j])
            if active[j]:
                fire_node.append(j)
                fire_is_neuron.append(kind != KIND_GRU)
        op_start.append(len(op_node))
        fire_start.append(len(fire_node))
        passes.append(1 if all(active[o] for o in output_nodes[g].tolist()) else MAX_PASSES)
    source = np.array(live_source, dtype=np.uint32)
    return SettledProgram(
        active=np.array(active_all, dtype=np.bool_),
        input_nodes=input_nodes.astype(np.uint32),
        op_start=np.array(op_start, dtype=np.uint32),
        op_node=np.array(op_node, dtype=np.uint32),
        op_kind=np.array(op_kind, dtype=np.uint8),
        op_gru=np.array(op_gru, dtype=np.uint32),
        op_link_start=np.array(op_link_start, dtype=np.uint32),
        op_link_end=np.array(op_link_end, dtype=np.uint32),
        neuron_source=source[neuron_links],
        neuron_weight=np.ascontiguousarray(link_coef[neuron_links, 0]),
        gru_source=source[gru_links],
        gru_coef=np.ascontiguousarray(link_coef[gru_links]).reshape(-1, 3),
        fire_start=np.array(fire_start, dtype=np.uint32),
        fire_node=np.array(fire_node, dtype=np.uint32),
        fire_is_neuron=np.array(fire_is_neuron, dtype=np.bool_),
        passes=np.array(passes, dtype=np.int32),
    )
