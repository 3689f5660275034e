"""The library's one root finder: a bracketed regula falsi (Illinois variant).

Every place that locates a point along a parameter uses it: the integrators' events (where
the elbow crosses S4 = 0, where a path's end or joint is reached, where the joint limits'
active set changes inside a step, :mod:`srsik.motion.integrator`) and the boundary analysis
of a wrist path (a transversal contact, the edge of a tangent contact's band,
:mod:`srsik.paths.boundary`).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

from srsik.exceptions import InvalidParameterError

#: Iterations of :func:`bracket_root` unless told otherwise (Illinois converges
#: superlinearly; a two-valued function halves its bracket at least every third step).
ITERATIONS = 60


def bracket_root(
    function: Callable[[float], float],
    low: float,
    high: float,
    f_low: float,
    f_high: float,
    *,
    width: float,
    tolerance: float | None = None,
    iterations: int = ITERATIONS,
    illinois: bool = True,
) -> float:
    """A point past the sign change of ``function`` in [low, high].

    Regula falsi (Illinois) from ``f_low = function(low)`` and ``f_high = function(high)``
    of opposite signs: returns the end of the final bracket on ``f_high``'s side (the first
    point known past the root) once the bracket is narrower than ``width`` or after
    ``iterations`` steps, or a point where |function| <= ``tolerance``.

    ``f_high`` must be non-zero. A point where ``function`` is exactly 0 is not past the root:
    it closes the bracket from the low side, so the point returned (without ``tolerance``)
    always has ``f_high``'s strict sign. A two-valued ``function`` (+1 / -1: "before" /
    "after" some change) locates where the change happens; with ``illinois=False`` (plain
    regula falsi: the secant through +1 and -1 is the midpoint) that is exact bisection.
    Requires ``low < high``.

    Raises:
        InvalidParameterError: a bracket that is not finite, ordered and of opposite signs
            (``f_high`` non-zero), a negative ``width``, ``iterations`` not an
            integer in [1, 10^4], or a ``function`` value that is not a finite number.
    """
    _check_bracket(function, low, high, f_low, f_high, width, iterations)
    high_positive = f_high > 0.0
    side = 0
    for _ in range(iterations):
        if high - low <= width:
            break
        middle = (low * f_high - high * f_low) / (f_high - f_low)
        if not low < middle < high:
            middle = 0.5 * (low + high)
        f_middle = function(middle)
        if not (isinstance(f_middle, numbers.Real) and math.isfinite(f_middle)):
            raise InvalidParameterError(
                "function", f_middle, f"must return a finite number (at {middle!r})"
            )
        if tolerance is not None and abs(f_middle) <= tolerance:
            return middle
        if not (f_middle > 0.0 if high_positive else f_middle < 0.0):
            low, f_low = middle, f_middle
            if side == -1 and illinois:
                f_high *= 0.5  # Illinois: the end that stays is halved
            side = -1
        else:
            high, f_high = middle, f_middle
            if side == 1 and illinois:
                f_low *= 0.5
            side = 1
    return high


def _check_bracket(
    function: object,
    low: float,
    high: float,
    f_low: float,
    f_high: float,
    width: float,
    iterations: int,
) -> None:
    """The preconditions of :func:`bracket_root` (its Raises section)."""
    if not callable(function):
        raise InvalidParameterError("function", function, "must be callable")
    values = {"low": low, "high": high, "f_low": f_low, "f_high": f_high, "width": width}
    for name, value in values.items():
        if not (isinstance(value, numbers.Real) and math.isfinite(value)):
            raise InvalidParameterError(name, value, "must be a finite number")
    if not low < high:
        raise InvalidParameterError("high", high, f"must exceed low = {low!r}")
    if f_high == 0.0 or (f_low > 0.0) == (f_high > 0.0) and f_low != 0.0:
        raise InvalidParameterError(
            "f_high", f_high, f"must be non-zero and of the opposite sign to f_low = {f_low!r}"
        )
    if not width >= 0.0:
        raise InvalidParameterError("width", width, "must be >= 0")
    if (
        isinstance(iterations, bool)
        or not isinstance(iterations, int)
        or not 1 <= iterations <= 10**4
    ):
        raise InvalidParameterError("iterations", iterations, "must be an integer in [1, 10^4]")
