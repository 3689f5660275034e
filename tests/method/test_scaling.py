"""b_z of eq. (17) and eps of eq. (18): continuity, smoothness, sign, the folded arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.method import scaling

ORDERS = [1, 2, 3, 4, 5]


def test_paper_threshold_for_n2():
    assert scaling.region_threshold(2) == pytest.approx(0.38268, abs=1e-5)


@pytest.mark.parametrize("n", ORDERS)
def test_threshold_is_where_sin_2n_q4_reaches_one(n):
    """Eq. (18), derivation section 7: sin(2^n q4) = 1 exactly where S4 = sin(pi / 2^(n+1))."""
    eps = scaling.region_threshold(n)
    assert math.sin(2**n * math.asin(eps)) == pytest.approx(1.0, abs=1e-12)


def test_printed_threshold_agrees_only_for_n_1_and_2():
    for n in ORDERS:
        same = math.isclose(scaling.region_threshold(n), scaling.region_threshold_as_printed(n))
        assert same == (n in (1, 2)), n


@pytest.mark.parametrize("n", ORDERS)
@pytest.mark.parametrize("centre", [0.0, math.pi, -math.pi])
def test_b_z_is_continuous_and_c1_at_the_region_edges(n, centre):
    """Near both S4 = 0 points (stretched and folded arm), b_z has no jump and no kink."""
    edge = math.pi / 2 ** (n + 1)
    h = 1e-7
    for side in (-1.0, 1.0):
        x = centre + side * edge
        inside, outside = x - side * h, x + side * h
        assert scaling.sc_factor(inside, n) == pytest.approx(
            scaling.sc_factor(outside, n), abs=1e-9
        )
        slope_in = (scaling.sc_factor(inside, n) - scaling.sc_factor(inside - side * h, n)) / h
        assert abs(slope_in) < 1e-5 * 2**n  # the slope of the sign part is zero


@pytest.mark.parametrize("n", ORDERS)
def test_b_z_sign_equals_sgn_s4_everywhere(n):
    for q4 in np.linspace(-2 * math.pi, 2 * math.pi, 4001):
        b = scaling.sc_factor(float(q4), n)
        s4 = math.sin(q4)
        assert abs(b) <= 1.0
        if abs(s4) > 1e-12:
            assert math.copysign(1.0, b) == math.copysign(1.0, s4), q4


@pytest.mark.parametrize("n", ORDERS)
def test_b_z_equals_paper_form_near_the_stretched_arm(n):
    for q4 in np.linspace(-1.0, 1.0, 201) * math.pi / 2 ** (n + 1):
        assert scaling.sc_factor(float(q4), n) == pytest.approx(math.sin(2**n * q4), abs=1e-15)


def test_paper_form_has_wrong_sign_near_the_folded_arm():
    """Eq. (17), derivation section 7: sin(2^n q4) disagrees with sgn(S4) just below q4 = pi."""
    q4 = math.pi - 0.05
    assert math.sin(4 * q4) < 0 < math.sin(q4)
    assert scaling.sc_factor(q4, 2) > 0


@pytest.mark.parametrize("n", ORDERS)
def test_b_z_over_s4_has_no_pole(n):
    assert scaling.sc_factor_over_s4(0.0, n) == pytest.approx(2.0**n)
    assert scaling.sc_factor_over_s4(math.pi, n) == pytest.approx(2.0**n)
    for q4 in np.linspace(-3.1, 3.1, 997):
        if abs(math.sin(q4)) < 1e-6:
            continue
        ratio = scaling.sc_factor(float(q4), n) / math.sin(q4)
        assert scaling.sc_factor_over_s4(float(q4), n) == pytest.approx(ratio, rel=1e-12)


def test_in_singular_region():
    eps = scaling.region_threshold(2)
    assert scaling.in_singular_region(0.0, 2)
    assert scaling.in_singular_region(math.asin(eps) - 1e-9, 2)
    assert not scaling.in_singular_region(math.asin(eps) + 1e-9, 2)
    assert scaling.in_singular_region(math.pi - 0.1, 2)


@pytest.mark.parametrize("n", [0, -1, 1.5, "2", True, 31])
def test_bad_order_is_refused(n):
    with pytest.raises(InvalidParameterError, match="n="):
        scaling.sc_factor(0.1, n)


@pytest.mark.parametrize("q4", [1e6 * math.pi, 1e6 * math.pi + 0.1, 1e12 + 0.3, 1e16, 1e20, -1e20])
@pytest.mark.parametrize("n", ORDERS)
def test_b_z_is_consistent_with_sin_q4_for_huge_angles(q4, n):
    """b_z / S4 times S4 is b_z, and sgn(b_z) = sgn(S4), however large q4 is."""
    s4 = math.sin(q4)
    b = scaling.sc_factor(q4, n)
    assert b * s4 >= 0.0
    assert scaling.sc_factor_over_s4(q4, n) * s4 == pytest.approx(b, rel=1e-12, abs=1e-300)
    # The same value as at the equivalent angle in (-pi, pi].
    assert b == pytest.approx(scaling.sc_factor(math.atan2(s4, math.cos(q4)), n), abs=1e-12)


@pytest.mark.parametrize("q4", [float("nan"), float("inf"), "0.1", [0.1, 0.2]])
def test_bad_q4_is_refused(q4):
    with pytest.raises(srsik.exceptions.InvalidInputError, match="q4"):
        scaling.sc_factor(q4, 2)
    with pytest.raises(srsik.exceptions.InvalidInputError, match="q4"):
        scaling.in_singular_region(q4, 2)


def test_region_order_accepts_numpy_integers():
    assert scaling.sc_factor(0.1, np.int64(2)) == pytest.approx(math.sin(0.4))
    with pytest.raises(InvalidParameterError, match="n=0"):
        scaling.in_singular_region(0.1, 0)
