"""NEAT / NEAT-GRU mutation operators, following NEAT 1.2.1 and the NEAT-GRU additions (facts §8).

Every operator edits a genome in place and draws only from the numpy Generator it is given. The
original's C rand() stream cannot be reproduced; the structure of the draws (which decisions are random,
with which probabilities) is kept. Weights into GRU nodes are mutated like any others although the
network ignores them (facts §2), as in the original.
"""

from __future__ import annotations

import bisect

import numpy as np

from neatgru_controller.config import Config
from neatgru_controller.genome import ConnectionGene, Genome, GruParams, NodeGene, NodeKind, Trait
from neatgru_controller.innovation import InnovationTracker

N_TRAIT_PARAMS = 8


def copy_node(n: NodeGene) -> NodeGene:
    """A copy of a node gene whose GRU parameters (weight vectors included) are not shared."""
    gru = n.gru
    if gru is None:
        return NodeGene(n.id, n.kind, n.trait_id, None)
    params = GruParams(
        gru.b, gru.b_u, gru.b_r, gru.w, gru.w_r, gru.w_u, list(gru.U), list(gru.U_r), list(gru.U_u)
    )
    return NodeGene(n.id, n.kind, n.trait_id, params)


def copy_genome(genome: Genome, genome_id: int | None = None) -> Genome:
    """A deep copy, much cheaper than copy.deepcopy for these flat dataclasses."""
    connections = [
        ConnectionGene(
            c.innovation, c.in_id, c.out_id, c.weight, c.enabled, c.recurrent, c.trait_id, c.mutation_num
        )
        for c in genome.connections
    ]
    traits = [Trait(t.id, list(t.params)) for t in genome.traits]
    gid = genome.id if genome_id is None else genome_id
    return Genome(gid, [copy_node(n) for n in genome.nodes], connections, traits, dict(genome.meta))


def _plus_minus(rng: np.random.Generator, size: int) -> np.ndarray:
    """NEAT's randposneg()*randfloat(): uniform on (-1, 1) built the original way."""
    sign = np.where(rng.random(size) < 0.5, -1.0, 1.0)
    return sign * rng.random(size)


def _perturb(
    values: np.ndarray,
    rng: np.random.Generator,
    power: float,
    gauss: np.ndarray,
    cold: np.ndarray,
    cap: float,
) -> np.ndarray:
    """u > gauss: value += delta; else u > cold: value = delta; then clamp to +-cap."""
    delta = _plus_minus(rng, values.size) * power
    choice = rng.random(values.size)
    out = np.where(choice > gauss, values + delta, np.where(choice > cold, delta, values))
    return np.clip(out, -cap, cap)


