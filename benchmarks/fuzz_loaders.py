"""Fuzz campaign of the file loaders (issue 15): 10,000 inputs per loader by default, a table of outcomes.

Same loaders, seeds, strategies and contract as tests/fuzz/test_fuzz_loaders.py (tests/fuzz/loader_fuzz.py),
but many more inputs, a random (printed) seed, and every violation recorded instead of the first one
raised. Exit status 1 when any input broke the contract.

    .venv/bin/python benchmarks/fuzz_loaders.py [--examples 10000] [--seed S] [--only maze_png,...]

`services` (issue 24, tests/fuzz/service_fuzz.py) fuzzes the manager node's Evaluate and StartRun services
against a live node on a domain of its own: `--requests` hostile requests per service type (10,000), each
answered within 20 s and refused, no file quoted, the node alive, its run gone with it when it is killed.
Select it alone with `--only services`.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests" / "fuzz"))

from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from loader_fuzz import (  # noqa: E402
    ContractViolation,
    LoaderCase,
    baseline_rss,
    cases,
    check,
    strategy,
    warm_up,
)


def run_case(case: LoaderCase, shared: Path, examples: int, rng_seed: int) -> dict[str, object]:
    with tempfile.TemporaryDirectory(prefix=f"fuzz_{case.name}_") as scratch:
        scratch_dir = Path(scratch)
        seeds = case.seeds(shared, scratch_dir)
        target = scratch_dir / f"input{case.suffix}"
        warm_up(case, target, seeds)  # the real files must keep the contract too
        rss = baseline_rss()
        counts = {"ok": 0, "refused": 0, "violation": 0}
        violations: list[str] = []
        slowest = 0.0

        @seed(rng_seed)
        @settings(
            max_examples=examples, database=None, deadline=None, suppress_health_check=list(HealthCheck)
        )
        @given(data=strategy(case, seeds))
        def fuzz(data: bytes) -> None:
            nonlocal slowest
            began = time.perf_counter()
            try:
                counts[check(case, target, data, rss)] += 1
            except ContractViolation as exc:
                counts["violation"] += 1
                if len(violations) < 5:
                    violations.append(f"{exc} (input {data[:80]!r}...)")
            slowest = max(slowest, time.perf_counter() - began)

        began = time.perf_counter()
        fuzz()
        wall = time.perf_counter() - began
    return {
        "counts": counts,
        "violations": violations,
        "slowest_s": slowest,
        "wall_s": wall,
        "peak_rss_mib": baseline_rss() >> 20,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", type=int, default=10000, help="inputs per loader (10000)")
    parser.add_argument("--seed", type=int, default=None, help="hypothesis seed (random, printed)")
    parser.add_argument("--only", default="", help="comma-separated loader names (and/or services)")
    parser.add_argument("--requests", type=int, default=10000, help="service requests per type (10000)")
    parser.add_argument(
        "--shared", type=Path, default=Path(os.environ.get("NEATNAV_SHARED", REPO.parent / "shared"))
    )
    args = parser.parse_args(argv)
    rng_seed = args.seed if args.seed is not None else random.SystemRandom().randrange(2**32)
    chosen = [c for c in cases() if not args.only or c.name in args.only.split(",")]
    print(f"fuzz_loaders: {args.examples} inputs per loader, seed {rng_seed}, shared {args.shared}")
    header = ("loader", "inputs", "ok", "refused", "violations", "slowest s", "wall s")
    widths = (8, 8, 9, 12, 11, 8)
    print(f"{header[0]:<16}" + "".join(f"{h:>{w}}" for h, w in zip(header[1:], widths, strict=True)))
    failed = False
    for case in chosen:
        result = run_case(case, args.shared, args.examples, rng_seed)
        counts = result["counts"]
        total = sum(counts.values())
        print(
            f"{case.name:<16}{total:>8}{counts['ok']:>8}{counts['refused']:>9}{counts['violation']:>12}"
            f"{result['slowest_s']:>11.3f}{result['wall_s']:>8.0f}",
            flush=True,
        )
        for line in result["violations"]:
            print(f"    {line}")
        failed |= counts["violation"] > 0
    if not args.only or "services" in args.only.split(","):
        failed |= not run_services(args.requests, rng_seed)
    print(f"peak resident memory {baseline_rss() >> 20} MiB")
    return 1 if failed else 0


def run_services(requests: int, rng_seed: int) -> bool:
    """The live-node campaign of the manager's services; True when nothing broke the contract."""
    sys.path.insert(0, str(REPO / "tests" / "ros"))
    from footbot_sim.ros_config import apply_loopback_profile
    from rosutil import domain_id, ros_env
    from service_fuzz import Violation, run_service_fuzz

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    apply_loopback_profile(os.environ)  # this process's probe node on 127.0.0.1 too
    domain = domain_id()
    print(f"services: {requests} hostile requests per service type, domain {domain}", flush=True)
    with tempfile.TemporaryDirectory(prefix="fuzz_services_") as scratch:
        try:
            results = run_service_fuzz(Path(scratch), domain, ros_env(domain), requests, rng_seed)
        except Violation as exc:
            print(f"    violation: {exc}")
            return False
    for kind, result in results.items():
        counts = ", ".join(f"{k} {v}" for k, v in sorted(result["counts"].items()))
        print(
            f"{kind:<16}{requests:>8}  {counts}; slowest {result['slowest_s']:.3f} s, "
            f"{result['wall_s']:.0f} s"
        )
    return True


if __name__ == "__main__":
    sys.exit(main())
