"""A population of NEAT-GRU networks of different topologies stepped as one compiled call.

`compile_networks(genomes)` flattens the networks into arrays (node order, incoming-link lists, GRU
parameters and the slot coefficients of the positional quirk) plus, per network, the settled program that
runs once the active flags have reached their fixed point (see `batched_kernel`); `NetworkBatch.activate`
advances R robots, each running the network `net_index[r]`, with one numba kernel (prange over robots,
or serial for small batches / one thread).
The semantics are exactly those of `network.Network` (tests compare them bit for bit on the shared genomes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from neatgru_controller.batched_kernel import (
    KIND_GRU,
    KIND_NEURON,
    KIND_SENSOR,
    ROBOTS_PER_CHUNK,
    State,
    Topology,
    activate_serial,
    activate_threaded,
)
from neatgru_controller.batched_program import SettledProgram, compile_settled
from neatgru_controller.genome import Genome, GenomeError, NodeKind
from neatgru_controller.network import gru_link_coefficients

__all__ = ["KIND_GRU", "KIND_NEURON", "KIND_SENSOR", "NetworkBatch", "NetworkState", "compile_networks"]

# Below this many robots (or with one numba thread) the serial kernel wins: waking the thread pool costs
# more than the work it would share (the same threshold as the simulator's kernels).
PARALLEL_MIN_ROBOTS = 128


def _threaded(n_robots: int) -> bool:
    return n_robots >= PARALLEL_MIN_ROBOTS and numba.get_num_threads() > 1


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
    settled_program: SettledProgram

    @property
    def n_networks(self) -> int:
        """Number of networks G."""
        return len(self.n_nodes)

    @property
    def max_nodes(self) -> int:
        """Node count of the largest network (the width of a NetworkState's arrays)."""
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
            act=np.zeros((index.size, self.max_nodes + 1)),
            count=np.zeros(shape, dtype=np.int32),
            active=np.zeros(shape, dtype=np.bool_),
            passes=np.zeros(index.size, dtype=np.int32),
            settled=np.zeros(index.size, dtype=np.bool_),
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
        sums = np.empty((-(-state.n_robots // ROBOTS_PER_CHUNK), self.max_nodes))  # the kernel's scratch
        kernel = activate_threaded if _threaded(state.n_robots) else activate_serial
        kernel(self.topology, self.settled_program.arrays, state.arrays, (values, skip_mask, outputs, sums))
        return outputs

    @cached_property
    def topology(self) -> Topology:
        """The kernel's topology group (batched_kernel.Topology), built once."""
        return (
            self.node_start,
            self.n_nodes,
            self.node_kind,
            self.node_gru,
            self.link_start,
            self.link_source,
            self.link_coef,
            self.gru_params,
            self.output_nodes,
        )


@dataclass
class NetworkState:
    """Activation a, activation count c and active flag f of every node, one row per robot."""

    net_index: np.ndarray  # int32[R]
    act: np.ndarray  # float64[R, max_nodes + 1]: a; the last column stays 0 (what never-active nodes pass on)
    count: np.ndarray  # int32[R, max_nodes]
    active: np.ndarray  # bool[R, max_nodes]
    passes: np.ndarray  # int32[R]: passes the last step needed (19 = gave up)
    settled: np.ndarray  # bool[R]: the flags reached their fixed point; the settled program runs

    @property
    def n_robots(self) -> int:
        """Number of robots R."""
        return len(self.net_index)

    @property
    def arrays(self) -> State:
        """The kernel's state group (batched_kernel.State): the arrays it updates in place."""
        return (self.net_index, self.act, self.count, self.active, self.passes, self.settled)

    @property
    def activation(self) -> np.ndarray:
        """a of every node (a view, float64[R, max_nodes])."""
        return self.act[:, :-1]

    @property
    def out(self) -> np.ndarray:
        """What each node passes on: a if c > 0 else 0 (a copy)."""
        return np.where(self.count > 0, self.activation, 0.0)

    def flush(self, robots: np.ndarray | None = None) -> None:
        """Zero a, c and f (all robots, or the given indices / boolean mask)."""
        rows = slice(None) if robots is None else robots
        self.act[rows] = 0.0
        self.count[rows] = 0
        self.active[rows] = False
        self.passes[rows] = 0
        self.settled[rows] = False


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
        incoming = genome.incoming_map()  # one pass over the genes, not one per node
        for node in genome.nodes:
            genes = incoming[node.id]
            enabled = [g for g in genes if g.enabled]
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
                link_coef += gru_link_coefficients(genome, node.id, genes, p)  # weights into GRUs are ignored
            link_source += [local[g.in_id] for g in enabled]
            link_start.append(len(link_source))
    batch_arrays: dict[str, np.ndarray] = {
        "n_nodes": np.array(n_nodes, dtype=np.int32),
        "node_start": np.array(node_start, dtype=np.int32),
        "node_kind": np.array(kinds, dtype=np.int8),
        "node_gru": np.array(node_gru, dtype=np.int32),
        "link_start": np.array(link_start, dtype=np.int32),
        "link_source": np.array(link_source, dtype=np.int32),
        "link_coef": np.array(link_coef, dtype=np.float64).reshape(-1, 3),
        "input_nodes": np.array(input_nodes, dtype=np.int32).reshape(len(genomes), n_inputs),
        "output_nodes": np.array(output_nodes, dtype=np.int32).reshape(len(genomes), n_outputs),
    }
    return NetworkBatch(
        n_inputs=n_inputs,
        n_outputs=n_outputs,
        node_ids=np.array(node_ids, dtype=np.int64),
        gru_params=np.array(gru_params, dtype=np.float64).reshape(-1, 6),
        genome_ids=tuple(g.id for g in genomes),
        settled_program=compile_settled(**batch_arrays, zero_column=max(n_nodes)),
        **batch_arrays,
    )
