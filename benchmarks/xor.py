"""XOR validation of the NEAT / NEAT-GRU search (not a timed test; prints a table).

Stanley & Miikkulainen (2002): NEAT, population 150, solves XOR in 32 generations on average (median 30 in
their Fig.), never failing in 100 runs. This script runs our search on XOR for many seeds and reports the
generations needed (mean, median, failures) for NEAT and NEAT-GRU.

Network semantics are those of network.py / batched.py (the original NEAT-GRU relaxation network: each
neuron hop adds one tick of delay, and a node that never fired contributes 0). So each pattern is presented
after a flush and held for `--ticks` control ticks (default 4, NEAT 1.2.1's "activate depth + 1 times"
relaxation), and the output is read on the last tick, when it is active and has relaxed through up to 3
hidden layers. A GRU node also updates once per tick, so its state after 4 ticks of the same input is what
counts. Fitness (4 - sum |error|)^2; solved when all 4 outputs are on the right side of 0.5 (the generation
number reported is the one whose population first contains a solver; the start population is generation 0).

Configurations (documented here, derived from presets ap_39 / ap_35 with XOR-scale rates, the NEAT paper's
XOR setting: add node 0.03, add link 0.05, weights mutated 90% of the time, c3 = 0.4 on weight differences,
survival 20%, stagnation 15 generations):
  neat     : ap_39 + those rates, crossover ON (mutate_only_prob 0.25, as in the NEAT paper).
  neat-gru : ap_35 + the same rates + add GRU 0.03, GRU parameter mutation 0.8, crossover OFF
             (mutate_only_prob 1.0, as in the original NEAT-GRU).
  neat-mut : the `neat` config with crossover OFF (to separate the effect of crossover from GRUs).

    .venv/bin/python benchmarks/xor.py --seeds 50 --workers 2      (about 4 min on 2 cores)
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from multiprocessing import Pool

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # small batches: threads cost more than they give

import numpy as np  # noqa: E402
from neatgru_controller.config import PRESETS, Config  # noqa: E402
from neatgru_controller.population import Population, start_genome  # noqa: E402

PATTERNS = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])  # bias, a, b
TARGETS = np.array([0.0, 1.0, 1.0, 0.0])

XOR_RATES = dict(
    pop_size=150,
    mutate_add_node_prob=0.03,
    mutate_add_link_prob=0.05,
    mutate_link_weights_prob=0.9,
    mutate_gene_rate_prob=1.0,  # every gene perturbed in a weight mutation (NEAT 1.2.1 calls it with 1.0)
    weight_mut_power=2.5,
    mutdiff_coeff=0.4,
    disjoint_coeff=1.0,
    excess_coeff=1.0,
    survival_thresh=0.2,
    dropoff_age=15,
)
# What NEAT-GRU adds to those rates: its GRU operators (memory_task.py reuses both).
GRU_RATES = dict(
    mutate_add_gru_node_prob=0.03,
    mutate_gru_link_weights_prob=0.8,
    mutate_gru_gene_rate_prob=1.0,
    gru_weight_mut_power=2.5,
)
CONFIGS: dict[str, Config] = {
    "neat": PRESETS["ap_39"].replace(**XOR_RATES, mutate_only_prob=0.25),
    "neat-mut": PRESETS["ap_39"].replace(**XOR_RATES, mutate_only_prob=1.0),
    "neat-gru": PRESETS["ap_35"].replace(**XOR_RATES, mutate_only_prob=1.0, **GRU_RATES),
}


def evaluate(genomes: list, ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """Fitness and solved flag of every genome (one robot per genome and pattern, one compiled batch)."""
    from neatgru_controller.batched import compile_networks

    networks = compile_networks(genomes)
    n = len(genomes)
    state = networks.new_state(np.repeat(np.arange(n), len(PATTERNS)))  # flushed: one pattern per robot
    inputs = np.tile(PATTERNS, (n, 1))
    for _ in range(ticks):
        outputs = networks.activate(state, inputs)
    values = outputs[:, 0].reshape(n, len(PATTERNS))
    error = np.abs(values - TARGETS).sum(axis=1)
    solved = ((values > 0.5) == (TARGETS > 0.5)).all(axis=1)
    return (4.0 - error) ** 2, solved


def run_one(job: tuple[str, int, int, int]) -> dict:
    """One seed: generations until a solver appears (None = not within the cap)."""
    method, seed, cap, ticks = job
    population = Population(CONFIGS[method], seed=seed, start=start_genome(2, 1))
    for generation in range(cap + 1):
        genomes = population.ask()
        fitness, solved = evaluate(genomes, ticks)
        if solved.any():
            winner = genomes[int(np.flatnonzero(solved)[0])]
            hidden = sum(1 for n in winner.nodes if n.kind.value in ("hidden", "gru"))
            return {
                "method": method,
                "seed": seed,
                "generations": generation,
                "hidden": hidden,
                "evaluations": (generation + 1) * len(genomes),
            }
        population.tell(fitness.tolist())
    return {"method": method, "seed": seed, "generations": None, "hidden": None, "evaluations": None}


def summarise(rows: list[dict]) -> str:
    gens = [r["generations"] for r in rows if r["generations"] is not None]
    hidden = [r["hidden"] for r in rows if r["hidden"] is not None]
    evaluations = [r["evaluations"] for r in rows if r["evaluations"] is not None]
    failures = len(rows) - len(gens)
    if not gens:
        return f"{rows[0]['method']:<10} {len(rows):>5} {'-':>8} {'-':>8} {failures:>9}"
    return (
        f"{rows[0]['method']:<10} {len(rows):>5} {statistics.mean(gens):>8.1f} "
        f"{statistics.median(gens):>8.1f} {failures:>9} {max(gens):>8} {statistics.mean(hidden):>8.2f} "
        f"{statistics.mean(evaluations):>10.0f}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50, help="runs per method (seeds 0..N-1)")
    parser.add_argument(
        "--cap", type=int, default=300, help="generation cap (a run not solved by then fails)"
    )
    parser.add_argument("--ticks", type=int, default=4, help="ticks each pattern is held after a flush")
    parser.add_argument("--methods", default="neat,neat-gru", help="comma-separated: " + ",".join(CONFIGS))
    parser.add_argument("--workers", type=int, default=2, help="processes (parallel over seeds)")
    args = parser.parse_args(argv)
    methods = args.methods.split(",")
    unknown = [m for m in methods if m not in CONFIGS]
    if unknown:
        parser.error(f"unknown method(s) {unknown}")
    print(
        f"XOR, population 150, cap {args.cap} generations, {args.seeds} seeds, {args.ticks} ticks per pattern"
    )
    print(
        f"{'method':<10} {'runs':>5} {'mean':>8} {'median':>8} {'failures':>9} {'max':>8} {'hidden':>8} "
        f"{'evals':>10}"
    )
    with Pool(args.workers) as pool:
        for method in methods:
            start = time.perf_counter()
            jobs = [(method, seed, args.cap, args.ticks) for seed in range(args.seeds)]
            rows = pool.map(run_one, jobs)
            print(summarise(rows), f"  ({time.perf_counter() - start:.0f} s)", flush=True)
    print(
        "mean/median/max: generations to the first solver over the solved runs (generation 0 = start "
        "population); hidden: hidden + GRU nodes of that solver; evals: genomes evaluated until solved."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
