"""A population of NEAT-GRU networks of different topologies stepped as one compiled call.

`compile_networks(genomes)` flattens the networks into arrays (node order, incoming-link lists, GRU
parameters and the slot coefficients of the positional quirk); `NetworkBatch.activate` advances R robots,
each running the network `net_index[r]`, with one numba kernel (prange over robots). The semantics are
exactly those of `network.Network` (tests compare them to 1e-12 on every shared genome).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from neatgru_controller.genome import Genome, GenomeError, NodeKind
from neatgru_controller.network import MAX_PASSES, STEEPNESS, gru_link_coefficients

KIND_SENSOR, KIND_NEURON, KIND_GRU = 0, 1, 2


@dataclass(frozen=True)
class NetworkBatch:
    """Flat arrays of G networks. Node indices in link/input/output arrays are local to their network."""

    n_inputs: int
    n_outputs: int
    n_nodes: np.ndarray  # int32[G]
    node_start: np.ndarray  # int32[G]: first node of network g in the node arrays
    node_kind: np.ndarray  # int8[total]: KIND_*
    node_ids: np.ndarray  # int64[total]: genome node ids (for debugging and tests)
    node_gru: np.ndarray  # int32[total]: row in gru_params, -1 for non-GRU nodes
    link_start: np.ndarray  # int32[total + 1]: incoming links of node j are link_start[j]:link_start[j+1]
    link_source: np.ndarray  # int32[L]: local index of the source node
    link_coef: np.ndarray  # float64[L, 3]: neuron target: (weight, 0, 0); GRU target: (U, U_r, U_u) slots
    gru_params: np.ndarray  # float64[n_gru, 6]: b, b_u, b_r, w, w_r, w_u
    input_nodes: np.ndarray  # int32[G, n_inputs]
    output_nodes: np.ndarray  # int32[G, n_outputs]
    genome_ids: tuple[int, ...]

    @property
    def n_networks(self) -> int:
        return len(self.n_nodes)

    @property
    def max_nodes(self) -> int:
        return int(self.n_nodes.max())

    def new_state(self, net_index: Sequence[int] | np.ndarray) -> NetworkState:
        """Flushed state for R robots; robot r runs network net_index[r]."""
        index = np.ascontiguousarray(net_index, dtype=np.int32)
        if index.ndim != 1:
            raise ValueError("net_index must be a 1-D array of network indices")
        if index.size and (index.min() < 0 or index.max() >= self.n_networks):
            raise ValueError(f"net_index values must lie in 0..{self.n_networks - 1}")
        shape = (index.size, self.max_nodes)
        return NetworkState(
            net_index=index,
            activation=np.zeros(shape),
            out=np.zeros(shape),
            count=np.zeros(shape, dtype=np.int32),
            active=np.zeros(shape, dtype=np.bool_),
            sums=np.zeros(shape),
            passes=np.zeros(index.size, dtype=np.int32),
        )

    def activate(self, state: NetworkState, inputs: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray:
        """One control tick for every robot: float64[R, n_inputs] sensor values -> float64[R, n_outputs].

        Robots with `skip[r]` true (e.g. episodes already done) are left untouched and output 0.5, which
        the controller maps to a wheel speed of 0.
        """
        values = np.ascontiguousarray(inputs, dtype=np.float64)
        if skip is None:
            skip_mask = np.zeros(state.n_robots, dtype=np.bool_)
        else:
            skip_mask = np.ascontiguousarray(skip, dtype=np.bool_)
            if skip_mask.shape != (state.n_robots,):
                raise ValueError(f"skip must have shape ({state.n_robots},), got {skip_mask.shape}")
        if values.shape != (state.n_robots, self.n_inputs):
            expected = (state.n_robots, self.n_inputs)
            raise ValueError(f"inputs must have shape {expected}, got {values.shape}")
        outputs = np.empty((state.n_robots, self.n_outputs))
        _activate_kernel(
            self.node_start, self.n_nodes, self.node_kind, self.node_gru, self.link_start, self.link_source,
            self.link_coef, self.gru_params, self.input_nodes, self.output_nodes, state.net_index,
            state.activation, state.out, state.count, state.active, state.sums, state.passes, values,
            skip_mask, outputs,
        )  # fmt: skip
        return outputs


@dataclass
class NetworkState:
    """Activation a, activation count c and active flag f of every node, one row per robot."""

    net_index: np.ndarray  # int32[R]
    activation: np.ndarray  # float64[R, max_nodes]
    out: np.ndarray  # float64[R, max_nodes]: what each node passes on, a if c > 0 else 0
    count: np.ndarray  # int32[R, max_nodes]
    active: np.ndarray  # bool[R, max_nodes]
    sums: np.ndarray  # float64[R, max_nodes], scratch for the neuron sums of a pass
    passes: np.ndarray  # int32[R]: passes the last step needed (19 = gave up)

    @property
    def n_robots(self) -> int:
        return len(self.net_index)

    def flush(self, robots: np.ndarray | None = None) -> None:
        """Zero a, c and f (all robots, or the given indices / boolean mask)."""
        rows = slice(None) if robots is None else robots
        self.activation[rows] = 0.0
        self.out[rows] = 0.0
        self.count[rows] = 0
        self.active[rows] = False
        self.passes[rows] = 0


def compile_networks(genomes: Sequence[Genome]) -> NetworkBatch:
    """Flatten genomes (all with the same input and output counts) into one NetworkBatch."""
    if not genomes:
        raise ValueError("compile_networks needs at least one genome")
    n_inputs, n_outputs = len(genomes[0].input_ids), len(genomes[0].output_ids)
    kinds: list[int] = []
    node_ids: list[int] = []
    node_gru: list[int] = []
    link_start: list[int] = [0]
    link_source: list[int] = []
    link_coef: list[tuple[float, float, float]] = []
    gru_params: list[tuple[float, ...]] = []
    n_nodes, node_start, input_nodes, output_nodes = [], [], [], []
    for genome in genomes:
        genome.validate(f"genome {genome.id}")
        if (len(genome.input_ids), len(genome.output_ids)) != (n_inputs, n_outputs):
            raise GenomeError(
                f"genome {genome.id} has {len(genome.input_ids)} inputs / {len(genome.output_ids)} outputs, "
                f"the batch has {n_inputs} / {n_outputs}"
            )
        local = {n.id: i for i, n in enumerate(genome.nodes)}
        node_start.append(len(kinds))
        n_nodes.append(len(genome.nodes))
        input_nodes.append([local[i] for i in genome.input_ids])
        output_nodes.append([local[i] for i in genome.output_ids])
        for node in genome.nodes:
            enabled = [g for g in genome.incoming(node.id) if g.enabled]
            node_ids.append(node.id)
            if node.kind in (NodeKind.BIAS, NodeKind.INPUT):
                kinds.append(KIND_SENSOR)
                node_gru.append(-1)
            elif node.gru is None:
                kinds.append(KIND_NEURON)
                node_gru.append(-1)
                link_coef += [(g.weight, 0.0, 0.0) for g in enabled]
            else:
                kinds.append(KIND_GRU)
                node_gru.append(len(gru_params))
                p = node.gru
                gru_params.append((p.b, p.b_u, p.b_r, p.w, p.w_r, p.w_u))
                link_coef += gru_link_coefficients(genome, node.id)  # weights into GRUs are ignored
            link_source += [local[g.in_id] for g in enabled]
            link_start.append(len(link_source))
    return NetworkBatch(
        n_inputs=n_inputs,
        n_outputs=n_outputs,
        n_nodes=np.array(n_nodes, dtype=np.int32),
        node_start=np.array(node_start, dtype=np.int32),
        node_kind=np.array(kinds, dtype=np.int8),
        node_ids=np.array(node_ids, dtype=np.int64),
        node_gru=np.array(node_gru, dtype=np.int32),
        link_start=np.array(link_start, dtype=np.int32),
        link_source=np.array(link_source, dtype=np.int32),
        link_coef=np.array(link_coef, dtype=np.float64).reshape(-1, 3),
        gru_params=np.array(gru_params, dtype=np.float64).reshape(-1, 6),
        input_nodes=np.array(input_nodes, dtype=np.int32).reshape(len(genomes), n_inputs),
        output_nodes=np.array(output_nodes, dtype=np.int32).reshape(len(genomes), n_outputs),
        genome_ids=tuple(g.id for g in genomes),
    )


@njit(cache=True, inline="always")
def _sigmoid(s: float) -> float:
    return 1.0 / (1.0 + math.exp(-STEEPNESS * s))


@njit(cache=True, parallel=True)
def _activate_kernel(
    node_start: np.ndarray, n_nodes: np.ndarray, node_kind: np.ndarray, node_gru: np.ndarray,
    link_start: np.ndarray, link_source: np.ndarray, link_coef: np.ndarray, gru_params: np.ndarray,
    input_nodes: np.ndarray, output_nodes: np.ndarray, net_index: np.ndarray, act: np.ndarray,
    out: np.ndarray, count: np.ndarray, active: np.ndarray, sums: np.ndarray, passes: np.ndarray,
    inputs: np.ndarray, skip: np.ndarray, outputs: np.ndarray,
) -> None:  # fmt: skip
    # out[r, j] caches out(n) = a if c > 0 else 0, so the link loops need no branch. Sensors get f = true
    # when loaded, which makes "source is a sensor or its f is true" a single test.
    n_in = input_nodes.shape[1]
    n_out = output_nodes.shape[1]
    for r in prange(net_index.shape[0]):
        if skip[r]:
            for o in range(n_out):
                outputs[r, o] = 0.5
            passes[r] = 0
            continue
        g = net_index[r]
        base = node_start[g]
        n = n_nodes[g]
        for k in range(n_in):
            j = input_nodes[g, k]
            value = np.float64(np.float32(inputs[r, k]))  # the controller stores inputs as float
            act[r, j] = value
            out[r, j] = value
            active[r, j] = True
            count[r, j] += 1
        n_pass = 0
        while True:
            if n_pass > 0:
                if n_pass >= MAX_PASSES:
                    break
                outputs_on = True
                for o in range(n_out):
                    if count[r, output_nodes[g, o]] == 0:
                        outputs_on = False
                if outputs_on:
                    break
            n_pass += 1
            # Phase A: flags and sums; GRUs update at once (later nodes see the new value this pass).
            for j in range(n):
                kind = node_kind[base + j]
                if kind == KIND_SENSOR:
                    continue
                l0 = link_start[base + j]
                l1 = link_start[base + j + 1]
                flag = False
                if kind == KIND_NEURON:
                    total = 0.0
                    for li in range(l0, l1):
                        s = link_source[li]
                        flag = flag or active[r, s]
                        total += link_coef[li, 0] * out[r, s]
                    sums[r, j] = total
                else:
                    s_u = 0.0
                    s_r = 0.0
                    s_z = 0.0
                    for li in range(l0, l1):
                        s = link_source[li]
                        flag = flag or active[r, s]
                        x = out[r, s]
                        s_u += link_coef[li, 0] * x
                        s_r += link_coef[li, 1] * x
                        s_z += link_coef[li, 2] * x
                    q = node_gru[base + j]
                    h = act[r, j]
                    reset = _sigmoid(s_r + gru_params[q, 4] * h + gru_params[q, 2])
                    candidate = math.tanh(s_u + gru_params[q, 3] * reset * h + gru_params[q, 0])
                    update = _sigmoid(s_z + gru_params[q, 5] * h + gru_params[q, 1])
                    h = (1.0 - update) * candidate + update * h
                    act[r, j] = h
                    if count[r, j] > 0:
                        out[r, j] = h
                active[r, j] = flag
            # Phase B: active neurons fire; every active node counts.
            for j in range(n):
                if node_kind[base + j] != KIND_SENSOR and active[r, j]:
                    if node_kind[base + j] == KIND_NEURON:
                        act[r, j] = _sigmoid(sums[r, j])
                    out[r, j] = act[r, j]
                    count[r, j] += 1
        passes[r] = n_pass
        for o in range(n_out):
            outputs[r, o] = act[r, output_nodes[g, o]]
