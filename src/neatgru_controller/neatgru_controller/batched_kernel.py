"""The numba kernels behind `batched.NetworkBatch.activate` (facts §2, bit for bit equal to `network.py`).

Two paths per robot:
- general: the original pass loop with the active flags f recomputed in every Phase A. It runs after a
  flush until one pass changes no flag.
- settled: f only grows (an OR over flags that only grow), so a pass that changes no flag is a fixed point
  and every later pass recomputes the same flags. That fixed point depends on the topology alone (never on
  input values), so `compile_networks` precomputes it with the settled program (`batched_program`). Active
  nodes then have c > 0 and inactive ones c = 0 for good, so out(n) = a for every source the program reads
  (links from never-active nodes read the zero column instead).

The state keeps a and c only (out(n) = a if c > 0 else 0 is derived), one row per robot plus a zero
column, so a tick touches little memory. Sums keep the gene order and the formulas of `network.py`; no
fastmath (it would reorder and contract them). Program indices are unsigned, which spares numba's
negative-index test in the link loops.

The kernel body is compiled twice: `activate_threaded` (prange threads over chunks of robots) and
`activate_serial` (the same body on the calling thread: no thread-pool wake-up, ~80 us a tick, and no
competition with other single-threaded worker processes). One body, so both are bit-identical.
"""

from __future__ import annotations

import math

import numpy as np
from footbot_sim.jit import compiled_as, hot
from numba import prange

from neatgru_controller.network import MAX_PASSES, STEEPNESS

KIND_SENSOR, KIND_NEURON, KIND_GRU = 0, 1, 2
OP_NEURON, OP_GRU = 0, 1
ROBOTS_PER_CHUNK = 16  # robots per prange iteration: they share one scratch row (no allocation per robot)


# The network kernels' own flags beside footbot_sim.jit's (no NRT: the caller passes the scratch).
_JIT = {"error_model": "numpy", "boundscheck": False}

# The kernel's argument groups, passed as tuples so that each signature names a group once (numba unpacks
# them for free), as in footbot_sim._kernels. Built by batched.NetworkBatch / NetworkState.
# topology (NetworkBatch): node_start [G], n_nodes [G], node_kind, node_gru, link_start, link_source,
#   link_coef [L, 3], gru_params [n_gru, 6], output_nodes [G, n_outputs]
Topology = tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]
# program (batched_program.SettledProgram): input_nodes, active, op_start, op_node, op_kind, op_gru,
#   op_link_start, op_link_end, neuron_source, neuron_weight, gru_source, gru_coef, fire_start, fire_node,
#   fire_is_neuron, passes
Program = tuple[np.ndarray, ...]
# state (NetworkState, updated in place): net_index [R], act, count, active, passes [R], settled [R]
State = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# tick: inputs [R, n_inputs], skip [R], outputs [R, n_outputs] (written), sums [chunks, max_nodes] (scratch)
Tick = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@hot(inline="always", **_JIT)
def _sigmoid(s: float) -> float:
    # Exact shortcut (1 / (1 + exp(-0)) = 0.5): sums of rays that see nothing are often exactly 0.
    if s == 0.0:
        return 0.5
    return 1.0 / (1.0 + math.exp(-STEEPNESS * s))


@hot(inline="always", **_JIT)
def _gru(h: float, s_u: float, s_r: float, s_z: float, params: np.ndarray, q: int) -> float:
    """params[q] = b, b_u, b_r, w, w_r, w_u."""
    reset = _sigmoid(s_r + params[q, 4] * h + params[q, 2])
    pre = s_u + params[q, 3] * reset * h + params[q, 0]
    candidate = pre if pre == 0.0 else math.tanh(pre)  # tanh(+-0) = +-0 exactly, and often needed
    update = _sigmoid(s_z + params[q, 5] * h + params[q, 1])
    return (1.0 - update) * candidate + update * h


