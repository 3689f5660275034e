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


class ReversalWarning(UserWarning):
    """The arm moves against the command (scale < 0) although the elbow has not passed the
    boundary since the motion started: the solver was given the other elbow branch than the
    one the arm is on (``elbow_sign``). Issued once per solver start; every such step says so in
    :attr:`srsik.Solution.unexpected_reversal`."""


class ToolOffsetWarning(UserWarning):
    """``srsik.from_urdf`` read a tip link off the last joint axis as a tool centre point.

    The arm's flange is the tip's foot on axis 7 and the tip is its ``tool_pose`` (an offset in
    the tip's frame), so ``arm.fk`` gives the tip pose and the solvers take the tip's twist.

    Attributes:
        tip_link: The tip link's name.
        distance: The tip's distance from the last joint axis, m.
        d_wf: The resulting wrist-centre-to-flange length, m.
        offset: The tool's translation in the flange frame, (3,) m.
    """

    def __init__(
        self, tip_link: str, distance: float, d_wf: float, offset: tuple[float, ...]
    ) -> None:
        self.tip_link, self.distance, self.d_wf, self.offset = tip_link, distance, d_wf, offset
        super().__init__(
            f"tip_link {tip_link!r} lies {distance:.6g} m off the last joint axis: it becomes the "
            f"arm's tool (tool_pose, offset {[round(x, 9) for x in offset]} m in the flange "
            f"frame); the flange is its foot on that axis, d_wf = {d_wf:.6g} m"
        )


class RobotDescriptionError(InvalidParameterError):
    """A robot description (a URDF or MJCF file or text, or a MuJoCo model) cannot be read, or
    holds something the importer refuses: a missing file, malformed XML, a link that is the
    child of two joints or a loop of joints, a mimic (coupled) joint, a zero or non-finite
    joint axis, non-finite or inverted limits, unknown link/body names.

    Attributes (as :class:`InvalidParameterError`):
        parameter: The importer argument concerned (``"source"``, ``"base_link"``, ...).
        value: The offending element: a joint or link name, the path, ...
    """


class IdealisationWarning(UserWarning):
    """An imported chain was accepted as an S-R-S arm only within the tolerances: the returned
    arm is an idealisation, and this says by how much its forward kinematics differs from the
    description's own chain over sampled joint angles within the joint ranges.

    Attributes:
        position_error: Largest flange position difference found, metres.
        orientation_error: Largest flange orientation difference found (rotation angle), rad.
        samples: How many joint configurations were compared.
        conditions: The idealised S-R-S conditions, as (condition, measured, unit) triples.
    """

    def __init__(
        self,
        position_error: float,
        orientation_error: float,
        samples: int,
        conditions: tuple[tuple[str, float, str], ...],
    ) -> None:
        self.position_error = position_error
        self.orientation_error = orientation_error
        self.samples = samples
        self.conditions = conditions
        listed = "; ".join(f"{c} (off by {m:.3g} {u})" for c, m, u in conditions) or "none"
        super().__init__(
            f"the chain is accepted as an idealised S-R-S arm whose flange differs from the "
            f"description by up to {position_error:.3g} m and {orientation_error:.3g} rad "
            f"over {samples} joint configurations within the joint ranges; idealised: {listed}"
        )


class PlaceholderVelocityWarning(UserWarning):
    """The description's joint velocity limits look like placeholders (all seven equal, or
    faster than any joint of an arm of this class), not the robot's figures.

    Attributes:
        joints: The joint names.
        velocities: Their velocity limits as written, rad/s.
        reason: Why they look like placeholders.
    """

    def __init__(self, joints: tuple[str, ...], velocities: tuple[float, ...], reason: str) -> None:
        self.joints = joints
        self.velocities = velocities
        self.reason = reason
        listed = ", ".join(f"{j}: {v:g}" for j, v in zip(joints, velocities, strict=True))
        super().__init__(
            f"the velocity limits ({listed} rad/s) look like placeholders ({reason}); pass "
            "velocity_limits= with the robot's published figures (or the same values to keep "
            "them), or replace them later with dataclasses.replace(arm, velocity_limits=...)"
        )


class JointLimitError(InvalidInputError):
    """A joint angle lies outside the arm's position limits (by more than the tolerance).

    Raised by solvers that respect the limits (``limits=LimitPolicy(outside="raise")``, the
    default); ``LimitPolicy(outside="recover")`` returns rates that move the joint back inside
    instead. A common cause: degrees passed where radians are expected.

    Attributes:
        joint: Index of the joint, 0-based (the message numbers joints from 1, as robots do).
        angle: The joint's angle, rad.
        limit: The limit it is beyond, rad.
        tolerance: How far past a limit still counts as at it, rad.
    """

    def __init__(
        self, argument: str, joint: int, angle: float, limit: float, tolerance: float
    ) -> None:
        side = "upper" if angle > limit else "lower"
        excess = abs(angle - limit)
        # Degrees read as radians put a joint far out; a small excess is a measurement or an
        # integration step too long for the position gain (position_gain * dt <= 1).
        hint = "degrees passed as radians?" if excess > 0.5 else "a joint sensor or step past it?"
        message = (
            f"joint {joint + 1} at {angle:.6g} rad is beyond its {side} limit {limit:.6g} rad "
            f"by {excess:.3g} rad (tolerance {tolerance:g} rad; {hint})"
        )
        super().__init__(argument, message)
        self._arguments = (argument, joint, angle, limit, tolerance)
        self.joint = joint
        self.angle = angle
        self.limit = limit
        self.tolerance = tolerance


class NotSRSError(SrsikError, ValueError):
    """The URDF chain is not an S-R-S arm (within the tolerance).

    Attributes:
        condition: What failed, e.g. "shoulder axes meet in one point".
        measured: How far from it the chain is (m or rad).
        tolerance: The tolerance it was compared with.
    """

    def __init__(self, condition: str, measured: float, tolerance: float, unit: str) -> None:
        self._arguments = (condition, measured, tolerance, unit)
        self.condition, self.measured, self.tolerance = condition, measured, tolerance
        keyword = "angle_tolerance" if unit == "rad" else "length_tolerance"
        super().__init__(
            f"not an S-R-S chain: {condition} fails by {measured:.3g} {unit} "
            f"(tolerance {tolerance:.3g}); pass a larger tolerance ({keyword}=) to accept it "
            "as an idealised S-R-S arm"
        )


class UnreachableError(SrsikError, ValueError):
    """The position-level IK has no answer for this pose, arm angle and branch.

    Attributes:
        argument: The argument that makes it so (``"pose"``, ``"arm_angle"``, ``"branch"``).
        reason: Short name of the cause: ``"out_of_reach"`` (the wrist centre beyond
            d_se + d_ew from the shoulder), ``"inside_inner_boundary"`` (closer than
            |d_se - d_ew|), ``"wrist_at_shoulder"``, ``"reference_plane_undefined"`` (the wrist
            centre on the joint-1 axis line through the shoulder), ``"elbow_straight"`` (the
            elbow on the shoulder-wrist line: the arm angle and the elbow branch undefined),
            ``"shoulder_singular"`` or ``"wrist_singular"`` (joint 2 or joint 6 at sin = 0 for
            this arm angle: the branch sign undefined).
        values: The figures behind it, as (name, value) pairs (metres, radians).
    """

    def __init__(
        self, argument: str, reason: str, detail: str, values: tuple[tuple[str, float], ...] = ()
    ) -> None:
        self._arguments = (argument, reason, detail, values)
        self.argument = argument
        self.reason = reason
        self.values = values
        super().__init__(f"{argument}: unreachable ({reason}): {detail}")
