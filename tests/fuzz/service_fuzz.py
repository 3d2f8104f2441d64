"""Fuzzing the manager node's services (issue 24) against a live node: hostile Evaluate and StartRun
requests, each of which must be answered (no hang), refused (no evaluation, no run started beyond the
one the fuzzer holds), without quoting a byte of any file, while the node stays alive.

Shared by tests/fuzz/test_fuzz_services.py (a few hundred requests, fixed seed) and the campaign
`benchmarks/fuzz_loaders.py --only services` (10,000 per service type).

Requests are drawn by a seeded `random.Random`: genome entries are paths to a planted secret, system
files, `..` walks, links out of the genome root, garbage text and JSON, huge strings; numbers are the
extremes of each field's type (inf, nan, 1e300, negative, 2^63 - 1); run directories and evolve
arguments are absolute paths, `..`, option abbreviations, --out / --resume / --config FILE / --ray-address.
A genuine run is started first and SIGSTOPped (so a StartRun request that passes the checks is answered
"a run is already going" instead of spawning a process), and it must die with the node at the end.
"""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

SECRET = "NEATNAV-FUZZ-SECRET-7f3a"
CALL_TIMEOUT_S = 20.0

_FLOATS = [
    0.0,
    -0.0,
    1e-300,
    1.0,
    10.0,
    299.9,
    3600.0,
    3600.0001,
    1e6,
    1e300,
    -1.0,
    math.inf,
    -math.inf,
    math.nan,
]
_INTS = [0, 1, 2, 3, 10, 1000, 1001, 2**31 - 1, 2**32 - 1, 2**32, 2**62, 2**63 - 1]
_SIGNED = [*_INTS, -1, -5, -(2**63)]
_OPTIONS = [
    "--out",
    "--ou",
    "--resume",
    "--config",
    "--test-envs",
    "--ray-address",
    "--backend",
    "--seed",
    "--generations",
    "--time-limit-s",
    "--quiet",
    "--experiment",
    "-h",
    "--",
    "--out=/tmp/x",
]
_VALUES = [
    "/tmp/fuzz",
    "../../etc",
    "none",
    "ray",
    "ros",
    "1",
    "1e300",
    "inf",
    "-5",
    "bearing",
    "",
    "x" * 300,
]


@dataclass
class Scratch:
    """The fuzz's files: a genome root with a bad genome, a planted secret outside it, a runs root."""

    genome_root: Path
    runs_root: Path
    secret: Path
    entries: list[str] = field(default_factory=list)


def make_scratch(directory: Path) -> Scratch:
    genome_root, runs_root = directory / "genomes", directory / "runs"
    genome_root.mkdir(parents=True)
    runs_root.mkdir()
    secret = directory / "secret.txt"
    secret.write_text(f"{SECRET} line one\n{SECRET} line two\n")
    (genome_root / "bad_genome").write_text(f"genomestart {SECRET}\n")
    (genome_root / "bad.json").write_text('{"format": "neatnav-genome", "' + SECRET + '": 1}')
    (genome_root / "link_out").symlink_to(secret)
    entries = [
        str(secret),
        "/etc/passwd",
        "/etc/shadow",
        "/proc/self/environ",
        "../secret.txt",
        "../../../../etc/passwd",
        "link_out",
        "bad_genome",
        "bad.json",
        str(genome_root / "bad_genome"),
        "",
        "genomestart 1\nnode 1 0 1 1\ngenomeend 2\n",
        '{"format": "neatnav-genome", "version": 1}',
        "{" * 5000,
        "[" * 5000,
        "genomestart " + "9" * 5000,
        "x" * 100_000,
        "\u00e9\u2603\U0001f600",
    ]
    return Scratch(genome_root, runs_root, secret, entries)


def evaluate_request(rng: random.Random, scratch: Scratch) -> dict[str, Any]:
    """Fields of one hostile Evaluate request (never a valid genome: nothing is evaluated)."""
    n = rng.choice([0, 1, 1, 2, 3, 50])
    genomes = [rng.choice(scratch.entries) for _ in range(n)]
    if genomes and rng.random() < 0.2:
        genomes[0] = genomes[0][: rng.randrange(len(genomes[0]) + 1)]  # a truncated entry
    return {
        "genomes": genomes,
        "experiment": rng.choice(["", "bearing", "no-bearing", "../x", "\u00e9", "b" * 500]),
        "seed": rng.choice(_SIGNED),
        "generation": rng.choice([g for g in _INTS if g < 2**32]),
        "trials": rng.choice([t for t in _INTS if t < 2**32]),
        "time_limit_s": rng.choice(_FLOATS),
    }


def start_run_request(rng: random.Random, scratch: Scratch) -> dict[str, Any]:
    """Fields of one hostile StartRun request."""
    run_dir = rng.choice(
        ["", "ok", "a/b", "/tmp/fuzz_run", "../up", "a/../../up", str(scratch.secret), "x" * 300, ".", "a\nb"]
    )
    args = []
    for _ in range(rng.randrange(5)):
        args.append(rng.choice(_OPTIONS))
        if rng.random() < 0.8:
            args.append(rng.choice(_VALUES))
    return {"run_dir": run_dir, "args": args}


class Violation(AssertionError):
    """The node broke the contract: no answer, an answer quoting a file, a request it should refuse."""