def _thresholds(
    rng: np.random.Generator, n: int, rate: float, severe: bool, tail_rule: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Per-item (gausspoint, coldgausspoint) of NEAT's mutate_link_weights."""
    if severe:
        return np.full(n, 0.3), np.full(n, 0.1)
    coin = rng.random(n) > 0.5  # half the time no cold (replacement) mutations
    gauss = np.full(n, 1.0 - rate)
    cold = np.where(coin, 1.0 - rate - 0.1, 1.0 - rate)
    if tail_rule and n >= 10:
        # The last 20% of the genes of a genome with >= 10 genes are mutated harder ("younger" genes).
        tail = np.arange(n) > 0.8 * n
        gauss = np.where(tail, 0.5, gauss)
        cold = np.where(tail, 0.3, cold)
    return gauss, cold


def _mutated(
    values: np.ndarray,
    rng: np.random.Generator,
    power: float,
    rate: float,
    severe_prob: float,
    cap: float,
    *,
    tail_rule: bool,
) -> np.ndarray:
    """One NEAT weight mutation of `values`: the severe coin, the thresholds, then the perturbation."""
    severe = bool(rng.random() < severe_prob)
    gauss, cold = _thresholds(rng, values.size, rate, severe, tail_rule=tail_rule)
    return _perturb(values, rng, power, gauss, cold, cap)


def mutate_link_weights(
    genome: Genome,
    rng: np.random.Generator,
    power: float,
    rate: float,
    *,
    severe_prob: float = 0.5,
    cap: float = 8.0,
) -> None:
    """Perturb or replace link weights (facts §8); every gene's mutation_num becomes its weight."""
    genes = genome.connections
    if not genes:
        return
    values = np.array([g.weight for g in genes])
    weights = _mutated(values, rng, power, rate, severe_prob, cap, tail_rule=True)
    for gene, weight in zip(genes, weights.tolist(), strict=True):
        gene.weight = weight
        gene.mutation_num = weight


def randomize_start_weights(genome: Genome, rng: np.random.Generator, weight_range: float = 1.0) -> None:
    """NEAT's spawn: every weight replaced by +-U(0,1)*range (COLDGAUSSIAN), mutation_num = weight."""
    weights = _plus_minus(rng, len(genome.connections)) * weight_range
    for gene, weight in zip(genome.connections, weights.tolist(), strict=True):
        gene.weight = weight
        gene.mutation_num = weight


def randomize_traits(genome: Genome, rng: np.random.Generator) -> None:
    """NEAT's randomize_traits: every node and gene points at a uniformly chosen trait."""
    if not genome.traits:
        return
    ids = [t.id for t in genome.traits]
    for node in genome.nodes:
        node.trait_id = ids[int(rng.integers(len(ids)))]
    for gene in genome.connections:
        gene.trait_id = ids[int(rng.integers(len(ids)))]


_GRU_SCALARS = ("b", "b_u", "b_r", "w", "w_u", "w_r")  # the original mutation order
_GRU_VECTORS = ("U", "U_u", "U_r")


def mutate_gru_weights(
    genome: Genome,
    rng: np.random.Generator,
    power: float,
    rate: float,
    *,
    severe_prob: float = 0.1,
    cap: float = 8.0,
) -> None:
    """Perturb the 6 + 3m parameters of one uniformly chosen GRU node (no-op without GRUs)."""
    grus = genome.gru_nodes
    if not grus:
        return
    gru = grus[int(rng.integers(len(grus)))].gru
    assert gru is not None
    m = len(gru.U)
    values = np.array([getattr(gru, name) for name in _GRU_SCALARS] + gru.U + gru.U_u + gru.U_r, dtype=float)
    out = _mutated(values, rng, power, rate, severe_prob, cap, tail_rule=False).tolist()
    for i, name in enumerate(_GRU_SCALARS):
        setattr(gru, name, out[i])
    for k, name in enumerate(_GRU_VECTORS):
        setattr(gru, name, out[6 + k * m : 6 + (k + 1) * m])


def mutate_random_trait(genome: Genome, rng: np.random.Generator, param_prob: float, power: float) -> None:
    """Trait::mutate on one random trait: each parameter changes when U > param_prob, clamped to [0, 1]."""
    if not genome.traits:
        return
    trait = genome.traits[int(rng.integers(len(genome.traits)))]
    for k in range(len(trait.params)):
        if rng.random() > param_prob:
            delta = float(_plus_minus(rng, 1)[0]) * power
            trait.params[k] = min(1.0, max(0.0, trait.params[k] + delta))


def mutate_link_trait(genome: Genome, rng: np.random.Generator) -> None:
    """Point one random gene at a random trait."""
    if not genome.traits or not genome.connections:
        return
    trait = genome.traits[int(rng.integers(len(genome.traits)))]
    genome.connections[int(rng.integers(len(genome.connections)))].trait_id = trait.id


def mutate_node_trait(genome: Genome, rng: np.random.Generator) -> None:
    """Point one random node at a random trait."""
    if not genome.traits:
        return
    trait = genome.traits[int(rng.integers(len(genome.traits)))]
    genome.nodes[int(rng.integers(len(genome.nodes)))].trait_id = trait.id


def mutate_toggle_enable(genome: Genome, rng: np.random.Generator) -> None:
    """Flip one random gene; an enabled one is disabled only if another enabled gene leaves its source."""
    genes = genome.connections
    if not genes:
        return
    gene = genes[int(rng.integers(len(genes)))]
    if not gene.enabled:
        gene.enabled = True
        return
    if any(g.enabled and g.in_id == gene.in_id and g.innovation != gene.innovation for g in genes):
        gene.enabled = False


def mutate_gene_reenable(genome: Genome) -> None:
    """Re-enable the first disabled gene, if any."""
    for gene in genome.connections:
        if not gene.enabled:
            gene.enabled = True
            return


def _insert_gene(genome: Genome, gene: ConnectionGene) -> None:
    """Insert before the first gene with an innovation >= the new one (NEAT's add_gene)."""
    keys = [g.innovation for g in genome.connections]
    genome.connections.insert(bisect.bisect_left(keys, gene.innovation), gene)


def _insert_node(genome: Genome, node: NodeGene) -> None:
    keys = [n.id for n in genome.nodes]
    genome.nodes.insert(bisect.bisect_left(keys, node.id), node)


def _append_gru_slot(genome: Genome, node_id: int) -> None:
    """A new gene into a GRU gets a 0 slot at the END of U, U_r, U_u (feeds the facts §2 quirk)."""
    gru = genome.node(node_id).gru
    if gru is not None:
        gru.U.append(0.0)
        gru.U_r.append(0.0)
        gru.U_u.append(0.0)


def mutate_add_node(
    genome: Genome,
    rng: np.random.Generator,
    tracker: InnovationTracker,
    *,
    gru: bool = False,
    tries: int = 20,
) -> bool:
    """Split a random enabled non-bias gene with a new neuron (or GRU). Returns False if none was found."""
    genes = genome.connections
    if not genes:
        return False
    kinds = {n.id: n.kind for n in genome.nodes}
    chosen: ConnectionGene | None = None
    for _ in range(tries):
        candidate = genes[int(rng.integers(len(genes)))]
        if candidate.enabled and kinds[candidate.in_id] is not NodeKind.BIAS:
            chosen = candidate
            break
    if chosen is None:
        return False
    split = tracker.split(chosen.in_id, chosen.out_id, chosen.innovation)
    if split.node_id in kinds:
        return False  # this genome already made this very split this generation (only if mutated twice)
    chosen.enabled = False
    if gru:
        node = NodeGene(
            split.node_id, NodeKind.GRU, 0, GruParams(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, [0.0], [0.0], [0.0])
        )
    else:
        # By NEAT convention a new neuron points at the first trait.
        node = NodeGene(split.node_id, NodeKind.HIDDEN, genome.traits[0].id if genome.traits else 0)
    into_new = ConnectionGene(
        split.innovation_in, chosen.in_id, node.id, 1.0, True, chosen.recurrent, chosen.trait_id, 0.0
    )
    out_of_new = ConnectionGene(
        split.innovation_out, node.id, chosen.out_id, chosen.weight, True, False, chosen.trait_id, 0.0
    )
    _insert_gene(genome, into_new)
    _insert_gene(genome, out_of_new)
    _insert_node(genome, node)
    _append_gru_slot(genome, chosen.out_id)
    return True


def _reaches_forward(genome: Genome, potential_in: int, potential_out: int) -> bool:
    """NEAT's Network::is_recur: does `potential_out` feed `potential_in` through enabled feed-forward links?

    Depth-first from `potential_in` backwards over its incoming links, visiting nodes in the original's
    order and giving up (answer False) after nodes² visits, as the original does.
    """
    incoming: dict[int, list[int]] = {}
    for g in genome.connections:
        if g.enabled and not g.recurrent:
            incoming.setdefault(g.out_id, []).append(g.in_id)
    threshold = len(genome.nodes) ** 2
    count = 0
    stack = [iter([potential_in])]
    while stack:
        node = next(stack[-1], None)
        if node is None:
            stack.pop()
            continue
        count += 1
        if count > threshold:
            return False
        if node == potential_out:
            return True
        stack.append(iter(incoming.get(node, ())))
    return False


def mutate_add_link(
    genome: Genome,
    rng: np.random.Generator,
    tracker: InnovationTracker,
    *,
    tries: int = 20,
    recur_only_prob: float = 0.2,
) -> bool:
    """Add one new link (recurrent mode with probability recur_only_prob). Returns False if none was added."""
    nodes = genome.nodes
    first_nonsensor = 0
    while first_nonsensor < len(nodes) and nodes[first_nonsensor].is_sensor:
        first_nonsensor += 1
    if first_nonsensor == len(nodes):
        return False
    want_recurrent = bool(rng.random() < recur_only_prob)
    found: tuple[NodeGene, NodeGene] | None = None
    for _ in range(tries):
        if want_recurrent and rng.random() > 0.5:
            source = target = nodes[int(rng.integers(first_nonsensor, len(nodes)))]  # a self-loop
        else:
            source = nodes[int(rng.integers(len(nodes)))]
            target = nodes[int(rng.integers(first_nonsensor, len(nodes)))]
        if source is target and target.kind is NodeKind.GRU:
            return False  # NEAT-GRU: a GRU self-loop aborts the mutation
        if target.is_sensor or any(
            g.in_id == source.id and g.out_id == target.id and g.recurrent == want_recurrent
            for g in genome.connections
        ):
            continue
        recurrent = source.kind is NodeKind.OUTPUT or _reaches_forward(genome, source.id, target.id)
        if recurrent == want_recurrent:
            found = (source, target)
            break
    if found is None:
        return False
    source, target = found
    known = tracker.find_link(source.id, target.id, want_recurrent)
    if known is None:
        trait_index = int(rng.integers(len(genome.traits))) if genome.traits else -1
        weight = float(_plus_minus(rng, 1)[0])
        known = tracker.new_link(source.id, target.id, want_recurrent, weight, trait_index)
        mutation_num = weight
    else:
        mutation_num = 0.0  # a matched innovation starts with mutation_num 0, as in NEAT 1.2.1
    index = known.trait_index
    trait_id = genome.traits[index].id if 0 <= index < len(genome.traits) else 0
    gene = ConnectionGene(
        known.innovation, source.id, target.id, known.weight, True, want_recurrent, trait_id, mutation_num
    )
    _insert_gene(genome, gene)
    _append_gru_slot(genome, target.id)
    return True


def mutate(genome: Genome, rng: np.random.Generator, config: Config, tracker: InnovationTracker) -> str:
    """The mutation chain of one baby (facts §8). Returns which branch ran (for statistics and tests)."""
    if rng.random() < config.mutate_add_node_prob:
        mutate_add_node(genome, rng, tracker, gru=False, tries=config.add_node_tries)
        return "add_node"
    if rng.random() < config.mutate_add_gru_node_prob:
        mutate_add_node(genome, rng, tracker, gru=True, tries=config.add_node_tries)
        return "add_gru"
    if rng.random() < config.mutate_add_link_prob:
        mutate_add_link(
            genome, rng, tracker, tries=config.newlink_tries, recur_only_prob=config.recur_only_prob
        )
        return "add_link"
    if rng.random() < config.mutate_random_trait_prob:
        mutate_random_trait(genome, rng, config.trait_param_mut_prob, config.trait_mutation_power)
    if rng.random() < config.mutate_link_trait_prob:
        mutate_link_trait(genome, rng)
    if rng.random() < config.mutate_node_trait_prob:
        mutate_node_trait(genome, rng)
    if rng.random() < config.mutate_link_weights_prob:
        mutate_link_weights(
            genome,
            rng,
            config.weight_mut_power,
            config.mutate_gene_rate_prob,
            severe_prob=config.link_severe_prob,
            cap=config.weight_cap,
        )
    if rng.random() < config.mutate_toggle_enable_prob:
        mutate_toggle_enable(genome, rng)
    if rng.random() < config.mutate_gene_reenable_prob:
        mutate_gene_reenable(genome)
    if rng.random() < config.mutate_gru_link_weights_prob:
        mutate_gru_weights(
            genome,
            rng,
            config.gru_weight_mut_power,
            config.mutate_gru_gene_rate_prob,
            severe_prob=config.gru_severe_prob,
            cap=config.gru_weight_cap,
        )
    return "weights"
