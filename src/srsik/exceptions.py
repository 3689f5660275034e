"""Exceptions raised by srsik.

Every error raised on purpose by the library derives from :class:`SrsikError`, so a control
loop can catch the library's refusals in one place. Bad arguments also derive from
:class:`ValueError` or :class:`TypeError`, as Python code expects.
"""

from __future__ import annotations

from typing import Any


class SrsikError(Exception):
    """Base class of all errors raised by srsik.

    Subclasses keep their constructor arguments, so that they survive pickling (they are
    raised inside worker processes by ``srsik reproduce``).
    """

    _arguments: tuple[Any, ...] = ()

    def __reduce__(self) -> str | tuple[Any, ...]:
        if self._arguments:
            return (type(self), self._arguments)
        return super().__reduce__()


class InvalidInputError(SrsikError, ValueError):
    """An argument (a configuration, a twist, ...) is not acceptable.

    Attributes:
        argument: Name of the offending argument, as in the signature.
    """

    def __init__(self, argument: str, message: str) -> None:
        self._arguments = (argument, message)
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class ShapeError(InvalidInputError):
    """An array argument has the wrong shape.

    Attributes:
        expected: The accepted shape(s), as text.
        actual: The shape that was passed, or ``"ragged"`` for nested sequences of unequal
            lengths (which have no shape).
    """

    def __init__(self, argument: str, expected: str, actual: tuple[int, ...] | str) -> None:
        self.expected = expected
        self.actual = actual
        super().__init__(argument, f"expected shape {expected}, got {actual}")
        self._arguments = (argument, expected, actual)


class NonFiniteError(InvalidInputError):
    """An array argument contains NaN or infinity.

    Attributes:
        indices: Flat indices of the non-finite entries.
    """

    def __init__(self, argument: str, indices: tuple[int, ...]) -> None:
        self.indices = indices
        super().__init__(argument, f"contains NaN or inf at index {list(indices)}")
        self._arguments = (argument, indices)


class MagnitudeError(InvalidInputError):
    """An array argument has finite entries too large to compute with.

    Every number srsik accepts is at most ``srsik._validation.MAX_MAGNITUDE`` (1e100) in
    magnitude, in SI units: beyond that, the products the solvers form overflow.

    Attributes:
        indices: Flat indices of the offending entries.
        bound: The largest accepted magnitude.
    """

    def __init__(self, argument: str, indices: tuple[int, ...], bound: float) -> None:
        self.indices = indices
        self.bound = bound
        super().__init__(
            argument, f"entries at index {list(indices)} exceed {bound:g} in magnitude"
        )
        self._arguments = (argument, indices, bound)


class DtypeError(InvalidInputError, TypeError):
    """An array argument is not real-valued numeric (e.g. complex, string, object, bool)."""

    def __init__(self, argument: str, dtype: Any) -> None:
        self.dtype = dtype
        super().__init__(argument, f"expected real numbers, got dtype {dtype}")
        self._arguments = (argument, dtype)


class InvalidParameterError(SrsikError, ValueError):
    """A model or solver parameter is out of its valid range.

    Attributes:
        parameter: Name of the parameter.
        value: The rejected value.
    """

    def __init__(self, parameter: str, value: Any, requirement: str) -> None:
        self._arguments = (parameter, value, requirement)
        self.parameter = parameter
        self.value = value
        super().__init__(f"{parameter}={value!r}: {requirement}")


class TrajectoryFileError(SrsikError, ValueError):
    """A file is not a trajectory written by ``srsik.Trajectory.save``.

    Attributes:
        path: The file.
        reason: What is wrong with it.
    """

    def __init__(self, path: str, reason: str) -> None:
        self._arguments = (path, reason)
        self.path = path
        self.reason = reason
        super().__init__(
            f"path: {path} is not a trajectory file written by Trajectory.save: {reason}"
        )


class UnsupportedConfigurationError(SrsikError):
    """The configuration lies on a set where the paper's decomposition is undefined.

    Raised at the shoulder-wrist self-motion degeneracy (n_sm = 0: the arm stretched along
    the first joint axis, "north pole", or the internal shoulder singularity S2 = C3 = 0) and
    where the shoulder-wrist distance vanishes. Near (not at) these sets the solvers stay
    bounded and report a directional error instead; see ``docs/derivation.md``.

    Attributes:
        kind: Short name of the set (``"north_pole"``, ``"internal"``, ``"wrist_at_shoulder"``).
        q: The configuration, in radians.
    """

    def __init__(self, kind: str, q: Any, detail: str) -> None:
        self._arguments = (kind, q, detail)
        self.kind = kind
        self.q = q
        super().__init__(f"unsupported configuration ({kind}): {detail}")
