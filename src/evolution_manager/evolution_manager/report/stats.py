"""Statistics of the report, from scipy.stats: Fisher's exact test, Mann–Whitney U, Wilson intervals.

- `fisher_exact(table)`: two-sided p of a 2×2 table [[a, b], [c, d]] under the hypergeometric null (fixed
  margins), `scipy.stats.fisher_exact`: the sum of the probabilities of every table no more likely than
  the observed one.
- `mann_whitney_u(x, y)`: U of `x` (the number of pairs with x > y, ties counting one half) and the
  two-sided p of the permutation null, P(|U − n1·n2/2| >= |u − n1·n2/2|) over every split of the pooled
  values into groups of n1 and n2. Up to `EXACT_MAX_N` pooled values p is exact: without ties
  `scipy.stats.mannwhitneyu(method="exact")`; with ties (mid-ranks), which scipy's exact method does not
  correct for and its `permutation_test` can only enumerate for tiny samples, the permutation
  distribution is counted here (a dynamic programme over doubled rank sums, exact integers below 2**53).
  Beyond that: `mannwhitneyu(method="asymptotic")`, the normal approximation with tie and continuity
  corrections.
- `wilson_interval(k, n)`: the Wilson score interval of a proportion (95 % by default),
  `scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`.
tests/evolution_manager/test_report_stats.py checks each call against values computed by hand.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as scipy_stats

EXACT_MAX_N = 80  # pooled sample size up to which the U test's null distribution is counted exactly
Z_95 = 1.959963984540054  # the 97.5 % quantile of the standard normal


def fisher_exact(table: Sequence[Sequence[int]]) -> float:
    """Two-sided p-value of Fisher's exact test on the 2×2 count table [[a, b], [c, d]]."""
    (a, b), (c, d) = ((int(v) for v in row) for row in table)
    if min(a, b, c, d) < 0:
        raise ValueError(f"fisher_exact: counts must be >= 0, got {[[a, b], [c, d]]}")
    return min(1.0, float(scipy_stats.fisher_exact([[a, b], [c, d]], alternative="two-sided").pvalue))


@dataclass(frozen=True)
class UTest:
    """Result of `mann_whitney_u`: U of the first sample, the two-sided p and how p was obtained."""

    u: float
    p_value: float
    method: str  # "exact" (permutation distribution counted) or "normal" (approximation)


def mann_whitney_u(x: Sequence[float], y: Sequence[float]) -> UTest:
    """Two-sided Mann–Whitney U test of `x` against `y` (see the module docstring)."""
    xs = np.asarray(x, dtype=np.float64).ravel()
    ys = np.asarray(y, dtype=np.float64).ravel()
    n1, n2 = xs.size, ys.size
    if n1 == 0 or n2 == 0:
        raise ValueError(f"mann_whitney_u: both samples need values (got {n1} and {n2})")
    if not (np.isfinite(xs).all() and np.isfinite(ys).all()):
        raise ValueError("mann_whitney_u: samples must be finite")
    pooled = np.concatenate([xs, ys])
    doubled = _doubled_midranks(pooled)  # 2 × mid-rank: integers even with ties
    rank_sum2 = int(doubled[:n1].sum())
    u = rank_sum2 / 2 - n1 * (n1 + 1) / 2
    if len(np.unique(pooled)) == 1:
        return UTest(u, 1.0, "exact")  # every split gives the same U
    if n1 + n2 <= EXACT_MAX_N and len(np.unique(pooled)) == n1 + n2:  # no ties: scipy's exact test
        p = scipy_stats.mannwhitneyu(xs, ys, alternative="two-sided", method="exact").pvalue
        return UTest(u, min(1.0, float(p)), "exact")
    if n1 + n2 <= EXACT_MAX_N:  # ties: the permutation distribution of the mid-rank sums, counted
        counts = _rank_sum_counts(doubled, n1)  # counts[s] = number of subsets with doubled rank sum s
        sums = np.nonzero(counts)[0]
        # |U − centre| = |S − n1 (n + 1) / 2| for the rank sum S; compared in doubled (integer) units.
        s_centre2 = n1 * (n1 + n2 + 1)
        extreme = np.abs(sums - s_centre2) >= abs(rank_sum2 - s_centre2)
        hits = float(counts[sums[extreme]].sum())
        return UTest(u, min(1.0, hits / math.comb(n1 + n2, n1)), "exact")
    p = scipy_stats.mannwhitneyu(
        xs, ys, alternative="two-sided", method="asymptotic", use_continuity=True
    ).pvalue
    return UTest(u, min(1.0, float(p)), "normal")


def _doubled_midranks(values: np.ndarray) -> np.ndarray:
    """2 × the mid-rank of each value (ranks from 1), as int64."""
    order = np.argsort(values, kind="stable")
    ranks2 = np.empty(values.size, dtype=np.int64)
    sorted_values = values[order]
    start = 0
    while start < values.size:
        stop = start
        while stop + 1 < values.size and sorted_values[stop + 1] == sorted_values[start]:
            stop += 1
        ranks2[order[start : stop + 1]] = (start + 1) + (stop + 1)  # 2 × mean of ranks start+1..stop+1
        start = stop + 1
    return ranks2


def _rank_sum_counts(doubled: np.ndarray, k: int) -> np.ndarray:
    """Number of k-subsets of `doubled` per subset sum (float64: exact below 2**53, then to 1e-16)."""
    total = int(doubled.sum())
    # table[j, s]: subsets of size j with sum s among the items seen so far.
    table = np.zeros((k + 1, total + 1), dtype=np.float64)
    table[0, 0] = 1.0
    for seen, value in enumerate(int(v) for v in doubled):
        for j in range(min(k, seen + 1), 0, -1):  # descending: each item is used at most once
            table[j, value:] += table[j - 1, : total + 1 - value]
    return table[k]


def wilson_interval(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval (lower, upper) of the proportion k/n; (0, 1) when n = 0."""
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"wilson_interval: need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    confidence = math.erf(z / math.sqrt(2))  # z = 1.959964 -> 0.95
    interval = scipy_stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    # exact bounds at the ends (the formula gives 0 and 1 there only up to rounding)
    low = 0.0 if k == 0 else max(0.0, float(interval.low))
    return low, (1.0 if k == n else min(1.0, float(interval.high)))
