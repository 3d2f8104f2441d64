"""Fuzzing the manager node's services against a live node (issue 24), a few hundred hostile requests
per service type, fixed seed: every request answered and refused, no file quoted, the node alive, its
run gone with it. The 10,000-request campaign is `benchmarks/fuzz_loaders.py --only services`."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros"))

from rosutil import domain_id, ros_env  # noqa: E402
from service_fuzz import run_service_fuzz  # noqa: E402

REQUESTS_PER_SERVICE = 200


@pytest.mark.ros
def test_services_survive_hostile_requests(tmp_path: Path) -> None:
    domain = domain_id()
    results = run_service_fuzz(tmp_path, domain, ros_env(domain), REQUESTS_PER_SERVICE, rng_seed=24)
    for kind in ("evaluate", "start_run"):
        counts = results[kind]["counts"]
        assert sum(counts.values()) == REQUESTS_PER_SERVICE
        assert counts.get("refused", 0) > 0
    assert results["start_run"]["counts"].get("already going", 0) > 0  # valid requests do reach the end
