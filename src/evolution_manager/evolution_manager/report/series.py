"""The numbers behind the figures and tables: per-generation bands over runs, test success per run.

`band` aligns the runs of a method generation by generation (runs of unequal length: each generation
uses the runs that reached it) and gives the median and the interquartile range over runs.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np

from evolution_manager.report.discovery import RunData, test_key


@dataclass(frozen=True)
class Band:
    """Median and quartiles over runs, per generation (1-based `generation`)."""

    generation: np.ndarray  # int [G]
    median: np.ndarray  # float [G]
    q25: np.ndarray
    q75: np.ndarray
    n_runs: np.ndarray  # int [G], runs that reached the generation

    def rows(self, method: str) -> list[list[Any]]:
        """CSV rows: generation, method, runs, median, q25, q75."""
        return [
            [int(g), method, int(n), float(m), float(lo), float(hi)]
            for g, m, lo, hi, n in zip(
                self.generation, self.median, self.q25, self.q75, self.n_runs, strict=True
            )
        ]


def by_method(runs: list[RunData]) -> dict[str, list[RunData]]:
    """Runs grouped by method (sorted by method name)."""
    groups: dict[str, list[RunData]] = defaultdict(list)
    for run in runs:
        groups[run.config.method].append(run)
    return dict(sorted(groups.items()))


def band(runs: list[RunData], column: str, *, cumulative_max: bool = False) -> Band:
    """The band of `column` over `runs` (cumulative_max: the maximum so far within each run)."""
    series = []
    for run in runs:
        values = run.column(column)
        series.append(np.maximum.accumulate(values) if cumulative_max and values.size else values)
    length = max((s.size for s in series), default=0)
    padded = np.full((len(series), length), np.nan)
    for i, s in enumerate(series):
        padded[i, : s.size] = s
    counts = np.sum(np.isfinite(padded), axis=0).astype(int)
    if length == 0:
        empty = np.zeros(0)
        return Band(empty.astype(int), empty, empty, empty, empty.astype(int))
    q25, median, q75 = np.nanpercentile(padded, [25, 50, 75], axis=0)
    return Band(np.arange(1, length + 1), median, q25, q75, counts)


def test_success(runs: list[RunData]) -> dict[int, dict[str, float]]:
    """{test generation: {run name: best success rate (0..1) among the genomes tested then}}."""
    out: dict[int, dict[str, float]] = defaultdict(dict)
    for run in runs:
        per_gen: dict[int, list[dict[str, str]]] = defaultdict(list)
        for test in run.tests:
            per_gen[int(float(test["generation"]))].append(test)
        for generation, tests in per_gen.items():
            out[generation][run.name] = float(max(tests, key=test_key)["success_rate"])
    return dict(sorted(out.items()))


def quartiles(values: list[float] | np.ndarray) -> tuple[float, float, float]:
    """(25 %, median, 75 %) of the values (NaN when empty)."""
    array = np.asarray(values, dtype=np.float64)
    if array.size == 0:
        return float("nan"), float("nan"), float("nan")
    q25, median, q75 = np.percentile(array, [25, 50, 75])
    return float(q25), float(median), float(q75)
