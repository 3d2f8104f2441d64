"""Evolve XOR with NEAT from your own fitness function, neat-python style (reporters included).

.venv/bin/python examples/evolve_custom_fitness.py [--generations 60] [--population 150]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

PATTERNS = [(0.0, 0.0, 0.0), (0.0, 1.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 0.0)]  # a, b, a xor b
TICKS = 4  # each pattern is held for a few ticks: one tick per neuron hop


def xor_outputs(genome):
    """The network's output for each XOR pattern (read after TICKS ticks of the same input)."""
    from neatgru_controller import Network

    network = Network(genome)
    outputs = []
    for a, b, _ in PATTERNS:
        network.flush()  # no memory from the previous pattern
        for _ in range(TICKS):
            out = network.activate([1.0, a, b])[0]  # bias, then the two inputs
        outputs.append(out)
    return outputs


def eval_genomes(genomes, config):
    """neat-python's signature: (genome_id, genome) pairs; set each genome.fitness (higher is better)."""
    for _genome_id, genome in genomes:
        error = sum(
            abs(out - target) for out, (_, _, target) in zip(xor_outputs(genome), PATTERNS, strict=True)
        )
        genome.fitness = (4.0 - error) ** 2


def main(argv: list[str] | None = None) -> int:
    """Evolve XOR and print the best network's outputs."""
    parser = argparse.ArgumentParser(description="XOR with NEAT, neat-python style")
    parser.add_argument("--generations", type=int, default=60)
    parser.add_argument("--population", type=int, default=150)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    from evolution_manager import StatisticsReporter, StdoutReporter, evolve
    from neatgru_controller import PRESETS, start_genome

    # NEAT (preset ap_39, crossover on) at the NEAT paper's XOR settings (benchmarks/xor.py has the table).
    config = PRESETS["ap_39"].replace(
        pop_size=args.population,
        mutate_add_node_prob=0.03,
        mutate_add_link_prob=0.05,
        mutate_only_prob=0.25,
        mutate_link_weights_prob=0.9,
        mutate_gene_rate_prob=1.0,
        weight_mut_power=2.5,
        mutdiff_coeff=0.4,
        excess_coeff=1.0,
        survival_thresh=0.2,
        dropoff_age=15,
    )
    stats = StatisticsReporter()
    result = evolve(
        eval_genomes,
        generations=args.generations,
        seed=args.seed,
        config=config,
        start=start_genome(2, 1),  # bias + 2 inputs, 1 output
        reporters=[StdoutReporter(sys.stdout, Path("."), args.generations), stats],
    )
    print(f"best fitness {result.best_fitness:.3f} (16 = perfect) in generation {result.best_generation}")
    print("best outputs:", " ".join(f"{o:.2f}" for o in xor_outputs(result.best)))
    print(f"best per generation: {[round(b, 2) for b in stats.best()][-5:]} (last 5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
