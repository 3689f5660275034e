"""Input checks shared by the public functions (private module)."""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike

from srsik.exceptions import (
    DtypeError,
    InvalidInputError,
    InvalidParameterError,
    MagnitudeError,
    NonFiniteError,
    ShapeError,
)

#: Largest magnitude of any number srsik accepts (array entries, scalars, parameters), in SI
#: units (m, rad, s, m/s, rad/s). No physical quantity of an arm comes near it, and with the
#: lengths below the solvers' products of such numbers stay far from overflow (1.8e308).
MAX_MAGNITUDE = 1e100
#: Valid range of a link length, metres: a 1 um to 1000 km arm. Outside it the products and
#: squares of lengths in the kinematics overflow or underflow (1e150, 5e-324).
MIN_LENGTH, MAX_LENGTH = 1e-6, 1e6
#: Most steps one integration run may take (duration / dt), so that a typo in a duration or a
#: step cannot start a run that never ends (or a step count that overflows).
MAX_STEPS = 10**8


def as_array(value: object, argument: str, expected: str = "numeric") -> np.ndarray:
    """``np.asarray(value)`` if it holds real numbers (int, uint or float dtype).

    Raises:
        ShapeError: a ragged nested sequence (rows of unequal lengths), which has no shape.
        DtypeError: anything else that is not real numbers (complex, bool, str, object, None).
    """
    try:
        array = np.asarray(value)
    except (ValueError, TypeError):  # numpy refuses ragged nested sequences
        raise ShapeError(argument, expected, "ragged") from None
    if array.dtype.kind not in "iuf":
        raise DtypeError(argument, array.dtype)
    return array


def check_entries(array: np.ndarray, argument: str) -> None:
    """Raise NonFiniteError (NaN or inf) or MagnitudeError (beyond MAX_MAGNITUDE) for the
    flat indices of the offending entries of a float ``array``."""
    valid = np.abs(array) <= MAX_MAGNITUDE  # False for NaN too
    if valid.all():
        return
    flat = array.ravel()
    bad = np.flatnonzero(~valid.ravel())
    nonfinite = bad[~np.isfinite(flat[bad])]
    if nonfinite.size:
        raise NonFiniteError(argument, tuple(int(i) for i in nonfinite))
    raise MagnitudeError(argument, tuple(int(i) for i in bad), MAX_MAGNITUDE)


