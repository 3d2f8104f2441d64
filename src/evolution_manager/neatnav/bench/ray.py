"""`neatnav bench ray`: the Ray backend beside the process pool, its overheads, and a simulated scale-out.

All on this machine, in one run, with the same genomes and trials (bearing NEAT-GRU, the full-size
generation by default: 150 genomes x 10 environments x 300 s):
1. `processes` (W worker processes) and `ray` (a local Ray of W CPUs), interleaved for --rounds rounds:
   seconds per generation (median of --repeats per round, each after a warm-up generation), the ratio,
   and Ray's scheduling overhead per generation (wall time of the batches - their compute time / W:
   dispatch, object store, result transfer and imbalance); also the CPU time that other processes used
   during the timed generations (Linux), which says how much the machine's other work distorted them,
   and the medians over the quiet generations (other processes <= QUIET_SHARE of the cores);
   --batches-per-worker sets Ray's cut (the backend's default: BATCHES_PER_WORKER);
2. the per-batch cost of Ray itself: no-op batches (no genome) on the same shared work item, one at a time
   (round trip) and all at once (driver time per batch);
3. a simulated scale-out: a local Ray of --scale-cpus CPUs (as many worker processes running 1-CPU
   tasks of 1 numba thread) against one of 1 CPU; on a machine with fewer cores the speed-up is bounded
   by its core count;
4. a projection to N cores from the measured parts: per generation, the driver's own work (the
   generation's mazes and A* M, overlapped with the batches; encoding, decoding and reproduction R), the
   batches' compute C (CPU-s) and the per-batch driver cost o with b·N batches (b: batches per worker):
   T(N) = max(M, C/N) + R + b·N·o. A campaign runs one run per CPU instead (no such limit):
5. the campaign projection: the CPU time of one run as a campaign task runs it (in-process, 1 numba
   thread): --campaign-generations x (CPU-s of a generation, mean of the early and grown states, + one
   reproduction) + a test evaluation (7 genomes x the 209 test mazes) every 25 generations; the
   campaign's wall time on N CPUs is ceil(runs / N) x that (CPU seconds: what other load on this machine
   inflates least).
Each part returns a typed result (`BackendComparison`, `BatchCost`, `ScaleOut`, `Projection`,
`CampaignProjection`: its printed lines and its --json entries), shown as soon as it has run; part 4 takes
parts 1 and 2's results as arguments. The numbers are noisy on a small shared machine: medians and ratios,
not single timings.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from evolution_manager.evaluation.ray_evaluator import BATCHES_PER_WORKER

from neatnav.parsers import add_time_limit_s

# A generation counts as quiet when other processes used at most this share of the machine's cores.
QUIET_SHARE = 0.05


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `neatnav bench ray`."""
    from neatnav.argtypes import non_negative_int, positive_int

    parser.add_argument("--population", type=positive_int, default=150, metavar="N", help="genomes")
    parser.add_argument("--trials", type=positive_int, default=10, metavar="N", help="mazes per genome")
    add_time_limit_s(parser)
    parser.add_argument(
        "--repeats",
        type=positive_int,
        default=3,
        metavar="N",
        help="timed generations per backend and round (after one warm-up)",
    )
    parser.add_argument(
        "--rounds",
        type=positive_int,
        default=2,
        metavar="N",
        help="rounds of part 1, the backends interleaved",
    )
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=2,
        metavar="W",
        help="worker processes / local Ray CPUs of part 1",
    )
    parser.add_argument(
        "--scale-cpus",
        type=positive_int,
        default=4,
        metavar="K",
        help="CPUs of the scaled-out local Ray of part 3 (against 1)",
    )
    parser.add_argument(
        "--batches-per-worker",
        type=positive_int,
        default=BATCHES_PER_WORKER,
        metavar="B",
        help="batches per CPU of the ray backend in parts 1, 3 and 4",
    )
    parser.add_argument("--project", default="8,32,64", help="core counts of the projection")
    parser.add_argument(
        "--state",
        choices=("early", "complex"),
        default="early",
        help="generation-0 genomes or grown ones (see bench evolve)",
    )
    parser.add_argument("--seed", type=non_negative_int, default=1, metavar="N", help="seed of the genomes")
    parser.add_argument("--parts", default="1,2,3,4,5", help="which parts to run (see the description)")
    parser.add_argument(
        "--campaign-runs",
        type=positive_int,
        default=40,
        metavar="N",
        help="runs of the projected campaign (the paper's: 20 per method)",
    )
    parser.add_argument(
        "--campaign-generations",
        type=positive_int,
        default=1000,
        metavar="N",
        help="generations per run of the projected campaign",
    )
    parser.add_argument("--campaign-cores", default="2,8,16,32,40,64", help="core counts of part 5")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the numbers as JSON")


