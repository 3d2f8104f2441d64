"""d_wall (ibug-facts §3): perpendicular distance to the wall line fitted through the wedge returns."""

from __future__ import annotations

import numpy as np
import pytest
from ibug_controller.robust_fit import NO_RETURN, NOMINAL_WEDGE_ANGLES, wall_distance


def oblique_wall(distance: float, wall_angle: float) -> np.ndarray:
    """Ranges to the line at perpendicular `distance` whose normal is rotated by `wall_angle`."""
    ranges = distance / np.cos(NOMINAL_WEDGE_ANGLES - wall_angle)
    ranges[ranges >= 2.0] = 0.0
    return ranges


@pytest.mark.parametrize("distance", [0.3, 0.45, 0.9])
def test_square_wall_gives_its_distance(distance: float) -> None:
    got = wall_distance(oblique_wall(distance, 0.0), NOMINAL_WEDGE_ANGLES)
    assert got == pytest.approx(distance, rel=0.01)


def test_oblique_wall_is_close_to_the_perpendicular_distance() -> None:
    # the original's fit (range against lateral offset) is only approximate for oblique walls
    got = wall_distance(oblique_wall(0.5, 0.3), NOMINAL_WEDGE_ANGLES)
    assert 0.45 < got < 0.6


def test_outlier_beams_do_not_move_the_estimate() -> None:
    ranges = oblique_wall(0.45, 0.0)
    clean = wall_distance(ranges, NOMINAL_WEDGE_ANGLES)
    ranges[[2, 9, 15]] = [1.9, 1.7, 1.8]  # three beams through a door see a far wall
    with_outliers = wall_distance(ranges, NOMINAL_WEDGE_ANGLES)
    # the slope ignores the outliers (alpha ≈ 0), but they still count in the final mean, as in the original
    assert with_outliers == pytest.approx(np.mean(ranges * np.cos(NOMINAL_WEDGE_ANGLES)), abs=0.01)
    assert abs(with_outliers - clean) < 0.25


def test_five_or_fewer_returns_mean_no_wall() -> None:
    ranges = np.zeros(20)
    ranges[:5] = 0.5
    assert wall_distance(ranges, NOMINAL_WEDGE_ANGLES) == NO_RETURN
    ranges[5] = 0.5
    expected = 0.5 * np.mean(np.cos(NOMINAL_WEDGE_ANGLES[:6]))  # equal ranges: a flat Y(X), alpha = 0
    assert wall_distance(ranges, NOMINAL_WEDGE_ANGLES) == pytest.approx(expected)


def test_returns_at_or_beyond_two_metres_are_ignored() -> None:
    ranges = np.full(20, 2.0)
    assert wall_distance(ranges, NOMINAL_WEDGE_ANGLES) == NO_RETURN