@hot(inline="always", **_JIT)
def _general_tick(
    g: int,
    base: int,
    n: int,
    node_kind: np.ndarray,
    node_gru: np.ndarray,
    link_start: np.ndarray,
    link_source: np.ndarray,
    link_coef: np.ndarray,
    gru_params: np.ndarray,
    output_nodes: np.ndarray,
    act: np.ndarray,
    count: np.ndarray,
    active: np.ndarray,
    sums: np.ndarray,
) -> tuple[int, bool]:
    """The original pass loop on one robot's rows. Returns (passes, whether the last pass changed no f)."""
    # Sensors have f = true once loaded, which makes "source is a sensor or its f is true" a single test.
    n_out = output_nodes.shape[1]
    n_pass = 0
    changed = True
    while True:
        if n_pass > 0:
            if n_pass >= MAX_PASSES:
                break
            outputs_on = True
            for o in range(n_out):
                if count[output_nodes[g, o]] == 0:
                    outputs_on = False
            if outputs_on:
                break
        n_pass += 1
        changed = False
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
                    flag = flag or active[s]
                    total += link_coef[li, 0] * (act[s] if count[s] > 0 else 0.0)
                sums[j] = total
            else:
                s_u = 0.0
                s_r = 0.0
                s_z = 0.0
                for li in range(l0, l1):
                    s = link_source[li]
                    flag = flag or active[s]
                    x = act[s] if count[s] > 0 else 0.0
                    s_u += link_coef[li, 0] * x
                    s_r += link_coef[li, 1] * x
                    s_z += link_coef[li, 2] * x
                act[j] = _gru(act[j], s_u, s_r, s_z, gru_params, node_gru[base + j])
            if flag != active[j]:
                changed = True
            active[j] = flag
        # Phase B: active neurons fire; every active node counts.
        for j in range(n):
            if node_kind[base + j] != KIND_SENSOR and active[j]:
                if node_kind[base + j] == KIND_NEURON:
                    act[j] = _sigmoid(sums[j])
                count[j] += 1
    return n_pass, not changed


@hot(inline="always", **_JIT)
def _settled_tick(
    g: int,
    op_start: np.ndarray,
    op_node: np.ndarray,
    op_kind: np.ndarray,
    op_gru: np.ndarray,
    op_link_start: np.ndarray,
    op_link_end: np.ndarray,
    neuron_source: np.ndarray,
    neuron_weight: np.ndarray,
    gru_source: np.ndarray,
    gru_coef: np.ndarray,
    fire_start: np.ndarray,
    fire_node: np.ndarray,
    fire_is_neuron: np.ndarray,
    settled_passes: np.ndarray,
    gru_params: np.ndarray,
    act: np.ndarray,
    count: np.ndarray,
    sums: np.ndarray,
) -> int:
    """The passes of one tick of a settled robot (its rows), with its flags fixed (see the module doc)."""
    n_pass = settled_passes[g]
    for _ in range(n_pass):
        # Phase A: neuron sums; GRUs update at once (inactive ones too: their a changes, out stays 0).
        for p in range(op_start[g], op_start[g + 1]):
            j = op_node[p]
            if op_kind[p] == OP_NEURON:
                total = 0.0
                for li in range(op_link_start[p], op_link_end[p]):
                    total += neuron_weight[li] * act[neuron_source[li]]
                sums[j] = total
            else:
                s_u = 0.0
                s_r = 0.0
                s_z = 0.0
                for li in range(op_link_start[p], op_link_end[p]):
                    x = act[gru_source[li]]
                    s_u += gru_coef[li, 0] * x
                    s_r += gru_coef[li, 1] * x
                    s_z += gru_coef[li, 2] * x
                act[j] = _gru(act[j], s_u, s_r, s_z, gru_params, op_gru[p])
        # Phase B: the active neurons fire; every active node counts.
        for k in range(fire_start[g], fire_start[g + 1]):
            j = fire_node[k]
            if fire_is_neuron[k]:
                act[j] = _sigmoid(sums[j])
            count[j] += 1
    return n_pass


