"""Tasks that need memory: recall a value given once, after a delay (T-maze style). Prints a table.

Inputs: bias, value, store, go. The output read on the go tick must be > 0.5 when the remembered value
was +1 and < 0.5 when it was -1. At the go tick nothing in the inputs tells the answer, so a network
without internal state scores about half the trials. The delays vary between trials (--delays), so that
the one-tick-per-hop delay of the relaxation network cannot stand in for memory.
- `gated` (default, the benchmark): the value input carries a random +-1 on EVERY tick (fixed distractor
  sequences); the store input marks the one tick (1..3) whose value must be recalled at go. A lone
  sigmoid latch cannot be both deaf to the distractors and writable on store (a gated memory is needed:
  one GRU, or several neurons).
- `cue`: the value is shown on tick 0 only, then silence (a T-maze cue); a self-looped neuron suffices.
Fitness = (T - sum |error|)^2 over the T = 2 x len(delays) trials; solved when every trial is on the right
side of 0.5. "held-out" re-tests each first solver on 10 fresh distractor sequences (memorising the
training sequences instead of the value shows up there).

Both methods share one configuration and differ only in the GRU operators (crossover off for both,
mutation-only as in the original NEAT-GRU); NEAT can still build memory with recurrent links, NEAT-GRU
also with GRU nodes.

    .venv/bin/python benchmarks/memory_task.py --seeds 10 --workers 2      (about 6 min on 2 cores)
    .venv/bin/python benchmarks/memory_task.py --task cue --delays 3,6,9,12   (the easy variant, seconds)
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
from xor import GRU_RATES, XOR_RATES  # noqa: E402  (benchmarks/, the script's own folder, is on sys.path)

RATES = dict(XOR_RATES, mutate_only_prob=1.0)  # the XOR benchmark's rates, mutation only
CONFIGS: dict[str, Config] = {
    "neat": PRESETS["ap_39"].replace(**RATES),
    "neat-gru": PRESETS["ap_35"].replace(**RATES, **GRU_RATES),
}


def trial_inputs(
    delays: list[int], task: str, distractor_seed: int = 12345
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs [ticks, trials, 4] (bias, value, store, go), the go tick and the target of every trial.

    cue   : the value input is +-1 on tick 0 only (the store input stays 0).
    gated : the value input is a random +-1 on EVERY tick (fixed pseudo-random distractors); the store
            input marks the one tick (1..3) whose value must be recalled at go. A lone sigmoid latch
            cannot be both deaf to the distractors and writable on store; a gated memory (GRU) can.
    """
    targets = np.array([1.0, -1.0] * len(delays))
    n_trials = len(targets)
    store_tick = 1 + np.arange(n_trials) % 3 if task == "gated" else np.zeros(n_trials, dtype=int)
    go_tick = store_tick + np.repeat(delays, 2) + 1
    ticks = int(go_tick.max()) + 1
    inputs = np.zeros((ticks, n_trials, 4))
    inputs[:, :, 0] = 1.0
    trials = np.arange(n_trials)
    if task == "gated":
        inputs[:, :, 1] = np.where(
            np.random.default_rng(distractor_seed).random((ticks, n_trials)) < 0.5, -1.0, 1.0
        )
        inputs[store_tick, trials, 2] = 1.0
    inputs[store_tick, trials, 1] = targets
    inputs[go_tick, trials, 3] = 1.0
    return inputs, go_tick, (targets > 0).astype(float)


def evaluate(
    genomes: list, delays: list[int], task: str, distractor_seed: int = 12345
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fitness, solved flag and fraction of correct trials of every genome."""
    from neatgru_controller.batched import compile_networks

    inputs, go_tick, targets = trial_inputs(delays, task, distractor_seed)
    n_trials = len(targets)
    networks = compile_networks(genomes)
    n = len(genomes)
    state = networks.new_state(np.repeat(np.arange(n), n_trials))
    read = np.zeros((n, n_trials))
    for t in range(inputs.shape[0]):
        out = networks.activate(state, np.tile(inputs[t], (n, 1)))[:, 0].reshape(n, n_trials)
        now = go_tick == t
        read[:, now] = out[:, now]
    error = np.abs(read - targets).sum(axis=1)
    correct = (read > 0.5) == (targets > 0.5)
    return (n_trials - error) ** 2, correct.all(axis=1), correct.mean(axis=1)


def run_one(job: tuple[str, int, int, tuple[int, ...], str]) -> dict:
    method, seed, cap, delays, task = job
    population = Population(CONFIGS[method], seed=seed, start=start_genome(3, 1))
    for generation in range(cap + 1):
        genomes = population.ask()
        fitness, solved, _ = evaluate(genomes, list(delays), task)
        if solved.any():
            winner = genomes[int(np.flatnonzero(solved)[0])]
            # Generalisation: the same trials with 10 fresh distractor sequences.
            held_out = [evaluate([winner], list(delays), task, 1000 + k)[2][0] for k in range(10)]
            grus = len(winner.gru_nodes)
            hidden = sum(1 for n in winner.nodes if n.kind.value == "hidden")
            recurrent = sum(1 for c in winner.connections if c.enabled and c.recurrent)
            return dict(
                seed=seed,
                generations=generation,
                gru=grus,
                hidden=hidden,
                recurrent=recurrent,
                held_out=float(np.mean(held_out)),
            )
        population.tell(fitness.tolist())
    return {"seed": seed, "generations": None}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="runs per method (seeds 0..N-1)")
    parser.add_argument("--cap", type=int, default=200, help="generation cap")
    parser.add_argument(
        "--delays", default="3,6,9,12,15,18,21,24", help="comma-separated silent ticks between cue and go"
    )
    parser.add_argument("--task", choices=("gated", "cue"), default="gated", help="see trial_inputs")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    delays = tuple(int(d) for d in args.delays.split(","))
    print(
        f"{args.task} recall, delays {list(delays)}, population 150, cap {args.cap} generations, "
        f"{args.seeds} seeds"
    )
    header = (
        f"{'method':<9} {'runs':>5} {'solved':>7} {'mean gen':>9} {'median':>7} {'GRU':>5} {'hidden':>7} "
        f"{'rec':>5} {'held-out':>9}"
    )
    print(header)
    with Pool(args.workers) as pool:
        for method in CONFIGS:
            start = time.perf_counter()
            rows = pool.map(
                run_one, [(method, seed, args.cap, delays, args.task) for seed in range(args.seeds)]
            )
            done = [r for r in rows if r["generations"] is not None]
            if done:
                gens = [r["generations"] for r in done]
                stats = (
                    f"{statistics.mean(gens):>9.1f} {statistics.median(gens):>7.1f} "
                    f"{statistics.mean(r['gru'] for r in done):>5.2f} "
                    f"{statistics.mean(r['hidden'] for r in done):>7.2f} "
                    f"{statistics.mean(r['recurrent'] for r in done):>5.2f} "
                    f"{statistics.mean(r['held_out'] for r in done):>9.3f}"
                )
            else:
                stats = f"{'-':>9} {'-':>7} {'-':>5} {'-':>7} {'-':>5} {'-':>9}"
            elapsed = time.perf_counter() - start
            print(f"{method:<9} {len(rows):>5} {len(done):>7} {stats}  ({elapsed:.0f} s)", flush=True)
    print(
        "solved: runs with a solver within the cap; mean gen/median over solved runs; GRU, hidden, rec: "
        "GRU nodes, hidden neurons and enabled recurrent genes of the first solver (means); held-out: its "
        "fraction of correct trials on 10 fresh distractor sequences (1.0 = it really remembers)."
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
