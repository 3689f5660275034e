"""The protocol shared by all solvers and the result of one solve."""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from srsik._kernels import results as compiled_results
from srsik.method.limits import LimitStatus
from srsik.method.singularity import SingularityMeasures
from srsik.model.arm import SRSArm

_NO_LIMIT = LimitStatus()

#: A velocity below this fraction of the command's norm counts as no motion.
NEGLIGIBLE_FRACTION = 1e-9


def angles_between(
    achieved: np.ndarray, reference: np.ndarray, negligible: np.ndarray
) -> np.ndarray:
    """Row-wise angle in [0, pi] between two (N, 3) arrays; norms <= ``negligible`` count as zero.

    0.0 where both rows are negligible; pi where exactly one is (the direction is entirely lost:
    motion although none is commanded, or none although some is).
    """
    achieved_norm = np.linalg.norm(achieved, axis=1)
    reference_norm = np.linalg.norm(reference, axis=1)
    angles = np.arctan2(
        np.linalg.norm(np.cross(achieved, reference), axis=1),
        np.einsum("ij,ij->i", achieved, reference),
    )
    achieved_zero, reference_zero = achieved_norm <= negligible, reference_norm <= negligible
    angles[achieved_zero & reference_zero] = 0.0
    angles[achieved_zero ^ reference_zero] = math.pi
    return angles


def angle_between(achieved: np.ndarray, reference: np.ndarray, negligible: float) -> float:
    """:func:`angles_between` for a single pair of 3-vectors."""
    return float(angles_between(achieved[None], reference[None], np.array([negligible]))[0])


