"""The bounded inverses: exact above the threshold, C1 at it, bounded by 1.089 / t below."""

from __future__ import annotations

import numpy as np
import pytest

from srsik.method.linalg import filtered_pinv, filtered_reciprocal

THRESHOLDS = [1e-3, 0.01, 0.3]


@pytest.mark.parametrize("t", THRESHOLDS)
def test_exact_above_the_threshold(t):
    for x in (t, 2 * t, 10.0, -t, -3 * t):
        value, acted = filtered_reciprocal(x, t)
        assert value == 1.0 / x and not acted


@pytest.mark.parametrize("t", THRESHOLDS)
def test_continuous_and_c1_at_the_threshold(t):
    h = 1e-7 * t
    below, acted = filtered_reciprocal(t - h, t)
    assert acted
    assert below == pytest.approx(1.0 / (t - h), rel=1e-9)
    slope_below = (filtered_reciprocal(t - h, t)[0] - filtered_reciprocal(t - 2 * h, t)[0]) / h
    assert slope_below == pytest.approx(-1.0 / t**2, rel=1e-5)


@pytest.mark.parametrize("t", THRESHOLDS)
def test_bounded_and_vanishing_below_the_threshold(t):
    xs = np.linspace(0.0, t, 100001)[:-1]
    values = np.array([filtered_reciprocal(float(x), t)[0] for x in xs])
    assert values[0] == 0.0
    # The maximum of x (2 t^2 - x^2) / t^4 is (4/3) sqrt(2/3) / t at x = t sqrt(2/3).
    assert values.max() == pytest.approx(4 / 3 * np.sqrt(2 / 3) / t, rel=1e-6)
    assert filtered_reciprocal(-t / 2, t)[0] == -filtered_reciprocal(t / 2, t)[0]


def test_filtered_pinv_equals_numpy_when_well_conditioned():
    rng = np.random.default_rng(0)
    for shape in ((2, 4), (3, 4), (6, 7)):
        matrix = rng.normal(size=shape)
        result = filtered_pinv(matrix, 1e-6)
        assert not result.active
        assert np.allclose(result.pinv, np.linalg.pinv(matrix), atol=1e-12)
        sigma = np.linalg.svd(matrix, compute_uv=False)
        assert result.sigma_min == pytest.approx(sigma[-1])
        # The last right-singular vector spans the kernel of a wide matrix.
        assert np.allclose(matrix @ result.right_singular_vectors[-1], 0.0, atol=1e-12)


def test_filtered_pinv_bounds_a_rank_deficient_matrix():
    matrix = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1e-9, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0]])
    result = filtered_pinv(matrix, 0.01)
    assert result.active and result.sigma_min == pytest.approx(1e-9)
    assert np.abs(result.pinv).max() < 1.1 / 0.01
    assert result.pinv[1, 1] == pytest.approx(2e-9 / 0.01**2, rel=1e-6)
    assert np.allclose(result.pinv[[0, 2], :][:, [0, 2]], np.diag([1.0, 0.5]))
