"""NEAT crossover: multipoint, multipoint-average and singlepoint (NEAT 1.2.1, Genome::mate_*).

OFF in NEAT-GRU practice (mutate_only_prob = 1.0, facts §8); kept for NEAT configurations that mate.
GRU nodes are inherited with the parameters of the parent whose gene brought them in; afterwards each GRU's
vectors are cut or zero-padded to the number of genes entering it in the child (the original's GRU mating
is not documented; this keeps the child valid under the §1 slot rule).
"""

from __future__ import annotations

import numpy as np

from neatgru_controller.genome import ConnectionGene, Genome, NodeGene, Trait
from neatgru_controller.mutation import copy_node

_SENSOR_OR_OUTPUT = ("bias", "input", "output")


def _average_traits(a: Genome, b: Genome) -> list[Trait]:
    """Trait lists are assumed to have the same length (as in the original)."""
    return [
        Trait(ta.id, [(x + y) / 2.0 for x, y in zip(ta.params, tb.params, strict=False)])
        for ta, tb in zip(a.traits, b.traits, strict=False)
    ]


def _first_is_better(fitness_a: float, fitness_b: float, a: Genome, b: Genome) -> bool:
    """The fitter parent; on a tie the smaller genome (whose disjoint/excess genes are kept)."""
    if fitness_a != fitness_b:
        return fitness_a > fitness_b
    return len(a.connections) < len(b.connections)


def _conflicts(chosen: ConnectionGene, genes: list[ConnectionGene]) -> bool:
    """Same link already chosen, or its feed-forward reverse."""
    for g in genes:
        if g.in_id == chosen.in_id and g.out_id == chosen.out_id and g.recurrent == chosen.recurrent:
            return True
        if g.in_id == chosen.out_id and g.out_id == chosen.in_id and not g.recurrent and not chosen.recurrent:
            return True
    return False


class _Child:
    """Collects the baby's genes and nodes (node copies come from the gene's parent)."""

    def __init__(self, mom: Genome, dad: Genome, genome_id: int) -> None:
        self.genome = Genome(genome_id, [], [], _average_traits(mom, dad), {})
        self.node_ids: set[int] = set()
        for node in dad.nodes:  # NEAT 1.2.1: all sensors and outputs are included
            if node.kind.value in _SENSOR_OR_OUTPUT:
                self._add_node(node)

    def _add_node(self, node: NodeGene) -> None:
        if node.id not in self.node_ids:
            self.node_ids.add(node.id)
            self.genome.nodes.append(copy_node(node))

    def add_gene(self, gene: ConnectionGene, parent: Genome, in_parent: Genome | None = None) -> None:
        self._add_node((in_parent or parent).node(gene.in_id))
        self._add_node(parent.node(gene.out_id))
        self.genome.connections.append(
            ConnectionGene(
                gene.innovation,
                gene.in_id,
                gene.out_id,
                gene.weight,
                gene.enabled,
                gene.recurrent,
                gene.trait_id,
                gene.mutation_num,
            )
        )

    def finish(self) -> Genome:
        genome = self.genome
        genome.sort()
        for node in genome.gru_nodes:
            assert node.gru is not None
            m = len(genome.incoming(node.id))
            for name in ("U", "U_r", "U_u"):
                vector = getattr(node.gru, name)[:m]
                setattr(node.gru, name, vector + [0.0] * (m - len(vector)))
        return genome


def _aligned(mom: Genome, dad: Genome) -> list[tuple[ConnectionGene | None, ConnectionGene | None]]:
    """Genes of both parents aligned by innovation: (mom gene or None, dad gene or None)."""
    a, b = mom.connections, dad.connections
    i = j = 0
    pairs: list[tuple[ConnectionGene | None, ConnectionGene | None]] = []
    while i < len(a) or j < len(b):
        if j >= len(b) or (i < len(a) and a[i].innovation < b[j].innovation):
            pairs.append((a[i], None))
            i += 1
        elif i >= len(a) or b[j].innovation < a[i].innovation:
            pairs.append((None, b[j]))
            j += 1
        else:
            pairs.append((a[i], b[j]))
            i += 1
            j += 1
    return pairs