class Solution:
    """Joint rates for one command and what a user needs to know about the step (read-only).

    Attributes:
        qdot: Joint rates, rad/s, same length as the configuration passed in.
        scale: The factor b actually applied: the solver aims at ``scale * command``
            (|scale| <= 1; negative after the elbow has passed S4 = 0, the paper's reflection).
        command: The command the solver worked on: the flange twist [v; omega] (6,) in the base
            frame (the TCP's for an arm with a tool), or the wrist-centre velocity (3,) for
            positioning-only solvers.
        measures: Singularity measures of the configuration.
        method: Name of the solver.
        unexpected_reversal: The arm moves against the command with no boundary passage
            since the start (see the property).
        regularized: What made the solution inexact: the bounded inverses that acted
            ("planar", "shoulder", "wrist"), a damping ("damping"), a measured residual above
            1e-9 |command| ("inexact", baselines), or joints brought back inside their
            position limits ("limits_recovery"); empty when the solution is exact.
        wrist_sigma_min: Smallest singular value of the normalised J-bar_omega (SC solver only).
        limits: What the joint-limit handling did (``limits.velocity_scale`` is already part
            of ``scale``; ``limits.active`` says whether a limit reduced the motion).
        arm_angle_rate: The arm angle's rate J_psi(q) . qdot that ``qdot`` achieves (rad/s),
            when the solve was asked for one (``arm_angle_rate=``); None otherwise.
        arm, q: The model and configuration, kept to evaluate :attr:`achieved` on demand.

    Every array it exposes (qdot, command, q, achieved, residual) is read-only, so that the
    derived quantities always describe the rates the solver returned.

    A compiled solve returns a :class:`CompiledSolution`, which reads these from the kernel's
    result array when they are first accessed.
    """

    __slots__ = (
        "_qdot",
        "_scale",
        "_command",
        "_measures",
        "_method",
        "_arm",
        "_q",
        "_regularized",
        "_wrist_sigma_min",
        "_limits",
        "_achieved",
        "_unexpected_reversal",
        "_arm_angle_rate",
    )
    _achieved: np.ndarray
    _unexpected_reversal: bool
    _arm_angle_rate: float

    def __init__(
        self,
        qdot: np.ndarray,
        scale: float,
        command: np.ndarray,
        measures: SingularityMeasures,
        method: str,
        arm: SRSArm,
        q: np.ndarray,
        regularized: tuple[str, ...] = (),
        wrist_sigma_min: float | None = None,
        limits: LimitStatus | None = None,
    ) -> None:
        for array in (qdot, command, q):
            array.flags.writeable = False
        self._qdot = qdot
        self._scale = scale
        self._command = command
        self._measures = measures
        self._method = method
        self._arm = arm
        self._q = q
        self._regularized = regularized
        self._wrist_sigma_min = wrist_sigma_min
        self._limits = limits if limits is not None else _NO_LIMIT

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(qdot={self.qdot!r}, scale={self.scale!r}, "
            f"command={self.command!r}, method={self.method!r}, "
            f"regularized={self.regularized!r})"
        )

    @property
    def qdot(self) -> np.ndarray:
        return self._qdot

    @property
    def scale(self) -> float:
        return self._scale

    @property
    def command(self) -> np.ndarray:
        return self._command

    @property
    def measures(self) -> SingularityMeasures:
        return self._measures

    @property
    def method(self) -> str:
        return self._method

    @property
    def arm(self) -> SRSArm:
        return self._arm

    @property
    def q(self) -> np.ndarray:
        return self._q

    @property
    def regularized(self) -> tuple[str, ...]:
        return self._regularized

    @property
    def wrist_sigma_min(self) -> float | None:
        return self._wrist_sigma_min

    @property
    def limits(self) -> LimitStatus:
        return self._limits

    @property
    def unexpected_reversal(self) -> bool:
        """True when this step moves the arm against the command (scale < 0) although the
        solver has not seen the arm on its elbow branch (or on S4 = 0) since the start: no
        boundary passage explains it (an explicit ``elbow_sign`` other than the start's
        branch). The paper's reflection after a passage is not reported here."""
        try:
            return self._unexpected_reversal
        except AttributeError:
            return False

    @property
    def arm_angle_rate(self) -> float | None:
        """d psi / dt = J_psi(q) . qdot of the returned rates (rad/s) for a solve asked for an
        arm-angle rate, None for any other solve. It is what the rates do, so it differs from
        the request where the self-motion bound or the joint limits acted."""
        try:
            return self._arm_angle_rate
        except AttributeError:
            return None

    @property
    def exact(self) -> bool:
        """True when nothing made the solution inexact (``regularized`` is empty), so
        ``achieved == scale * command`` to round-off (1e-9 |command|)."""
        return not self.regularized

    @property
    def achieved(self) -> np.ndarray:
        """What the joint rates produce: J(q) qdot (flange twist, the TCP's with a tool) or
        J_v qdot (wrist velocity).

        Computed from the arm's Jacobian on first access, independently of the solver.
        """
        try:
            return self._achieved
        except AttributeError:
            pass
        if self.command.shape[0] == 6:
            achieved = self.arm.jacobian(self.q) @ self.qdot
        else:
            achieved = self.arm.position_jacobian(self.q) @ self.qdot[:4]
        achieved.flags.writeable = False
        self._achieved = achieved
        return achieved

    @property
    def residual(self) -> np.ndarray:
        """achieved - scale * command: zero (to round-off) for an exact solution."""
        residual = self.achieved - self.scale * self.command
        residual.flags.writeable = False
        return residual

    @property
    def _negligible(self) -> float:
        # math.hypot does not underflow for tiny commands, unlike numpy's norm.
        return NEGLIGIBLE_FRACTION * math.hypot(*self.command)

    @property
    def linear_directional_error(self) -> float:
        """Angle (rad) between the achieved and the scaled commanded linear velocity.

        Measured against ``scale * command``, so the intended reflection (scale < 0) is not an
        error. pi when one of the two is negligible (< 1e-9 |command|) and the other is not.
        """
        return angle_between(self.achieved[:3], self.scale * self.command[:3], self._negligible)

    @property
    def angular_directional_error(self) -> float:
        """As :attr:`linear_directional_error` for the angular velocity (0.0 when positioning
        only: there is no angular command)."""
        if self.command.shape[0] != 6:
            return 0.0
        return angle_between(self.achieved[3:], self.scale * self.command[3:], self._negligible)