def as_vector(value: ArrayLike, argument: str, lengths: tuple[int, ...]) -> np.ndarray:
    """Return a read-only float64 copy of ``value``, a finite vector of one of ``lengths``.

    The copy keeps results that store their inputs (``Solution.q``, ``Solution.command``)
    correct when the caller later modifies its own array.

    Raises:
        DtypeError: not real numbers (complex, bool, string, object).
        ShapeError: not one-dimensional, of another length, or ragged.
        NonFiniteError: NaN or inf entries.
        MagnitudeError: entries beyond +-MAX_MAGNITUDE.
    """
    expected = " or ".join(f"({n},)" for n in lengths)
    array = as_array(value, argument, expected)
    if array.ndim != 1 or array.shape[0] not in lengths:
        raise ShapeError(argument, expected, array.shape)
    array = np.array(array, dtype=np.float64)
    check_entries(array, argument)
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
        NonFiniteError, MagnitudeError: NaN, inf or entries beyond +-MAX_MAGNITUDE, named by
            their first row (``argument[row]``).
    """
    expected = f"(N, {width})" if count is None else f"({count}, {width}) or ({width},)"
    array = as_array(value, argument, expected)
    if count is not None and array.shape == (width,):
        array = np.broadcast_to(array, (count, width))
    if array.ndim != 2 or array.shape[1] != width or (count is not None and len(array) != count):
        raise ShapeError(argument, expected, array.shape)
    array = array.astype(np.float64, copy=False)
    if finite:
        check_finite_rows(array, argument)
    return array


#: How far from orthonormal (max |R R^T - I|) a pose's rotation may be: float32 round-off.
POSE_TOLERANCE = 1e-6


def as_pose(value: ArrayLike, argument: str) -> np.ndarray:
    """Return ``value`` as a float64 (4, 4) rigid transform: finite, its rotation orthonormal to
    POSE_TOLERANCE with det > 0, its last row exactly [0, 0, 0, 1].

    Raises:
        DtypeError, ShapeError, NonFiniteError, MagnitudeError: as :func:`as_vector`.
        InvalidInputError: not a rigid transform.
    """
    array = as_array(value, argument, "(4, 4)")
    if array.shape != (4, 4):
        raise ShapeError(argument, "(4, 4)", array.shape)
    pose = array.astype(np.float64)
    check_entries(pose, argument)
    rotation = pose[:3, :3]
    error = float(np.max(np.abs(rotation @ rotation.T - np.eye(3))))
    if not (error <= POSE_TOLERANCE and np.linalg.det(rotation) > 0.0):
        raise InvalidInputError(
            argument, f"rotation block is not a rotation (|R R^T - I| = {error:.3g}, or det < 0)"
        )
    if not (pose[3, 0] == pose[3, 1] == pose[3, 2] == 0.0 and pose[3, 3] == 1.0):
        raise InvalidInputError(argument, f"last row must be 0 0 0 1, got {pose[3].tolist()}")
    return pose


def check_finite_rows(array: np.ndarray, argument: str) -> None:
    """Raise NonFiniteError or MagnitudeError (:func:`check_entries`) naming the first row of
    ``array`` (N, width) with NaN, inf or an entry beyond +-MAX_MAGNITUDE."""
    bad = ~(np.abs(array) <= MAX_MAGNITUDE)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        check_entries(array[row], f"{argument}[{row}]")


def as_values(value: ArrayLike, argument: str, count: int) -> np.ndarray:
    """A finite float64 (count,) array from a scalar (used for every row) or a (count,) array."""
    array = as_array(value, argument, f"() or ({count},)")
    if array.ndim == 0:
        return np.full(count, as_scalar(value, argument))
    if array.shape != (count,):
        raise ShapeError(argument, f"() or ({count},)", array.shape)
    return np.ascontiguousarray(as_rows(array[:, None], argument, 1)[:, 0])


def as_scalar(value: object, argument: str) -> float:
    """Return ``value`` as a finite float (|value| <= MAX_MAGNITUDE), or raise the matching
    input error."""
    array = as_array(value, argument, "() (a scalar)")
    if array.shape != ():
        raise ShapeError(argument, "() (a scalar)", array.shape)
    number = float(array)
    if not abs(number) <= MAX_MAGNITUDE:
        if not math.isfinite(number):
            raise NonFiniteError(argument, (0,))
        raise MagnitudeError(argument, (0,), MAX_MAGNITUDE)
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
    """Check a real parameter: finite, > ``minimum`` (>= if ``allow_minimum``), <= ``maximum``,
    and never beyond +-MAX_MAGNITUDE."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameterError(parameter, value, f"must be {description}")
    try:
        number = float(value)
    except OverflowError:  # a Python integer (or fraction) beyond the float range
        number = math.inf
    if not math.isfinite(number):
        raise InvalidParameterError(parameter, value, "must be finite")
    if number < minimum or (number == minimum and not allow_minimum):
        relation = ">=" if allow_minimum else ">"
        raise InvalidParameterError(parameter, value, f"must be {relation} {minimum:g}{unit}")
    if number > maximum:
        raise InvalidParameterError(parameter, value, f"must be <= {maximum:g}{unit}")
    if abs(number) > MAX_MAGNITUDE:
        raise InvalidParameterError(parameter, value, f"must be within +-{MAX_MAGNITUDE:g}{unit}")
    return number


def check_length(value: object, parameter: str, *, allow_zero: bool = False) -> float:
    """Check a link length in metres: in [MIN_LENGTH, MAX_LENGTH] = [1e-6, 1e6] m (or exactly 0
    if ``allow_zero``)."""
    if allow_zero and isinstance(value, numbers.Real) and not isinstance(value, bool):
        if value == 0:
            return 0.0
    length = check_real(
        value,
        parameter,
        minimum=0.0,
        allow_minimum=allow_zero,
        maximum=MAX_LENGTH,
        unit=" m",
        description="a real number of metres",
    )
    if length < MIN_LENGTH:
        zero = " (or 0)" if allow_zero else ""
        raise InvalidParameterError(parameter, value, f"must be >= {MIN_LENGTH:g} m{zero}")
    return length


def check_step_count(duration: float, dt: float) -> None:
    """Refuse (naming dt) a run of more than MAX_STEPS steps of dt for ``duration``, seconds."""
    if duration / dt > MAX_STEPS:
        raise InvalidParameterError(
            "dt", dt, f"makes duration / dt = {duration / dt:.3g} steps, more than {MAX_STEPS:g}"
        )


def check_integer(value: object, parameter: str, minimum: int, maximum: int) -> int:
    """Check an integer parameter (Python or numpy integer, not bool) in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(parameter, value, "must be an integer")
    if not minimum <= int(value) <= maximum:
        raise InvalidParameterError(parameter, value, f"must be in [{minimum}, {maximum}]")
    return int(value)
