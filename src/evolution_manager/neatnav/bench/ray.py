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
The numbers are noisy on a small shared machine: medians and ratios, not single timings.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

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


def _timed(
    backend: str,
    workers: int,
    genomes: list[Any],
    task: Any,
    repeats: int,
    threads: int = 0,
    batches: int = BATCHES_PER_WORKER,
) -> dict[str, Any]:
    seconds, others, overhead, compute, n_batches = [], [], [], [], []
    for s, other, evaluator in _generations(backend, workers, genomes, task, repeats, threads, batches):
        seconds.append(s)
        others.append(other)
        if backend == "ray":
            overhead.append(evaluator.overhead_s)
            compute.append(sum(evaluator.batch_cpu_seconds))
            n_batches.append(len(evaluator.batch_seconds))
    out: dict[str, Any] = {
        "s_per_gen": statistics.median(seconds),
        "seconds": [round(s, 3) for s in seconds],
        "other_cpu_s": [round(o, 2) for o in others],
    }
    if backend == "ray":
        out.update(
            overhead_ms=1000 * statistics.median(overhead),
            compute_s=statistics.median(compute),
            batches=n_batches[0],
        )
    return out


def _merged(rounds: list[dict[str, Any]], cores: int) -> dict[str, Any]:
    """One backend's rounds as one: the median over every timed generation (ray: of each measure), and
    over the quiet ones (other processes used at most QUIET_SHARE of the `cores`; None: none was)."""
    seconds = [s for r in rounds for s in r["seconds"]]
    others = [o for r in rounds for o in r["other_cpu_s"]]
    quiet = [s for s, o in zip(seconds, others, strict=True) if o <= QUIET_SHARE * cores * s]
    out = dict(rounds[0], seconds=seconds, s_per_gen=statistics.median(seconds), other_cpu_s=others)
    out.update(quiet_s_per_gen=statistics.median(quiet) if quiet else None, quiet_generations=len(quiet))
    for key in ("overhead_ms", "compute_s"):
        if key in out:
            out[key] = statistics.median(r[key] for r in rounds)
    return out


def _batch_overhead(task: Any, cpus: int, n: int = 64) -> dict[str, float]:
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
    return {"round_trip_ms": 1000 * round_trip, "per_batch_ms": 1000 * throughput}


def _serial_seconds(genomes: list[Any], task: Any) -> dict[str, float]:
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
    parts = {
        "trials_s": statistics.median(trials_s),
        "encode_s": statistics.median(encode_s),
        "decode_s": statistics.median(decode_s),
        "tell_s": statistics.median(tell_s),
    }
    parts["serial_s"] = sum(parts.values())
    return parts