class CompiledSolution(Solution):
    """A :class:`Solution` backed by a compiled step's result array (``srsik._kernels``).

    Built with three assignments; every other attribute is read from the array on first
    access. q and qdot have 7 entries and the command is a flange twist (6,); see
    :class:`CompiledPositioningSolution` for the positioning step.
    """

    __slots__ = ("_results", "_solver")
    _width = 7  # length of q and qdot
    _command_size = 6

    def __init__(self, results: np.ndarray, solver: _NamedSolver) -> None:
        self._results = results
        self._solver = solver
        # The read-only view of qdot is made on first access, not on the solve's short path.
        self._qdot = None  # type: ignore[assignment]

    def _cached(self, slot: str, value: object) -> object:
        setattr(self, slot, value)
        return value

    @property
    def qdot(self) -> np.ndarray:
        qdot: np.ndarray | None = self._qdot
        if qdot is None:  # first access: a read-only view of slots [0, width), inlined for speed
            qdot = self._results[: self._width]
            qdot.setflags(write=False)
            self._qdot = qdot
        return qdot

    @property
    def scale(self) -> float:
        return compiled_results.scale(self._results)

    @property
    def command(self) -> np.ndarray:
        try:
            return self._command
        except AttributeError:
            command = compiled_results.command(self._results, self._command_size)
            return self._cached("_command", command)  # type: ignore[return-value]

    @property
    def measures(self) -> SingularityMeasures:
        try:
            return self._measures
        except AttributeError:
            measures = compiled_results.measures(self._results, self._solver.arm, self._width)
            return self._cached("_measures", measures)  # type: ignore[return-value]

    @property
    def method(self) -> str:
        return self._solver.name

    @property
    def arm(self) -> SRSArm:
        return self._solver.arm

    @property
    def q(self) -> np.ndarray:
        try:
            return self._q
        except AttributeError:
            q = compiled_results.configuration(self._results, self._width)
            return self._cached("_q", q)  # type: ignore[return-value]

    @property
    def regularized(self) -> tuple[str, ...]:
        return compiled_results.regularized(self._results)

    @property
    def exact(self) -> bool:
        return compiled_results.exact(self._results)

    @property
    def wrist_sigma_min(self) -> float | None:
        if self._command_size != 6:
            return None  # positioning only: no wrist
        return compiled_results.wrist_sigma_min(self._results)

    @property
    def limits(self) -> LimitStatus:
        try:
            return self._limits
        except AttributeError:
            return self._cached("_limits", compiled_results.limit_status(self._results))  # type: ignore[return-value]


class CompiledPositioningSolution(CompiledSolution):
    """A :class:`CompiledSolution` of the positioning step: q and qdot of ``width`` entries
    (4, or 7 with zeros for joints 5-7) and the wrist-centre velocity (3,) as the command."""

    __slots__ = ("_width",)
    _command_size = 3

    def __init__(self, results: np.ndarray, solver: _NamedSolver, width: int) -> None:
        self._width = width
        super().__init__(results, solver)


class _NamedSolver(Protocol):
    arm: SRSArm

    @property
    def name(self) -> str: ...


@runtime_checkable
class Solver(Protocol):
    """What every solver offers: ``solve(q, command) -> Solution``."""

    arm: SRSArm

    @property
    def name(self) -> str:
        """Short human-readable name, used in tables and plots."""
        ...

    def solve(self, q: ArrayLike, command: ArrayLike, /) -> Solution:
        """Joint rates for ``command`` (a twist or a wrist velocity) at configuration ``q``."""
        ...