def mate_multipoint(
    mom: Genome,
    dad: Genome,
    genome_id: int,
    mom_fitness: float,
    dad_fitness: float,
    rng: np.random.Generator,
    *,
    average: bool = False,
    interspecies: bool = False,
) -> Genome:
    """Matching genes from either parent at random (or averaged); disjoint/excess from the better parent."""
    mom_better = _first_is_better(mom_fitness, dad_fitness, mom, dad)
    child = _Child(mom, dad, genome_id)
    disable = False  # carried to the next added gene, as in the original
    for gene_a, gene_b in _aligned(mom, dad):
        if gene_a is not None and gene_b is not None:
            if average:
                chosen = ConnectionGene(
                    gene_a.innovation,
                    gene_a.in_id,
                    gene_a.out_id,
                    (gene_a.weight + gene_b.weight) / 2.0,
                    True,
                    gene_a.recurrent if rng.random() > 0.5 else gene_b.recurrent,
                    gene_a.trait_id if rng.random() > 0.5 else gene_b.trait_id,
                    (gene_a.mutation_num + gene_b.mutation_num) / 2.0,
                )
                parent = mom if rng.random() > 0.5 else dad
                if (not gene_a.enabled or not gene_b.enabled) and rng.random() < 0.75:
                    chosen.enabled = False
            else:
                from_mom = rng.random() < 0.5
                chosen, parent = (gene_a, mom) if from_mom else (gene_b, dad)
                if (not gene_a.enabled or not gene_b.enabled) and rng.random() < 0.75:
                    disable = True
            skip = False
        elif gene_a is not None:
            chosen, parent, skip = gene_a, mom, not mom_better
        else:
            assert gene_b is not None
            chosen, parent, skip = gene_b, dad, mom_better
        if average and interspecies:
            skip = False
        if skip or _conflicts(chosen, child.genome.connections):
            continue
        child.add_gene(chosen, parent)
        if disable:
            child.genome.connections[-1].enabled = False
            disable = False
    return child.finish()


def mate_singlepoint(mom: Genome, dad: Genome, genome_id: int, rng: np.random.Generator) -> Genome:
    """Genes before a random cross point of the shorter parent come from it, after it from the longer one;
    the pair at the cross point is averaged."""
    short, long_ = (mom, dad) if len(mom.connections) < len(dad.connections) else (dad, mom)
    crosspoint = int(rng.integers(max(1, len(short.connections))))
    child = _Child(mom, dad, genome_id)
    counter = 0
    for gene_s, gene_l in _aligned(short, long_):
        if gene_s is not None and gene_l is not None:
            if counter < crosspoint:
                chosen, parent = gene_s, short
            elif counter > crosspoint:
                chosen, parent = gene_l, long_
            else:
                chosen = ConnectionGene(
                    gene_s.innovation,
                    gene_s.in_id,
                    gene_s.out_id,
                    (gene_s.weight + gene_l.weight) / 2.0,
                    gene_s.enabled and gene_l.enabled,
                    gene_s.recurrent,
                    gene_s.trait_id,
                    (gene_s.mutation_num + gene_l.mutation_num) / 2.0,
                )
                parent = short if rng.random() > 0.5 else long_
            counter += 1
        elif gene_s is not None:
            if counter >= crosspoint:
                continue  # the short parent's genes after the cross point are dropped
            chosen, parent = gene_s, short
            counter += 1
        else:
            assert gene_l is not None
            if counter < crosspoint:
                continue  # the long parent's genes before the cross point are dropped
            chosen, parent = gene_l, long_
        if not _conflicts(chosen, child.genome.connections):
            child.add_gene(chosen, parent)
    return child.finish()