def _run_cpu_seconds(task: Any, early: list[Any], grown: list[Any], generations: int) -> dict[str, float]:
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
    return {
        "early_cpu_s": per_state[0],
        "grown_cpu_s": per_state[1],
        "test_eval_cpu_s": test_s,
        "run_cpu_h": (generations * generation_s + generations // 25 * test_s) / 3600,
    }


def _projected_s(
    serial: dict[str, float], compute_s: float, per_batch_s: float, cores: int, batches_per_worker: int
) -> float:
    """Seconds per generation on `cores` CPUs: the driver builds the mazes (+A*) while the batches run."""
    rest = serial["serial_s"] - serial["trials_s"]  # encoding, decoding, reproduction: not overlapped
    return max(serial["trials_s"], compute_s / cores) + rest + batches_per_worker * cores * per_batch_s


def _part1(args: argparse.Namespace, genomes: list[Any], task: Any, report: dict[str, Any]) -> None:
    # Interleaved, so that a change in the machine's load hits every backend alike.
    runs: dict[str, list[dict[str, Any]]] = {"processes": [], "ray": []}
    for _ in range(args.rounds):
        for backend, rounds in runs.items():
            rounds.append(
                _timed(backend, args.workers, genomes, task, args.repeats, batches=args.batches_per_worker)
            )
    processes, ray = (
        _merged(runs["processes"], report["usable_cores"]),
        _merged(runs["ray"], report["usable_cores"]),
    )
    report.update(processes=processes, ray=ray, ray_over_processes=ray["s_per_gen"] / processes["s_per_gen"])
    quiet = processes["quiet_s_per_gen"], ray["quiet_s_per_gen"]
    report["quiet_ray_over_processes"] = quiet[1] / quiet[0] if None not in quiet else None
    print(f"1. processes ({args.workers} workers): {processes['s_per_gen']:.2f} s/gen {processes['seconds']}")
    print(
        f"   ray ({args.workers} CPUs, {ray['batches']} batches): {ray['s_per_gen']:.2f} s/gen "
        f"{ray['seconds']}"
    )
    print(
        f"   CPU-s of other processes per generation: processes {processes['other_cpu_s']}, "
        f"ray {ray['other_cpu_s']}"
    )
    print(f"   ratio ray / processes {report['ray_over_processes']:.3f} (target <= 1.10)")
    if report["quiet_ray_over_processes"] is not None:
        print(
            f"   quiet generations only (other processes <= {QUIET_SHARE:.0%} of the cores): processes "
            f"{quiet[0]:.2f} s/gen ({processes['quiet_generations']}), ray {quiet[1]:.2f} s/gen "
            f"({ray['quiet_generations']}), ratio {report['quiet_ray_over_processes']:.3f}"
        )
    else:
        print(f"   no quiet generation of both (other processes <= {QUIET_SHARE:.0%} of the cores)")
    print(
        f"   ray scheduling overhead: {ray['overhead_ms']:.0f} ms/gen (wall of the batches - their "
        f"compute / {args.workers}; compute {ray['compute_s']:.2f} CPU-s/gen)"
    )


def _part3(args: argparse.Namespace, genomes: list[Any], task: Any, report: dict[str, Any]) -> None:
    # 1 numba thread per task: K workers of 1 CPU each against 1 (threaded tasks would use more).
    one = _timed("ray", 1, genomes, task, args.repeats, threads=1, batches=args.batches_per_worker)
    many = _timed(
        "ray", args.scale_cpus, genomes, task, args.repeats, threads=1, batches=args.batches_per_worker
    )
    speedup = one["s_per_gen"] / many["s_per_gen"]
    report["scale_out"] = {"cpus_1": one, f"cpus_{args.scale_cpus}": many, "speedup": speedup}
    print(
        f"3. scale-out (1-thread tasks): ray 1 CPU {one['s_per_gen']:.2f} s/gen, {args.scale_cpus} CPUs "
        f"{many['s_per_gen']:.2f} s/gen: speed-up {speedup:.2f}x "
        f"(bounded by the {report['usable_cores']} usable cores); compute {one['compute_s']:.2f} and "
        f"{many['compute_s']:.2f} CPU-s/gen"
    )


def _part4(args: argparse.Namespace, genomes: list[Any], task: Any, report: dict[str, Any]) -> None:
    serial = _serial_seconds(genomes, task)
    compute, o = report["ray"]["compute_s"], report["per_batch"]["per_batch_ms"] / 1000
    projection: dict[int, dict[str, float]] = {}
    for n in [1] + [int(x) for x in args.project.split(",") if x.strip()]:
        projection[n] = {"s_per_gen": _projected_s(serial, compute, o, n, args.batches_per_worker)}
        projection[n]["speedup"] = projection[1]["s_per_gen"] / projection[n]["s_per_gen"]
    report["serial"], report["projection"] = serial, projection
    print(
        f"4. projection (one run): mazes+A* M = {serial['trials_s'] * 1000:.0f} ms/gen (overlapped), "
        f"R = {(serial['serial_s'] - serial['trials_s']) * 1000:.0f} ms/gen (encode "
        f"{serial['encode_s'] * 1000:.0f}, decode {serial['decode_s'] * 1000:.0f}, tell "
        f"{serial['tell_s'] * 1000:.0f}), compute C = {compute:.2f} CPU-s/gen, o = {o * 1000:.2f} "
        f"ms/batch; 1 core {projection[1]['s_per_gen']:.2f} s/gen"
    )
    for n, p in list(projection.items())[1:]:
        print(f"   {n:3d} cores: {p['s_per_gen']:.3f} s/gen, speed-up {p['speedup']:.1f}x over 1 core")


def _part5(args: argparse.Namespace, early: list[Any], task: Any, report: dict[str, Any]) -> None:
    from neatnav.bench.evolve import grown_population

    grown = grown_population(len(early), args.seed, 10.0)[0]
    run_cost = _run_cpu_seconds(task, early, grown, args.campaign_generations)
    hours = {
        n: math.ceil(args.campaign_runs / n) * run_cost["run_cpu_h"]
        for n in (int(x) for x in args.campaign_cores.split(",") if x.strip())
    }
    report["campaign"] = dict(run_cost, wall_h=hours)
    print(
        f"5. campaign: one run at 1 thread = {args.campaign_generations} x "
        f"{statistics.mean([run_cost['early_cpu_s'], run_cost['grown_cpu_s']]):.2f} CPU-s/gen (early "
        f"{run_cost['early_cpu_s']:.2f}, grown {run_cost['grown_cpu_s']:.2f}) + "
        f"{args.campaign_generations // 25} tests x {run_cost['test_eval_cpu_s']:.1f} CPU-s = "
        f"{run_cost['run_cpu_h']:.2f} CPU-h"
    )
    for n, h in hours.items():
        print(f"   {args.campaign_runs} runs on {n:3d} CPUs: {h:.1f} h")


def run(args: argparse.Namespace) -> int:
    """Run the parts asked for and print them (and --json)."""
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
    if parts & {1, 4}:
        _part1(args, genomes, task, report)
    if parts & {2, 4}:
        report["per_batch"] = per_batch = _batch_overhead(task, args.workers)
        print(
            f"2. ray per batch: round trip {per_batch['round_trip_ms']:.2f} ms, "
            f"driver time {per_batch['per_batch_ms']:.2f} ms (no-op batches, all in flight)"
        )
    if 3 in parts:
        _part3(args, genomes, task, report)
    if 4 in parts:
        _part4(args, genomes, task, report)
    if 5 in parts:
        _part5(args, early, task, report)
    report["load_average_end"] = os.getloadavg()[0]
    print(
        f"load average (1 min) at the start {report['load_average_start']:.1f}, at the end "
        f"{report['load_average_end']:.1f} (above {usable}: other work shared the cores)"
    )
    if args.json:
        args.json.write_text(json.dumps(report, indent=2, default=float) + "\n", encoding="utf-8")
    return 0
