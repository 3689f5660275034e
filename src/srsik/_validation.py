"""Input checks shared by the public functions (private module)."""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike

from srsik.exceptions import (
    DtypeError,
    InvalidParameterError,
    NonFiniteError,
    ShapeError,
)


def as_vector(value: ArrayLike, argument: str, lengths: tuple[int, ...]) -> np.ndarray:
    """Return a read-only float64 copy of ``value``, a finite vector of one of ``lengths``.

    The copy keeps results that store their inputs (``Solution.q``, ``Solution.command``)
    correct when the caller later modifies its own array.

    Raises:
        DtypeError: not real numbers (complex, bool, string, object).
        ShapeError: not one-dimensional, or of another length.
        NonFiniteError: NaN or inf entries.
    """
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise DtypeError(argument, array.dtype)
    if array.ndim != 1 or array.shape[0] not in lengths:
        expected = " or ".join(f"({n},)" for n in lengths)
        raise ShapeError(argument, expected, array.shape)
    array = np.array(array, dtype=np.float64)
    finite = np.isfinite(array)
    if not finite.all():
        raise NonFiniteError(argument, tuple(int(i) for i in np.flatnonzero(~finite)))
    array.flags.writeable = False
    return array


def as_rows(
    value: ArrayLike, argument: str, width: int, count: int | None = None, *, finite: bool = True
) -> np.ndarray:
    """Return ``value`` as a float64 (N, width) array (a view when it already is one).

    A single row of shape (width,) is repeated ``count`` times when ``count`` is given.

    Args:
        finite: check that every entry is finite (a compiled kernel that checks rows itself
            passes False).

    Raises:
        DtypeError, ShapeError: as :func:`as_vector`.
        NonFiniteError: NaN or inf entries, named by their first row (``argument[row]``).
    """
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise DtypeError(argument, array.dtype)
    if count is not None and array.shape == (width,):
        array = np.broadcast_to(array, (count, width))
    expected = f"(N, {width})" if count is None else f"({count}, {width}) or ({width},)"
    if array.ndim != 2 or array.shape[1] != width or (count is not None and len(array) != count):
        raise ShapeError(argument, expected, array.shape)
    array = array.astype(np.float64, copy=False)
    if finite:
        check_finite_rows(array, argument)
    return array


def check_finite_rows(array: np.ndarray, argument: str) -> None:
    """Raise NonFiniteError naming the first row of ``array`` (N, width) with NaN or inf."""
    bad = ~np.isfinite(array)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        raise NonFiniteError(f"{argument}[{row}]", tuple(int(i) for i in np.flatnonzero(bad[row])))


def as_values(value: ArrayLike, argument: str, count: int) -> np.ndarray:
    """A finite float64 (count,) array from a scalar (used for every row) or a (count,) array."""
    array = np.asarray(value)
    if array.ndim == 0:
        return np.full(count, as_scalar(value, argument))
    if array.shape != (count,):
        raise ShapeError(argument, f"() or ({count},)", array.shape)
    return np.ascontiguousarray(as_rows(array[:, None], argument, 1)[:, 0])


def as_scalar(value: object, argument: str) -> float:
    """Return ``value`` as a finite float, or raise the matching input error."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise DtypeError(argument, array.dtype)
    if array.shape != ():
        raise ShapeError(argument, "() (a scalar)", array.shape)
    number = float(array)
    if not math.isfinite(number):
        raise NonFiniteError(argument, (0,))
    return number


def check_real(
    value: object,
    parameter: str,
    *,
    minimum: float,
    allow_minimum: bool = False,
    maximum: float = math.inf,
    unit: str = "",
    description: str = "a real number",
) -> float:
    """Check a real parameter: finite, > ``minimum`` (>= if ``allow_minimum``), <= ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(parameter, value, f"must be {description}")
    number = float(value)
    if not math.isfinite(number):
        raise InvalidParameterError(parameter, value, "must be finite")
    if number < minimum or (number == minimum and not allow_minimum):
        relation = ">=" if allow_minimum else ">"
        raise InvalidParameterError(parameter, value, f"must be {relation} {minimum:g}{unit}")
    if number > maximum:
        raise InvalidParameterError(parameter, value, f"must be <= {maximum:g}{unit}")
    return number


def check_length(value: object, parameter: str, *, allow_zero: bool = False) -> float:
    """Check a link length in metres: finite, > 0 (>= 0 if ``allow_zero``)."""
    return check_real(
        value,
        parameter,
        minimum=0.0,
        allow_minimum=allow_zero,
        unit=" m",
        description="a real number of metres",
    )


def check_integer(value: object, parameter: str, minimum: int, maximum: int) -> int:
    """Check an integer parameter (Python or numpy integer, not bool) in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(parameter, value, "must be an integer")
    if not minimum <= int(value) <= maximum:
        raise InvalidParameterError(parameter, value, f"must be in [{minimum}, {maximum}]")
    return int(value)


def check_arm(arm: object) -> None:
    """Check that ``arm`` is an :class:`srsik.SRSArm`."""
    from srsik.arm import SRSArm  # local: srsik.arm imports this module

    if not isinstance(arm, SRSArm):
        raise InvalidParameterError("arm", arm, "must be an srsik.SRSArm")