@hot(**_JIT)
def activate_robot(
    r: int, topology: Topology, program: Program, state: State, inputs_r: np.ndarray, sums: np.ndarray
) -> None:
    """One control tick of robot r: load `inputs_r`, run its passes; its outputs are then in act[r].

    The one per-robot step that both drivers call: `_activate_all` (the per-tick batch) and the
    whole-episode kernel (`neatgru_controller.episode_kernel`). `sums` is scratch of at least max_nodes.
    """
    (
        node_start,
        n_nodes,
        node_kind,
        node_gru,
        link_start,
        link_source,
        link_coef,
        gru_params,
        output_nodes,
    ) = topology
    (
        input_nodes,
        settled_active,
        op_start,
        op_node,
        op_kind,
        op_gru,
        op_link_start,
        op_link_end,
        neuron_source,
        neuron_weight,
        gru_source,
        gru_coef,
        fire_start,
        fire_node,
        fire_is_neuron,
        settled_passes,
    ) = program
    net_index, act, count, active, passes, settled = state
    n_in = input_nodes.shape[1]
    g = net_index[r]
    act_r = act[r]
    count_r = count[r]
    active_r = active[r]
    input_nodes_g = input_nodes[g]
    for k in range(n_in):
        j = input_nodes_g[k]
        act_r[j] = np.float64(np.float32(inputs_r[k]))  # the controller stores inputs as float
        count_r[j] += 1
    if settled[r]:
        passes[r] = _settled_tick(
            g,
            op_start,
            op_node,
            op_kind,
            op_gru,
            op_link_start,
            op_link_end,
            neuron_source,
            neuron_weight,
            gru_source,
            gru_coef,
            fire_start,
            fire_node,
            fire_is_neuron,
            settled_passes,
            gru_params,
            act_r,
            count_r,
            sums,
        )
    else:
        for k in range(n_in):
            active_r[input_nodes[g, k]] = True
        base = node_start[g]
        n = n_nodes[g]
        n_pass, fixed = _general_tick(
            g,
            base,
            n,
            node_kind,
            node_gru,
            link_start,
            link_source,
            link_coef,
            gru_params,
            output_nodes,
            act_r,
            count_r,
            active_r,
            sums,
        )
        passes[r] = n_pass
        if fixed:  # the flags reached their fixed point; check it is the precomputed one
            same = True
            for j in range(n):
                if active_r[j] != settled_active[base + j]:
                    same = False
            settled[r] = same


def _activate_all(topology: Topology, program: Program, state: State, tick: Tick) -> None:
    """One control tick for every robot not skipped (skipped robots output 0.5)."""
    output_nodes = topology[8]
    net_index, act = state[0], state[1]
    inputs, skip, outputs, scratch = tick
    n_robots = net_index.shape[0]
    n_out = output_nodes.shape[1]
    n_chunks = (n_robots + ROBOTS_PER_CHUNK - 1) // ROBOTS_PER_CHUNK
    for chunk in prange(n_chunks):
        sums = scratch[chunk]  # neuron sums of a pass, shared by the chunk's robots
        for r in range(chunk * ROBOTS_PER_CHUNK, min(n_robots, (chunk + 1) * ROBOTS_PER_CHUNK)):
            if skip[r]:
                for o in range(n_out):
                    outputs[r, o] = 0.5
                state[4][r] = 0
                continue
            activate_robot(r, topology, program, state, inputs[r], sums)
            g = net_index[r]
            for o in range(n_out):
                outputs[r, o] = act[r, output_nodes[g, o]]


activate_threaded = compiled_as(_activate_all, "activate_threaded", parallel=True, **_JIT)
activate_serial = compiled_as(_activate_all, "activate_serial", parallel=False, **_JIT)
