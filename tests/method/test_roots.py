"""srsik.method.roots: the library's one bracketed root finder (regula falsi, Illinois)."""

from __future__ import annotations

import math

import pytest

from srsik.exceptions import InvalidParameterError
from srsik.method.roots import bracket_root


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_an_exact_zero_is_not_returned_as_past_the_root(sign):
    """The first secant point of sign * (0.5 - x) on [0, 1] is 0.5, where the function is
    exactly 0: the point returned lies past it, with f_high's strict sign."""
    calls = []

    def function(x: float) -> float:
        calls.append(x)
        return sign * (0.5 - x)

    found = bracket_root(function, 0.0, 1.0, sign * 0.5, -sign * 0.5, width=1e-12)
    assert calls[0] == 0.5 and function(0.5) == 0.0
    assert 0.5 < found <= 0.5 + 1e-12
    assert math.copysign(1.0, function(found)) == -sign


def test_a_two_valued_function_is_bisected_to_the_change():
    change = 0.3141592653589793
    found = bracket_root(lambda x: 1.0 if x < change else -1.0, 0.0, 1.0, 1.0, -1.0, width=1e-10)
    assert change <= found <= change + 1e-10


def test_a_smooth_root_is_found_to_the_width():
    """cos(x) - x has its one root in [0, 1] at 0.7390851332151607 (Dottie's number, the
    fixed point of cos, checked here by the identity cos(x) = x)."""
    calls = []

    def function(x: float) -> float:
        calls.append(x)
        return math.cos(x) - x

    found = bracket_root(function, 0.0, 1.0, 1.0, math.cos(1.0) - 1.0, width=1e-14)
    assert abs(math.cos(found) - found) < 1e-13 and function(found) < 0.0
    assert len(calls) < 20  # superlinear, not 47 halvings


def test_the_tolerance_stops_at_a_small_value():
    found = bracket_root(lambda x: x**3 - 2.0, 0.0, 2.0, -2.0, 6.0, width=0.0, tolerance=1e-9)
    assert abs(found**3 - 2.0) <= 1e-9


def test_without_illinois_a_two_valued_function_is_bisected():
    """Plain regula falsi on +-1 takes the midpoint each time: after k steps the bracket is
    2^-k of the start, and the end returned is the bisection's."""
    change = 0.3
    tried = []

    def reached(x: float) -> float:
        tried.append(x)
        return -1.0 if x < change else 1.0

    found = bracket_root(reached, 0.0, 1.0, -1.0, 1.0, width=0.0, iterations=10, illinois=False)
    low, high = 0.0, 1.0
    for x in tried:
        assert x == 0.5 * (low + high)
        low, high = (x, high) if x < change else (low, x)
    assert found == high and len(tried) == 10 and high - low == 2.0**-10


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ((None, 0.0, 1.0, -1.0, 1.0), "function"),
        ((math.sin, math.nan, 1.0, -1.0, 1.0), "low"),
        ((math.sin, 1.0, 0.0, -1.0, 1.0), "high"),
        ((math.sin, 0.5, 1.0, 1.0, 1.0), "f_high"),  # no sign change
        ((math.sin, 0.0, 1.0, -1.0, 0.0), "f_high"),
        ((lambda x: math.nan, 0.0, 1.0, -1.0, 1.0), "function"),
        ((lambda x: "a", 0.0, 1.0, -1.0, 1.0), "function"),
    ],
)
def test_a_bad_bracket_is_refused_by_name(arguments, name):
    with pytest.raises(InvalidParameterError, match=name):
        bracket_root(*arguments, width=1e-12)


@pytest.mark.parametrize(
    ("width", "iterations"), [(-1.0, 60), (math.nan, 60), (0.0, 10**9), (0.0, 1.5)]
)
def test_a_bad_width_or_iteration_count_is_refused(width, iterations):
    with pytest.raises(InvalidParameterError, match="width|iterations"):
        bracket_root(lambda x: x - 0.3, 0.0, 1.0, -0.3, 0.7, width=width, iterations=iterations)
