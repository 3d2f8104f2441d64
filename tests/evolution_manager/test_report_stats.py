"""The report's statistics (scipy.stats calls) against values computed by hand (the arithmetic is in each
test's comments)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from evolution_manager.report import stats
from evolution_manager.report.stats import fisher_exact, mann_whitney_u, wilson_interval


def test_fisher_exact_two_by_two_tables() -> None:
    # [[3, 1], [1, 3]]: margins 4, 4 / 4, 4, n = 8, C(8, 4) = 70. P(a) ∝ C(4, a) C(4, 4 - a) =
    # 1, 16, 36, 16, 1 for a = 0..4; observed a = 3 (16); tables no more likely: a = 0, 1, 3, 4 -> 34 / 70.
    assert fisher_exact([[3, 1], [1, 3]]) == pytest.approx(34 / 70, abs=1e-15)
    # [[1, 9], [11, 3]]: rows 10, 14, first column 12, C(24, 12) = 2704156. P(a) ∝ C(10, a) C(14, 12 - a):
    # a = 0: 91, 1: 3640, 2: 45045, ..., 8: 45045, 9: 3640, 10: 91; observed a = 1 (3640);
    # p = (91 + 3640 + 3640 + 91) / 2704156.
    assert fisher_exact([[1, 9], [11, 3]]) == pytest.approx(7462 / 2704156, abs=1e-15)
    # identical proportions: every table is at most as likely as the most likely one -> p = 1
    assert fisher_exact([[2, 2], [2, 2]]) == 1.0
    assert fisher_exact([[0, 4], [0, 4]]) == 1.0  # an empty column: only one table is possible
    # [[0, 4], [4, 0]]: margins 4, 4 / 4, 4: the two extreme tables, 1 + 1 out of 70
    assert fisher_exact([[0, 4], [4, 0]]) == pytest.approx(2 / 70, abs=1e-15)
    with pytest.raises(ValueError, match="counts"):
        fisher_exact([[-1, 2], [3, 4]])


def test_mann_whitney_u_exact_without_and_with_ties() -> None:
    # x = 1, 2, 3 against y = 4, 5, 6: no pair has x > y, U = 0. Under the null all C(6, 3) = 20 splits are
    # equally likely; U = 0 and U = 9 (the mirror) are the only ones as extreme -> p = 2 / 20.
    result = mann_whitney_u([1, 2, 3], [4, 5, 6])
    assert (result.u, result.method) == (0.0, "exact")
    assert result.p_value == pytest.approx(0.1, abs=1e-15)
    assert mann_whitney_u([4, 5, 6], [1, 2, 3]).u == 9.0
    # Ties: x = 1, 2, 2 against y = 2, 3. Pooled 1, 2, 2, 2, 3 have mid-ranks 1, 3, 3, 3, 5; the rank sum of x
    # is 7, U = 7 - 3·4/2 = 1. The 10 splits give rank sums 7 (3 ways: 1 + two 3s), 9 (3 ways: 1, 3, 5),
    # 9 (1 way: three 3s), 11 (3 ways: two 3s + 5). Centre 3·6/2 = 9; as far as |7 - 9|: sums 7 and 11,
    # 6 of 10 -> p = 0.6.
    tied = mann_whitney_u([1, 2, 2], [2, 3])
    assert tied.u == 1.0
    assert tied.p_value == pytest.approx(0.6, abs=1e-15)
    # all values equal: no evidence at all
    assert mann_whitney_u([0.5, 0.5], [0.5, 0.5, 0.5]).p_value == 1.0


def test_mann_whitney_u_normal_approximation(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(stats, "EXACT_MAX_N", 0)  # force the approximation on a case done by hand
    # x = 1, 2, 3 against y = 4, 5, 6: U = 0, mean n1 n2 / 2 = 4.5, sd = sqrt(n1 n2 (n + 1) / 12) =
    # sqrt(5.25) = 2.29129; with the continuity correction z = (4.5 - 0.5) / 2.29129 = 1.74574,
    # p = erfc(z / sqrt 2) = 0.080856.
    result = mann_whitney_u([1, 2, 3], [4, 5, 6])
    assert result.method == "normal"
    assert result.p_value == pytest.approx(math.erfc(4 / math.sqrt(5.25) / math.sqrt(2)), rel=1e-12)
    assert result.p_value == pytest.approx(0.080856, abs=1e-6)
    with pytest.raises(ValueError, match="both samples"):
        mann_whitney_u([], [1.0])


def test_wilson_interval() -> None:
    # 5 of 10, z = 1.959964: centre (0.5 + z²/20) / (1 + z²/10) = 0.5; half width
    # z sqrt(0.025 + z²/400) / (1 + z²/10) = 1.959964 · 0.186024 / 1.384146 = 0.263407.
    low, high = wilson_interval(5, 10)
    assert low == pytest.approx(0.5 - 0.263407, abs=1e-6) and high == pytest.approx(0.5 + 0.263407, abs=1e-6)
    # 0 of 4: lower bound 0, upper z² / (n + z²) = 3.841459 / 7.841459 = 0.489891
    low, high = wilson_interval(0, 4)
    assert low == 0.0 and high == pytest.approx(3.841459 / 7.841459, abs=1e-6)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="0 <= k <= n"):
        wilson_interval(5, 4)


def test_tied_samples_match_scipys_exact_permutation_test() -> None:
    # Ties, where scipy's exact U test does not apply: the counted permutation distribution equals
    # scipy.stats.permutation_test enumerating every split, with the statistic |U - n1 n2 / 2|.
    from scipy.stats import mannwhitneyu, permutation_test

    rng = np.random.default_rng(7)
    for _ in range(12):
        n1, n2 = (int(v) for v in rng.integers(2, 6, size=2))
        x, y = rng.integers(0, 3, n1).astype(float), rng.integers(0, 3, n2).astype(float)
        if len(np.unique(np.concatenate([x, y]))) in (1, n1 + n2):
            continue  # no ties, or no evidence at all: other paths

        def distance(a: np.ndarray, b: np.ndarray, axis: int) -> np.ndarray:
            u = mannwhitneyu(a, b, axis=axis, method="asymptotic").statistic
            return np.abs(u - a.shape[axis] * b.shape[axis] / 2)

        reference = permutation_test(
            (x, y), distance, permutation_type="independent", alternative="greater", n_resamples=np.inf
        )
        result = mann_whitney_u(x, y)
        assert result.method == "exact" and result.p_value == pytest.approx(reference.pvalue, abs=1e-12)


def test_the_calls_agree_with_the_exact_formulas() -> None:
    # The hand-computed definitions of the module docstring, on a grid: scipy's Fisher p and Wilson bounds.
    for a, b, c, d in [(0, 3, 3, 0), (2, 1, 0, 3), (5, 0, 1, 4), (3, 3, 3, 3), (0, 20, 3, 17)]:
        row1, row2, col1 = a + b, c + d, a + c
        weights = [
            math.comb(row1, x) * math.comb(row2, col1 - x)
            for x in range(max(0, col1 - row2), min(row1, col1) + 1)
        ]
        observed = math.comb(row1, a) * math.comb(row2, c)
        exact = sum(w for w in weights if w <= observed) / sum(weights)
        assert fisher_exact([[a, b], [c, d]]) == pytest.approx(exact, abs=1e-14)
    z = stats.Z_95
    for k, n in [(1, 3), (2, 3), (7, 20), (19, 20)]:
        p, denominator = k / n, 1 + z * z / n
        centre = (p + z * z / (2 * n)) / denominator
        half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
        assert wilson_interval(k, n) == pytest.approx((centre - half, centre + half), abs=1e-14)