def _cpu_seconds() -> tuple[float, float]:
    """(CPU-s the whole machine has been busy, CPU-s of this process and its descendants) so far (Linux;
    elsewhere zeros). The pool's workers and a local Ray's processes descend from this process."""
    if not os.path.exists("/proc/stat"):
        return 0.0, 0.0
    tick = os.sysconf("SC_CLK_TCK")
    fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9]]
    busy = sum(fields) - fields[3] - fields[4]  # all but idle and iowait
    children: dict[int, list[int]] = {}
    used: dict[int, int] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:  # a process may end while it is read
                stat = Path(f"/proc/{name}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            children.setdefault(int(stat[1]), []).append(int(name))
            used[int(name)] = sum(int(x) for x in stat[11:13])  # utime, stime (children's: when reaped)
    own, todo = 0, [os.getpid()]
    while todo:
        pid = todo.pop()
        own += used.get(pid, 0)
        todo.extend(children.get(pid, []))
    return busy / tick, own / tick


def _generations(
    backend: str, workers: int, genomes: list[Any], task: Any, repeats: int, threads: int, batches: int
) -> Iterator[tuple[float, float, Any]]:
    """Yield (seconds, CPU-s of other processes, evaluator) per timed generation, after a warm-up one."""
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.evaluation.ray_evaluator import RayEvaluator

    if backend == "ray":
        evaluator: Any = RayEvaluator(workers, threads_per_batch=threads, batches_per_worker=batches)
    else:
        evaluator = make_evaluator(backend, workers)
    with evaluator:
        evaluator.evaluate(genomes, task, generation=1)  # kernels loaded, workers started
        for repeat in range(repeats):
            busy, own = _cpu_seconds()
            started = time.perf_counter()
            evaluator.evaluate(genomes, task, generation=2 + repeat)
            seconds = time.perf_counter() - started
            busy_after, own_after = _cpu_seconds()
            yield seconds, max(0.0, (busy_after - busy) - (own_after - own)), evaluator


@dataclass(frozen=True)
class RayCosts:
    """What the ray backend adds to a timing: medians per generation."""

    overhead_ms: float  # wall of the batches - their compute / W
    compute_s: float  # CPU-s of the batches
    batches: int


@dataclass(frozen=True)
class QuietGenerations:
    """The generations during which other processes used at most QUIET_SHARE of the cores."""

    s_per_gen: float | None  # their median (None: there was none)
    generations: int


@dataclass(frozen=True)
class Timing:
    """One backend's timed generations: seconds each (and the CPU-s other processes used meanwhile)."""

    s_per_gen: float  # median
    seconds: list[float]
    other_cpu_s: list[float]
    ray: RayCosts | None = None  # the ray backend only
    quiet: QuietGenerations | None = None  # merged rounds only (`_merged`)

    def report(self) -> dict[str, Any]:
        """The --json entry."""
        out: dict[str, Any] = {"s_per_gen": self.s_per_gen, "seconds": self.seconds}
        out["other_cpu_s"] = self.other_cpu_s
        if self.ray is not None:
            out.update(asdict(self.ray))
        if self.quiet is not None:
            out.update(quiet_s_per_gen=self.quiet.s_per_gen, quiet_generations=self.quiet.generations)
        return out

    @property
    def costs(self) -> RayCosts:
        """The ray costs (a ValueError for a timing without them)."""
        if self.ray is None:
            raise ValueError("bench ray: this timing has no ray costs (not the ray backend)")
        return self.ray


def _timed(
    backend: str,
    workers: int,
    genomes: list[Any],
    task: Any,
    repeats: int,
    threads: int = 0,
    batches: int = BATCHES_PER_WORKER,
) -> Timing:
    seconds, others, overhead, compute, n_batches = [], [], [], [], []
    for s, other, evaluator in _generations(backend, workers, genomes, task, repeats, threads, batches):
        seconds.append(s)
        others.append(other)
        if backend == "ray":
            overhead.append(evaluator.overhead_s)
            compute.append(sum(evaluator.batch_cpu_seconds))
            n_batches.append(len(evaluator.batch_seconds))
    ray = None
    if backend == "ray":
        ray = RayCosts(1000 * statistics.median(overhead), statistics.median(compute), n_batches[0])
    return Timing(
        s_per_gen=statistics.median(seconds),
        seconds=[round(s, 3) for s in seconds],
        other_cpu_s=[round(o, 2) for o in others],
        ray=ray,
    )


def _merged(rounds: list[Timing], cores: int) -> Timing:
    """One backend's rounds as one: the median over every timed generation (ray: of each measure), and
    over the quiet ones (other processes used at most QUIET_SHARE of the `cores`; None: none was)."""
    seconds = [s for r in rounds for s in r.seconds]
    others = [o for r in rounds for o in r.other_cpu_s]
    quiet = [s for s, o in zip(seconds, others, strict=True) if o <= QUIET_SHARE * cores * s]
    ray = None
    if rounds[0].ray is not None:
        ray = RayCosts(
            overhead_ms=statistics.median(r.costs.overhead_ms for r in rounds),
            compute_s=statistics.median(r.costs.compute_s for r in rounds),
            batches=rounds[0].costs.batches,
        )
    return Timing(
        s_per_gen=statistics.median(seconds),
        seconds=seconds,
        other_cpu_s=others,
        ray=ray,
        quiet=QuietGenerations(statistics.median(quiet) if quiet else None, len(quiet)),
    )


@dataclass(frozen=True)
class BatchCost:
    """Part 2: Ray's own cost per batch (no-op batches)."""

    round_trip_ms: float  # one at a time
    per_batch_ms: float  # driver time per batch, all in flight

    def report(self) -> dict[str, Any]:
        """Its --json entries."""
        return {"per_batch": asdict(self)}

    def lines(self) -> list[str]:
        """Its printed lines."""
        return [
            f"2. ray per batch: round trip {self.round_trip_ms:.2f} ms, "
            f"driver time {self.per_batch_ms:.2f} ms (no-op batches, all in flight)"
        ]


def _batch_overhead(task: Any, cpus: int, n: int = 64) -> BatchCost:
    """Ray's own cost per batch: no-op batches on a generation's shared work item (local Ray)."""
    from evolution_manager.evaluation import ray_cluster
    from evolution_manager.evaluation.ray_evaluator import run_batch
    from evolution_manager.evaluation.work import encode_trial_source, work_item
    from evolution_manager.experiment.tasks import SimOptions

    owned = ray_cluster.connect(num_cpus=cpus)
    try:
        ray = ray_cluster.ray_module()
        remote = ray.remote(num_cpus=1, max_retries=0)(run_batch)
        trials = task.trials(1)
        options: SimOptions = {
            "success_radius_m": None,
            "time_limit_ticks": None,
            "record_trajectories": False,
        }
        shared = [ray.put(work_item(task, encode_trial_source(trials), [], options))]
        ray.get([remote.remote(shared, []) for _ in range(8)])  # warm: workers up, shared item decoded
        started = time.perf_counter()
        for _ in range(n):
            ray.get(remote.remote(shared, []))
        round_trip = (time.perf_counter() - started) / n
        started = time.perf_counter()
        ray.get([remote.remote(shared, []) for _ in range(n)])
        throughput = (time.perf_counter() - started) / n
    finally:
        if owned:
            ray_cluster.shutdown()
    return BatchCost(round_trip_ms=1000 * round_trip, per_batch_ms=1000 * throughput)


@dataclass(frozen=True)
class SerialCost:
    """The driver's work per generation that no backend parallelises (s, medians)."""

    trials_s: float  # the generation's mazes and A* (overlapped with the batches)
    encode_s: float
    decode_s: float
    tell_s: float  # reproduction

    @property
    def serial_s(self) -> float:
        """All of it."""
        return self.trials_s + self.encode_s + self.decode_s + self.tell_s

    def report(self) -> dict[str, float]:
        """Its --json entries."""
        return {**asdict(self), "serial_s": self.serial_s}


def _serial_seconds(genomes: list[Any], task: Any) -> SerialCost:
    """The driver's work per generation that no backend parallelises (median of 3)."""
    from evolution_manager.evaluation.genome_columns import genome_to_columns
    from evolution_manager.evaluation.work import decode_outcomes, encode_outcomes
    from evolution_manager.experiment.tasks import Outcomes
    from neatgru_controller.config import PRESETS
    from neatgru_controller.population import Population, start_genome

    trials_s, encode_s, decode_s, tell_s = [], [], [], []
    shape = (len(genomes), task.n_trials)  # the replies' size matters, not their values
    flags, zeros = np.zeros(shape, dtype=bool), np.zeros(shape)
    reply = encode_outcomes(Outcomes(flags, flags, zeros.astype(np.int32), zeros, zeros))
    pop = Population(PRESETS["ap_35"].replace(pop_size=len(genomes)), 1, start=start_genome(15, 2))
    rng = np.random.default_rng(0)
    for generation in range(2, 5):
        started = time.perf_counter()
        task.trials(generation)
        trials_s.append(time.perf_counter() - started)
        started = time.perf_counter()
        [genome_to_columns(g) for g in genomes]
        encode_s.append(time.perf_counter() - started)
        started = time.perf_counter()
        decode_outcomes(reply)
        decode_s.append(time.perf_counter() - started)
        pop.ask()
        started = time.perf_counter()
        pop.tell(rng.random(len(genomes)).tolist())
        tell_s.append(time.perf_counter() - started)
    return SerialCost(
        trials_s=statistics.median(trials_s),
        encode_s=statistics.median(encode_s),
        decode_s=statistics.median(decode_s),
        tell_s=statistics.median(tell_s),
    )


@dataclass(frozen=True)
class RunCost:
    """CPU seconds of one run as a campaign task runs it (1 numba thread)."""

    early_cpu_s: float  # a generation of generation-0 genomes
    grown_cpu_s: float  # ... of grown ones
    test_eval_cpu_s: float  # one test evaluation
    run_cpu_h: float  # the whole run


def _run_cpu_seconds(task: Any, early: list[Any], grown: list[Any], generations: int) -> RunCost:
    """CPU seconds of one run at 1 numba thread (a campaign task's setting): generations and tests."""
    import numba
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.experiment.tasks import (
        BEARING_TICKS,
        TEST_RADIUS_M,
        default_test_envs_dir,
        load_test_set,
    )

    numba.set_num_threads(1)
    evaluator = make_evaluator("inprocess")
    evaluator.evaluate(early[:2], task, generation=1)  # kernels loaded
    per_state = []
    for genomes in (early, grown):
        started = time.process_time()
        evaluator.evaluate(genomes, task, generation=2)
        per_state.append(time.process_time() - started)
    test_set = load_test_set(default_test_envs_dir())
    started = time.process_time()
    evaluator.run(grown[:7], task, test_set, success_radius_m=TEST_RADIUS_M, time_limit_ticks=BEARING_TICKS)
    test_s = time.process_time() - started
    numba.set_num_threads(int(getattr(numba.config, "NUMBA_NUM_THREADS")))  # noqa: B009 (untyped)
    generation_s = statistics.mean(per_state)
    return RunCost(
        early_cpu_s=per_state[0],
        grown_cpu_s=per_state[1],
        test_eval_cpu_s=test_s,
        run_cpu_h=(generations * generation_s + generations // 25 * test_s) / 3600,
    )


def _projected_s(
    serial: SerialCost, compute_s: float, per_batch_s: float, cores: int, batches_per_worker: int
) -> float:
    """Seconds per generation on `cores` CPUs: the driver builds the mazes (+A*) while the batches run."""
    rest = serial.serial_s - serial.trials_s  # encoding, decoding, reproduction: not overlapped
    return max(serial.trials_s, compute_s / cores) + rest + batches_per_worker * cores * per_batch_s


@dataclass(frozen=True)
class BackendComparison:
    """Part 1: the process pool and a local Ray of the same size, their rounds merged."""

    workers: int
    processes: Timing
    ray: Timing

    @property
    def ratio(self) -> float:
        """Ray's seconds per generation over the pool's."""
        return self.ray.s_per_gen / self.processes.s_per_gen

    @property
    def quiet(self) -> tuple[float | None, float | None]:
        """The quiet generations' medians (processes, ray)."""
        return _quiet_s(self.processes), _quiet_s(self.ray)

    @property
    def quiet_ratio(self) -> float | None:
        """The same ratio over the quiet generations only (None: one backend had none)."""
        processes, ray = self.quiet
        return ray / processes if processes is not None and ray is not None else None

    def report(self) -> dict[str, Any]:
        """Its --json entries."""
        return {
            "processes": self.processes.report(),
            "ray": self.ray.report(),
            "ray_over_processes": self.ratio,
            "quiet_ray_over_processes": self.quiet_ratio,
        }

    def lines(self) -> list[str]:
        """Its printed lines."""
        processes, ray, costs = self.processes, self.ray, self.ray.costs
        lines = [
            f"1. processes ({self.workers} workers): {processes.s_per_gen:.2f} s/gen {processes.seconds}",
            f"   ray ({self.workers} CPUs, {costs.batches} batches): {ray.s_per_gen:.2f} s/gen {ray.seconds}",
            f"   CPU-s of other processes per generation: processes {processes.other_cpu_s}, "
            f"ray {ray.other_cpu_s}",
            f"   ratio ray / processes {self.ratio:.3f} (target <= 1.10)",
        ]
        quiet = self.quiet
        if self.quiet_ratio is not None and quiet[0] is not None and quiet[1] is not None:
            lines.append(
                f"   quiet generations only (other processes <= {QUIET_SHARE:.0%} of the cores): processes "
                f"{quiet[0]:.2f} s/gen ({_quiet_count(processes)}), ray {quiet[1]:.2f} s/gen "
                f"({_quiet_count(ray)}), ratio {self.quiet_ratio:.3f}"
            )
        else:
            lines.append(
                f"   no quiet generation of both (other processes <= {QUIET_SHARE:.0%} of the cores)"
            )
        lines.append(
            f"   ray scheduling overhead: {costs.overhead_ms:.0f} ms/gen (wall of the batches - their "
            f"compute / {self.workers}; compute {costs.compute_s:.2f} CPU-s/gen)"
        )
        return lines


def _quiet_s(timing: Timing) -> float | None:
    return timing.quiet.s_per_gen if timing.quiet is not None else None


def _quiet_count(timing: Timing) -> int:
    return timing.quiet.generations if timing.quiet is not None else 0


def _part1(args: argparse.Namespace, genomes: list[Any], task: Any, usable_cores: int) -> BackendComparison:
    # Interleaved, so that a change in the machine's load hits every backend alike.
    runs: dict[str, list[Timing]] = {"processes": [], "ray": []}
    for _ in range(args.rounds):
        for backend, rounds in runs.items():
            rounds.append(
                _timed(backend, args.workers, genomes, task, args.repeats, batches=args.batches_per_worker)
            )
    return BackendComparison(
        workers=args.workers,
        processes=_merged(runs["processes"], usable_cores),
        ray=_merged(runs["ray"], usable_cores),
    )


@dataclass(frozen=True)
class ScaleOut:
    """Part 3: a local Ray of `cpus` 1-CPU workers against one of 1 CPU (1-thread tasks)."""

    cpus: int
    one: Timing
    many: Timing
    usable_cores: int

    @property
    def speedup(self) -> float:
        """Of the `cpus` over 1."""
        return self.one.s_per_gen / self.many.s_per_gen

    def report(self) -> dict[str, Any]:
        """Its --json entries."""
        return {
            "scale_out": {
                "cpus_1": self.one.report(),
                f"cpus_{self.cpus}": self.many.report(),
                "speedup": self.speedup,
            }
        }

    def lines(self) -> list[str]:
        """Its printed lines."""
        return [
            f"3. scale-out (1-thread tasks): ray 1 CPU {self.one.s_per_gen:.2f} s/gen, {self.cpus} CPUs "
            f"{self.many.s_per_gen:.2f} s/gen: speed-up {self.speedup:.2f}x "
            f"(bounded by the {self.usable_cores} usable cores); compute {self.one.costs.compute_s:.2f} and "
            f"{self.many.costs.compute_s:.2f} CPU-s/gen"
        ]


def _part3(args: argparse.Namespace, genomes: list[Any], task: Any, usable_cores: int) -> ScaleOut:
    # 1 numba thread per task: K workers of 1 CPU each against 1 (threaded tasks would use more).
    one = _timed("ray", 1, genomes, task, args.repeats, threads=1, batches=args.batches_per_worker)
    many = _timed(
        "ray", args.scale_cpus, genomes, task, args.repeats, threads=1, batches=args.batches_per_worker
    )
    return ScaleOut(cpus=args.scale_cpus, one=one, many=many, usable_cores=usable_cores)


@dataclass(frozen=True)
class Projection:
    """Part 4: seconds per generation of one run on N cores, from parts 1 and 2 and the driver's work."""

    serial: SerialCost
    compute_s: float  # part 1's ray compute, CPU-s/gen
    per_batch_s: float  # part 2's driver time per batch
    s_per_gen: dict[int, float]  # by core count, 1 first

    @property
    def speedup(self) -> dict[int, float]:
        """Over 1 core, by core count."""
        return {n: self.s_per_gen[1] / s for n, s in self.s_per_gen.items()}

    def report(self) -> dict[str, Any]:
        """Its --json entries."""
        speedup = self.speedup
        projection = {n: {"s_per_gen": s, "speedup": speedup[n]} for n, s in self.s_per_gen.items()}
        return {"serial": self.serial.report(), "projection": projection}

    def lines(self) -> list[str]:
        """Its printed lines."""
        serial, speedup = self.serial, self.speedup
        lines = [
            f"4. projection (one run): mazes+A* M = {serial.trials_s * 1000:.0f} ms/gen (overlapped), "
            f"R = {(serial.serial_s - serial.trials_s) * 1000:.0f} ms/gen (encode "
            f"{serial.encode_s * 1000:.0f}, decode {serial.decode_s * 1000:.0f}, tell "
            f"{serial.tell_s * 1000:.0f}), compute C = {self.compute_s:.2f} CPU-s/gen, o = "
            f"{self.per_batch_s * 1000:.2f} ms/batch; 1 core {self.s_per_gen[1]:.2f} s/gen"
        ]
        for n, s in list(self.s_per_gen.items())[1:]:
            lines.append(f"   {n:3d} cores: {s:.3f} s/gen, speed-up {speedup[n]:.1f}x over 1 core")
        return lines


def _part4(
    args: argparse.Namespace,
    genomes: list[Any],
    task: Any,
    backends: BackendComparison,
    per_batch: BatchCost,
) -> Projection:
    serial = _serial_seconds(genomes, task)
    compute, o = backends.ray.costs.compute_s, per_batch.per_batch_ms / 1000
    cores = [1] + [int(x) for x in args.project.split(",") if x.strip()]
    s_per_gen = {n: _projected_s(serial, compute, o, n, args.batches_per_worker) for n in cores}
    return Projection(serial=serial, compute_s=compute, per_batch_s=o, s_per_gen=s_per_gen)


@dataclass(frozen=True)
class CampaignProjection:
    """Part 5: one run's CPU time at 1 thread and the campaign's wall time on N CPUs."""

    runs: int
    generations: int
    run_cost: RunCost
    wall_h: dict[int, float]  # by CPU count

    def report(self) -> dict[str, Any]:
        """Its --json entries."""
        return {"campaign": {**asdict(self.run_cost), "wall_h": self.wall_h}}

    def lines(self) -> list[str]:
        """Its printed lines."""
        cost, generations = self.run_cost, self.generations
        lines = [
            f"5. campaign: one run at 1 thread = {generations} x "
            f"{statistics.mean([cost.early_cpu_s, cost.grown_cpu_s]):.2f} CPU-s/gen (early "
            f"{cost.early_cpu_s:.2f}, grown {cost.grown_cpu_s:.2f}) + "
            f"{generations // 25} tests x {cost.test_eval_cpu_s:.1f} CPU-s = "
            f"{cost.run_cpu_h:.2f} CPU-h"
        ]
        lines += [f"   {self.runs} runs on {n:3d} CPUs: {h:.1f} h" for n, h in self.wall_h.items()]
        return lines


def _part5(args: argparse.Namespace, early: list[Any], task: Any) -> CampaignProjection:
    from neatnav.bench.evolve import grown_population

    grown = grown_population(len(early), args.seed, 10.0)[0]
    run_cost = _run_cpu_seconds(task, early, grown, args.campaign_generations)
    hours = {
        n: math.ceil(args.campaign_runs / n) * run_cost.run_cpu_h
        for n in (int(x) for x in args.campaign_cores.split(",") if x.strip())
    }
    return CampaignProjection(args.campaign_runs, args.campaign_generations, run_cost, hours)


PartResult = BackendComparison | BatchCost | ScaleOut | Projection | CampaignProjection
P = TypeVar("P", BackendComparison, BatchCost, ScaleOut, Projection, CampaignProjection)


def run(args: argparse.Namespace) -> int:
    """Run the parts asked for, print each as it ends (and --json)."""
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.config import PRESETS
    from neatgru_controller.population import Population, start_genome

    from neatnav.bench.evolve import grown_population

    parts = {int(p) for p in args.parts.split(",") if p.strip()}
    cores = os.cpu_count() or 1
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else cores
    task = make_task("bearing", args.seed, n_trials=args.trials, time_limit_s=args.time_limit)
    early = Population(
        PRESETS["ap_35"].replace(pop_size=args.population), args.seed, start=start_genome(15, 2)
    ).ask()
    genomes = early if args.state == "early" else grown_population(args.population, args.seed, 10.0)[0]
    report: dict[str, Any] = {
        "load_average_start": os.getloadavg()[0],
        "machine_cores": cores,
        "usable_cores": usable,
        "generation": f"{args.population} genomes x {args.trials} envs x {args.time_limit:g} s "
        f"({args.state})",
    }
    print(
        f"bench ray: bearing NEAT-GRU, {report['generation']}; {cores} cores ({usable} usable); "
        f"medians of {args.repeats} generations after a warm-up"
    )
    results: list[PartResult] = []  # each part printed as soon as it has run

    def shown(part: P) -> P:
        results.append(part)
        print("\n".join(part.lines()))
        return part

    # Part 4 projects from parts 1 and 2, so asking for it runs (and shows) them too.
    backends = shown(_part1(args, genomes, task, usable)) if parts & {1, 4} else None
    per_batch = shown(_batch_overhead(task, args.workers)) if parts & {2, 4} else None
    if 3 in parts:
        shown(_part3(args, genomes, task, usable))
    if 4 in parts and backends is not None and per_batch is not None:
        shown(_part4(args, genomes, task, backends, per_batch))
    if 5 in parts:
        shown(_part5(args, early, task))
    for part in results:
        report.update(part.report())
    report["load_average_end"] = os.getloadavg()[0]
    print(
        f"load average (1 min) at the start {report['load_average_start']:.1f}, at the end "
        f"{report['load_average_end']:.1f} (above {usable}: other work shared the cores)"
    )
    if args.json:
        args.json.write_text(json.dumps(report, indent=2, default=float) + "\n", encoding="utf-8")
    return 0
