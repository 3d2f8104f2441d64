"""`neatnav bench ray` (issue 18 item 5): each part returns a typed result, printed on its own; the --json
report is assembled from the results in part order. The measurements are replaced by fixed numbers here
(the real ones need Ray and minutes), so the printed lines and the arithmetic between parts are exact."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from neatnav.bench import ray as bench_ray
from neatnav.bench.ray import (
    BackendComparison,
    BatchCost,
    Projection,
    QuietGenerations,
    RayCosts,
    RunCost,
    SerialCost,
    Timing,
)


class _Evaluator:
    def __init__(self, k: int) -> None:
        self.overhead_s = 0.01 * k
        self.batch_cpu_seconds = [0.5 * k, 0.25]
        self.batch_seconds = [1.0] * 4


def _fake_generations(
    backend: str, workers: int, genomes: list[Any], task: Any, repeats: int, threads: int, batches: int
) -> Iterator[tuple[float, float, Any]]:
    for k in range(repeats):  # generation k: 1 + k + workers s; the second one shares the machine
        yield 1.0 + k + workers, 5.0 if k == 1 else 0.0, _Evaluator(k + 1)


def _args(tmp_path: Path, parts: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    bench_ray.add_arguments(parser)
    argv = ["--population", "3", "--trials", "2", "--repeats", "2", "--rounds", "1", "--parts", parts]
    return parser.parse_args([*argv, "--campaign-generations", "50", "--json", str(tmp_path / "r.json")])


@pytest.fixture
def fake_measurements(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench_ray, "_generations", _fake_generations)
    monkeypatch.setattr(bench_ray, "_batch_overhead", lambda task, cpus: BatchCost(1.5, 0.5))
    monkeypatch.setattr(bench_ray, "_serial_seconds", lambda g, t: SerialCost(0.05, 0.01, 0.002, 0.03))
    monkeypatch.setattr(bench_ray, "_run_cpu_seconds", lambda t, e, g, n: RunCost(2.0, 4.0, 40.0, 1.5))


def test_the_parts_print_in_order_and_the_report_follows_them(
    tmp_path: Path, fake_measurements: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert bench_ray.run(_args(tmp_path, "1,2,3,4,5")) == 0
    lines = capsys.readouterr().out.splitlines()
    numbered = [line.split(" ", 1)[0] for line in lines if line[:1].isdigit()]
    assert numbered == ["1.", "2.", "3.", "4.", "5."]
    assert "1. processes (2 workers): 3.50 s/gen [3.0, 4.0]" in lines
    assert "   ray (2 CPUs, 4 batches): 3.50 s/gen [3.0, 4.0]" in lines
    assert "2. ray per batch: round trip 1.50 ms, driver time 0.50 ms (no-op batches, all in flight)" in lines
    assert "   40 runs on   2 CPUs: 30.0 h" in lines  # ceil(40 / 2) x 1.5 CPU-h
    report = json.loads((tmp_path / "r.json").read_text())
    assert list(report)[4:-1] == [
        "processes", "ray", "ray_over_processes", "quiet_ray_over_processes", "per_batch", "scale_out",
        "serial", "projection", "campaign",
    ]  # fmt: skip
    assert report["ray"]["compute_s"] == pytest.approx(1.0)  # median of (0.5 + 0.25, 1.0 + 0.25)
    assert report["processes"]["quiet_generations"] == 1 and report["ray_over_processes"] == 1.0
    assert report["serial"]["serial_s"] == pytest.approx(0.092)
    # T(N) = max(M, C/N) + R + b·N·o, C from part 1 and o from part 2
    assert report["projection"]["8"]["s_per_gen"] == pytest.approx(
        1.0 / 8 + 0.042 + bench_ray.BATCHES_PER_WORKER * 8 * 0.0005
    )


def test_part_4_alone_runs_and_shows_parts_1_and_2(
    tmp_path: Path, fake_measurements: None, capsys: pytest.CaptureFixture[str]
) -> None:
    bench_ray.run(_args(tmp_path, "4"))
    numbered = [line.split(" ", 1)[0] for line in capsys.readouterr().out.splitlines() if line[:1].isdigit()]
    assert numbered == ["1.", "2.", "4."]


def test_typed_results() -> None:
    ray = RayCosts(overhead_ms=70.0, compute_s=3.0, batches=4)
    noisy = Timing(2.0, [2.0], [9.0], ray=ray, quiet=QuietGenerations(None, 0))
    quiet = Timing(1.0, [1.0], [0.0], quiet=QuietGenerations(1.0, 1))
    both = BackendComparison(workers=2, processes=quiet, ray=noisy)
    assert both.ratio == 2.0 and both.quiet_ratio is None
    assert "   no quiet generation of both (other processes <= 5% of the cores)" in both.lines()
    assert noisy.report() == {
        "s_per_gen": 2.0, "seconds": [2.0], "other_cpu_s": [9.0], "overhead_ms": 70.0, "compute_s": 3.0,
        "batches": 4, "quiet_s_per_gen": None, "quiet_generations": 0,
    }  # fmt: skip
    with pytest.raises(ValueError, match="no ray costs"):
        _ = quiet.costs
    projection = Projection(SerialCost(0.1, 0.0, 0.0, 0.0), 8.0, 0.001, {1: 8.1, 4: 2.1})
    assert projection.speedup[4] == pytest.approx(8.1 / 2.1)
    merged = bench_ray._merged([Timing(3.0, [3.0], [0.0]), Timing(1.0, [1.0, 2.0], [0.0, 9.0])], cores=2)
    assert merged.seconds == [3.0, 1.0, 2.0] and merged.s_per_gen == 2.0
    assert merged.quiet == QuietGenerations(2.0, 2) and merged.ray is None