@dataclass
class LiveManager:
    """A manager_node process and a probe node with its three clients."""

    process: subprocess.Popen[bytes]
    node: Any
    evaluate: Any
    start_run: Any
    run_status: Any
    log: Path

    def call(self, client: Any, request: Any) -> Any:
        import rclpy

        # spin_once, not spin_until_future_complete: that one got slower with every call made (a task per
        # wake-up, and more wake-ups per call as calls accumulate), quadratic over 10,000 requests.
        future = client.call_async(request)
        deadline = time.monotonic() + CALL_TIMEOUT_S
        while not future.done() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.05)
        if not future.done():
            raise Violation(
                f"no answer within {CALL_TIMEOUT_S:g} s (node alive: {self.process.poll() is None})"
            )
        return future.result()


@contextmanager
def live_manager(scratch: Scratch, domain: int, env: dict[str, str], log: Path) -> Iterator[LiveManager]:
    """Start the node (genome_root, runs_root), wait for its services; SIGKILL it at the end."""
    import rclpy

    from neatnav_interfaces.srv import Evaluate, RunStatus, StartRun

    args = [sys.executable, "-m", "evolution_manager.nodes.manager_node", "--ros-args", "-p", "workers:=1"]
    args += ["-p", f"genome_root:={scratch.genome_root}", "-p", f"runs_root:={scratch.runs_root}"]
    args += ["--log-level", "error"]  # thousands of refusals are logged as warnings otherwise
    process = subprocess.Popen(args, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("service_fuzz")
    try:
        manager = LiveManager(
            process,
            node,
            node.create_client(Evaluate, "/evolution_manager/evaluate"),
            node.create_client(StartRun, "/evolution_manager/start_run"),
            node.create_client(RunStatus, "/evolution_manager/run_status"),
            log,
        )
        for client in (manager.evaluate, manager.start_run, manager.run_status):
            if not client.wait_for_service(timeout_sec=60.0):
                raise Violation(f"service {client.srv_name} never came up: {log.read_text(errors='replace')}")
        yield manager
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if process.poll() is None:
            process.kill()
        process.wait(timeout=30)


def hold_a_run(manager: LiveManager) -> int:
    """Start one genuine run and SIGSTOP it: later valid StartRun requests find a run going."""
    from rosutil import ENDLESS_RUN_ARGS

    from neatnav_interfaces.srv import StartRun

    answer = manager.call(manager.start_run, StartRun.Request(run_dir="held", args=ENDLESS_RUN_ARGS))
    if not answer.success:
        raise Violation(f"the genuine run was refused: {answer.message}")
    os.kill(int(answer.pid), signal.SIGSTOP)
    return int(answer.pid)


def _check_answer(kind: str, fields: dict[str, Any], answer: Any) -> str:
    text = str(answer.message)
    if SECRET in text or "root:x:" in text or "root:" in text and "/bin/" in text:
        raise Violation(f"{kind}: the answer quotes a file: {text[:200]!r} (request {fields!r:.200})")
    if answer.success:
        raise Violation(f"{kind}: a hostile request was accepted: {fields!r:.300}")
    if "\n" in text:
        raise Violation(f"{kind}: a multi-line message: {text[:200]!r}")
    return "already going" if "already going" in text else "refused"


def fuzz(manager: LiveManager, scratch: Scratch, kind: str, requests: int, rng_seed: int) -> dict[str, Any]:
    """`requests` hostile requests of `kind` ("evaluate" | "start_run"); counts and the slowest answer."""
    from neatnav_interfaces.srv import Evaluate, StartRun

    rng = random.Random(f"{rng_seed}:{kind}")
    counts: dict[str, int] = {}
    slowest = 0.0
    for index in range(requests):
        if kind == "evaluate":
            fields = evaluate_request(rng, scratch)
            request, client = Evaluate.Request(**fields), manager.evaluate
        else:
            fields = start_run_request(rng, scratch)
            request, client = StartRun.Request(**fields), manager.start_run
        began = time.perf_counter()
        answer = manager.call(client, request)
        slowest = max(slowest, time.perf_counter() - began)
        outcome = _check_answer(kind, fields, answer)
        counts[outcome] = counts.get(outcome, 0) + 1
        if manager.process.poll() is not None:
            raise Violation(f"the node died after {kind} request {index}: {fields!r:.300}")
    outside = [
        p for p in scratch.runs_root.parent.iterdir() if p.name not in ("genomes", "runs", "secret.txt")
    ]
    outside += [p for p in scratch.runs_root.iterdir() if p.name not in ("held",)]
    if [p for p in outside if p.name != "manager.log"]:
        raise Violation(f"{kind}: files appeared where no run may write: {outside}")
    return {"counts": counts, "slowest_s": slowest}


def run_service_fuzz(
    directory: Path, domain: int, env: dict[str, str], requests: int, rng_seed: int
) -> dict[str, Any]:
    """The whole campaign: both services, then the held run must die with the SIGKILLed node."""
    scratch = make_scratch(directory)
    results: dict[str, Any] = {}
    with live_manager(scratch, domain, env, directory / "manager.log") as manager:
        held = hold_a_run(manager)
        for kind in ("evaluate", "start_run"):
            began = time.perf_counter()
            results[kind] = fuzz(manager, scratch, kind, requests, rng_seed)
            results[kind]["wall_s"] = time.perf_counter() - began
        manager.process.kill()
        manager.process.wait(timeout=30)
    from rosutil import alive

    deadline = time.monotonic() + 10
    while alive(held) and time.monotonic() < deadline:
        time.sleep(0.1)
    if alive(held):
        os.kill(held, signal.SIGKILL)
        raise Violation("the held run outlived its SIGKILLed manager")
    return results
