"""The paper's solvers: the complete SC scheme (eq. 23) and the positioning-only modes.

Which rule for which experiment (``docs/derivation.md`` section 10):

* ``rule="singularity_consistent"`` applies the SC factor b = elbow_sign * b_z(q4) of eq. (17)
  to the whole motion (eq. 23). The achieved motion is b times the command: exact direction,
  slowing to a pause at S4 = 0 and running back along the path once the elbow has passed it
  (reflection). Section V.A (degenerate paths).
* ``rule="path_factor"`` applies no scaling (b = 1). The path supplies its radial wrist speed
  already divided by S4 (eqs. 24-25), so the 1/S4 pole of n_z cancels with the path's own zero
  and a path tangent to the boundary is followed at full speed while S4 changes sign.
  Section V.B (nondegenerate paths).

:class:`SingularityConsistentSolver` solves for the flange twist with all seven joints,
:class:`PositioningSolver` for the wrist-centre velocity with joints 1-4. Both respect the arm's
joint limits (``srsik.method.limits``): velocity limits by scaling the whole motion, position limits
by the arm's self-motion and rate bounds, so the direction stays exact.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import sys
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from types import FrameType

import numpy as np
from numpy.typing import ArrayLike

from srsik import _kernels as compiled
from srsik._kernels import layout
from srsik._validation import (
    as_rows,
    as_scalar,
    as_values,
    as_vector,
    check_real,
)
from srsik.exceptions import (
    InvalidInputError,
    InvalidParameterError,
    JointLimitError,
    ReversalWarning,
    UnsupportedConfigurationError,
)
from srsik.method.decomposition import (
    DEFAULT_REGULARIZATION,
    Regularization,
    check_self_motion_defined,
    complete_solution,
    positioning_solution,
)
from srsik.method.limits import DEFAULT_LIMIT_POLICY, LimitPolicy, LimitStatus, apply_limits
from srsik.method.linalg import filtered_reciprocal
from srsik.method.scaling import check_region_order, region_threshold, sc_factors
from srsik.method.singularity import SingularityMeasures
from srsik.model.arm import SRSArm, check_arm
from srsik.model.arm_angle import arm_angle_jacobian, reference_plane_sine
from srsik.model.state import ArmState, arm_state
from srsik.solvers.base import CompiledPositioningSolution, CompiledSolution, Solution

RULES = ("singularity_consistent", "path_factor")
#: Default largest joint-space speed (rad/s) of the self-motion chosen for an arm-angle rate
#: (``SingularityConsistentSolver(arm_angle_self_motion_speed=...)``).
ARM_ANGLE_SELF_MOTION_SPEED = 2.0
#: Below this swivel gain J_psi . n (rad of arm angle per rad of unit self-motion; 0.5 to 1 in
#: most of the workspace, 0 at S2 = 0 and S6 = 0) the self-motion of an arm-angle request is
#: cut by the bounded reciprocal of :func:`srsik.method.linalg.filtered_reciprocal`: it fades
#: to zero where no self-motion turns the elbow, instead of running at its bound for nothing.
ARM_ANGLE_SWIVEL_THRESHOLD = 0.25
#: Between these sines of the angle between the shoulder-wrist line and the joint-1 axis
#: (|u x z|) an arm-angle request fades out (to no self-motion at the lower): near that line the
#: reference plane, and so psi, turns with any motion, and holding psi would sweep the elbow.
ARM_ANGLE_AXIS_FADE = (0.05, 0.2)


_empty = np.empty
_OUTPUT_SIZE = layout.OUTPUT_SIZE
_S4 = layout.S4
#: A change of the elbow's side between two solves counts as a passage through the boundary
#: when the configurations before and after it have |S4| within max(eps, PASSAGE_BAND).
PASSAGE_BAND = 0.25
_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _user_stacklevel() -> int:
    """The ``stacklevel`` of a warning issued by the caller of this function that names the
    first frame outside srsik (the user's line, also through simulate or a path follower)."""
    frame: FrameType | None = sys._getframe(1)  # the warning's caller: stacklevel 1
    level = 1
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE):
        frame, level = frame.f_back, level + 1
    return level


assert layout.OK == 0  # the fast path of SingularityConsistentSolver.solve tests "not status"


class _PaperSolver(ABC):
    """Parameters shared by the paper's solvers, the applied scale b = elbow_sign b_z, the
    path-factor rule's radial ratio, the joint-limit post-processing and the elbow branch.

    The elbow branch is physical (:meth:`SRSArm.elbow_branch`): +1 when the robot's joint 4 is
    bent in its positive direction from the stretched arm, so it does not depend on how the
    :class:`SRSArm` was built. With ``elbow_sign=None`` (the default) the solver follows the
    command forwards on the branch of the first configuration it sees after construction or
    :meth:`start` (``simulate`` and ``PathFollower.run`` call :meth:`start` with their initial
    configuration); an explicit +1 / -1 fixes it.
    """

    _widths: tuple[int, ...] = (7,)  # the lengths of q it takes
    arm: SRSArm
    rule: str
    n: int
    regularization: Regularization
    limits: LimitPolicy | None
    backend: str
    _parameters: np.ndarray

    def __init__(
        self,
        arm: SRSArm,
        rule: str,
        n: int,
        elbow_sign: int | None,
        regularization: Regularization,
        limits: LimitPolicy | None,
        backend: str,
    ) -> None:
        check_arm(arm)
        if not isinstance(rule, str) or rule not in RULES:
            raise InvalidParameterError("rule", rule, f"must be one of {RULES}")
        if elbow_sign is not None and (
            isinstance(elbow_sign, bool)
            or not isinstance(elbow_sign, numbers.Integral)
            or elbow_sign not in (1, -1)
        ):
            raise InvalidParameterError(
                "elbow_sign", elbow_sign, "must be +1, -1 or None (the start's branch)"
            )
        if not isinstance(regularization, Regularization):
            raise InvalidParameterError(
                "regularization", regularization, "must be an srsik.Regularization"
            )
        if limits is not None and not isinstance(limits, LimitPolicy):
            raise InvalidParameterError("limits", limits, "must be an srsik.LimitPolicy or None")
        self.arm = arm
        self.rule = rule
        self.n = check_region_order(n)
        self.regularization = regularization
        self.limits = limits
        self.backend = compiled.resolve_backend(backend)
        self._requested_branch = None if elbow_sign is None else int(elbow_sign)
        # The compiled step's read-only parameters (srsik._kernels.layout), one array per model
        # sign of S4 on the followed branch; self._parameters is the one in use.
        self._joint4_sign = arm.joint_signs[3]
        self._parameter_sets = {
            sign: compiled.step_parameters(
                arm,
                rule=rule,
                n=self.n,
                elbow_sign=sign,
                regularization=regularization,
                limits=limits,
            )
            for sign in (1, -1)
        }
        self._branch: int | None = None
        # The reversal report: the side of the boundary (sigma S4: > 0 on the followed branch)
        # of the last configuration solved at (NaN: none since the start), and whether being
        # on the other side is explained by a passage through the boundary.
        self._last_side = math.nan
        self._explained = False
        self._warned = self._batch_warned = False
        self._passage_band = max(region_threshold(self.n), PASSAGE_BAND)
        self._set_branch(self._requested_branch)

    # ------------------------------------------------------------------ the elbow branch
    @property
    def elbow_sign(self) -> int | None:
        """The physical elbow branch (+1 / -1, :meth:`SRSArm.elbow_branch`) on which the
        command is followed forwards; None until the first configuration is seen when the
        solver follows the start's branch."""
        return self._branch

    @property
    def follows_start(self) -> bool:
        """True when the branch is taken from the start (``elbow_sign=None``)."""
        return self._requested_branch is None

    @property
    def _model_sign(self) -> int:
        """The sign of the model's S4 on the followed branch (+1 while none is chosen)."""
        branch = 1 if self._branch is None else self._branch
        return branch * self._joint4_sign

    def _set_branch(self, branch: int | None) -> None:
        self._branch = branch
        self._parameters = self._parameter_sets[self._model_sign]
        self._side_sign = float(self._model_sign)

    def start(self, q: ArrayLike | None = None) -> None:
        """Begin a new motion (at ``q``, the robot's joint angles, if given).

        A solver built with ``elbow_sign=None`` forgets its branch and takes the one ``q`` is
        on (or, without ``q``, that of the next configuration it solves at); an explicit
        elbow_sign is kept. The reversal report (:attr:`Solution.unexpected_reversal`) starts
        afresh.
        """
        self._last_side, self._explained, self._warned = math.nan, False, False
        self._batch_warned = False
        if self._requested_branch is not None:
            return
        self._set_branch(None)
        if q is not None:
            self._take_branch(as_vector(q, "q", self._widths))

    def _after_passage(self) -> None:
        """The arm comes to this solver across the boundary (a path follower hands a motion
        over after a tangent window): being on the other side is explained by that passage."""
        self._last_side, self._explained = -math.inf, True

    def _from_start(self, q: ArrayLike, solve: Callable[[], Solution]) -> Solution:
        """``solve()``, with the branch of ``q`` taken first when none is chosen yet; a call
        that raises chooses none."""
        if self._branch is not None or self.rule == "path_factor":
            return solve()
        self._take_branch(as_vector(q, "q", self._widths))
        try:
            return solve()
        except Exception:
            self._set_branch(None)
            raise

    def _take_branch(self, q: np.ndarray) -> None:
        """Follow the branch of the validated robot angles ``q``; none on the boundary itself
        (S4 = 0 exactly), where the next configuration off it decides."""
        branch = self.arm.elbow_branch(q)
        if branch:
            self._set_branch(branch)

    def _observe(self, solution: Solution) -> Solution:
        """Report a motion against the command that no boundary passage explains.

        The arm is on the other side of the boundary (sigma S4 < 0) either after a passage, a
        continuous motion through S4 = 0 (the paper's reflection follows), or without one: it
        started there, or jumped there between two solves. A change of side counts as a
        passage when the configurations just before and just after it are within
        |S4| <= max(eps, PASSAGE_BAND) of the boundary."""
        side = solution.measures.s4 * self._side_sign
        last, self._last_side = self._last_side, side
        if side >= 0.0:  # on the followed branch or on the boundary: moves forwards
            return solution
        if last >= 0.0:  # just changed side: through the boundary region, or a jump
            self._explained = max(last, -side) <= self._passage_band
        elif last != last:  # NaN: the first configuration since the start
            self._explained = False
        if solution.scale < 0.0 and not self._explained:
            solution._unexpected_reversal = True
            if not self._warned:
                self._warned = True
                branch = -self._model_sign * self._joint4_sign
                how = "started" if last != last else "is"
                warnings.warn(
                    f"{self.name}: the arm moves against the command (scale "
                    f"{solution.scale:+.3g}) without having passed the elbow boundary: it "
                    f"{how} on elbow branch {branch:+d} and the solver follows {-branch:+d} "
                    "forwards; call solver.start(q) when a new motion begins, or leave "
                    "elbow_sign=None to follow the start's branch",
                    ReversalWarning,
                    stacklevel=_user_stacklevel(),
                )
        return solution

    def scale(self, q4: float) -> tuple[float, float]:
        """(b, b / S4) at model elbow angle ``q4`` (radians): the SC rule's scale and its
        ratio to S4."""
        q4 = as_scalar(q4, "q4")
        return self._scale(np.sin(q4), np.cos(q4))

    def _scale(self, s4: float, c4: float, sign: int | None = None) -> tuple[float, float]:
        b_z, b_z_over_s4 = sc_factors(float(s4), float(c4), self.n)
        sign = self._model_sign if sign is None else sign
        return sign * b_z, sign * b_z_over_s4

    def _path_ratio(
        self, radial_velocity_over_s4: float | None, argument: str = "radial_velocity_over_s4"
    ) -> float | None:
        """The path-factor rule's ratio (required there, refused otherwise); errors name
        ``argument``."""
        if self.rule == "path_factor":
            if radial_velocity_over_s4 is None:
                raise InvalidInputError(argument, "required by the path-factor rule (eqs. 24-25)")
            return as_scalar(radial_velocity_over_s4, argument)
        if radial_velocity_over_s4 is not None:
            raise InvalidInputError(argument, "only used by the path-factor rule")
        return None

    def _suffix(self) -> str:
        if self.rule == "path_factor":
            return "path factor"
        branch = (
            "" if self._requested_branch is None else f", elbow_sign={self._requested_branch:+d}"
        )
        return f"SC (n={self.n}{branch})"

    @property
    @abstractmethod
    def name(self) -> str:
        """Short human-readable name, used in tables and plots."""

    def _limited(
        self,
        state: ArmState,
        qdot: np.ndarray,
        null_model: np.ndarray,
        policy: LimitPolicy | None | bool = True,
    ) -> tuple[np.ndarray, LimitStatus]:
        """Joint rates within the limits of ``policy`` (True: the solver's own)."""
        limits = self.limits if policy is True else policy
        if not isinstance(limits, LimitPolicy):
            return qdot, LimitStatus()
        null = self.arm.rates_from_model(null_model)
        return apply_limits(self.arm, state.q, qdot, null, limits)

    def _solution(
        self,
        state: ArmState,
        qdot: np.ndarray,
        scale: float,
        command: np.ndarray,
        regularized: tuple[str, ...],
        limits: LimitStatus,
        wrist_sigma_min: float | None = None,
    ) -> Solution:
        if limits.recovering:  # only joints outside their limits move: not the command
            regularized = (*regularized, "limits_recovery")
        return Solution(
            qdot=qdot,
            scale=scale * limits.velocity_scale,
            command=command,
            measures=SingularityMeasures.from_state(state),
            method=self.name,
            arm=self.arm,
            q=state.q,
            regularized=regularized,
            wrist_sigma_min=wrist_sigma_min,
            limits=limits,
        )

    def _state(self, q: ArrayLike, lengths: tuple[int, ...]) -> ArmState:
        state = arm_state(self.arm, q, lengths=lengths)
        check_self_motion_defined(state)
        return state


class SingularityConsistentSolver(_PaperSolver):
    """The complete scheme of the paper (eqs. 21-23), 7 joints, for a flange twist.

    Args:
        arm: The arm model.
        n: Order of the SC region (eq. 17), an integer in [1, 8]; the region is |S4| <=
            sin(pi / 2^(n+1)). Rates near S4 = 0 grow as 2^n
            (``srsik.method.scaling.MAX_REGION_ORDER``).
        elbow_sign: The elbow branch on which the command is followed forwards, physical
            (:meth:`SRSArm.elbow_branch`: +1 when the robot's joint 4 is bent positively from
            the stretched arm). None (default): the branch the arm is on at the start (the
            first configuration solved at, or :meth:`start`), so the first motion goes
            forwards. The applied scale is b_z(q4) signed for this branch: 1 away from the
            singular region on it, -1 on the other (motion reflected once the elbow has passed
            the boundary; a reversal without a passage is reported by
            :attr:`Solution.unexpected_reversal` and a :class:`ReversalWarning`).
        regularization: Thresholds of the bounded inverses near the decomposition's
            rank losses (``docs/derivation.md`` section 9).
        rule: ``"singularity_consistent"`` (default) or ``"path_factor"`` (see the module).
        limits: How to respect the arm's joint limits (default policy), or None to ignore them.
        backend: ``"auto"`` (compiled with numba when it is installed), ``"compiled"`` or
            ``"numpy"`` (the reference implementation). Both give the same results to ~1e-12.
        arm_angle_self_motion_speed: The largest joint-space speed (rad/s, > 0) of the
            self-motion :meth:`solve` chooses for an ``arm_angle_rate``; where more would be
            needed (near S4 = 0, S2 = 0 or the wrist on the joint-1 axis line, where psi is
            ill-conditioned) the self-motion stays at this speed and
            :attr:`Solution.arm_angle_rate` reports the smaller rate achieved.
    """

    def __init__(
        self,
        arm: SRSArm,
        n: int = 2,
        elbow_sign: int | None = None,
        regularization: Regularization = DEFAULT_REGULARIZATION,
        rule: str = "singularity_consistent",
        limits: LimitPolicy | None = DEFAULT_LIMIT_POLICY,
        backend: str = "auto",
        *,
        arm_angle_self_motion_speed: float = ARM_ANGLE_SELF_MOTION_SPEED,
    ) -> None:
        self.arm_angle_self_motion_speed = check_real(
            arm_angle_self_motion_speed, "arm_angle_self_motion_speed", minimum=0.0, unit=" rad/s"
        )
        # The arm-angle rate's parameter sets (built on first use): without limits (the exact
        # rates) and with the limits but no avoidance self-motion (the requested rate owns it).
        self._arm_angle_sets: dict[tuple[str, int], np.ndarray] = {}
        self._step: Callable[..., int] | None = None
        self._fast_step: Callable[..., int] | None = None  # the SC rule's, once a branch is set
        super().__init__(arm, rule, n, elbow_sign, regularization, limits, backend)
        self._name = f"srsik {self._suffix()}"
        self._batch_parameter_sets = {
            sign: compiled.batch_parameters(parameters)
            for sign, parameters in self._parameter_sets.items()
        }

    @property
    def name(self) -> str:
        return self._name

    def flange_pose_function(self) -> Callable[[np.ndarray], np.ndarray]:
        """q (7,) -> the flange (TCP) pose (4, 4), world frame, unchecked, on this backend."""
        return compiled.flange_pose_function(self.arm, self.backend)

    def after_passage(self) -> None:
        """The arm comes to this solver across the boundary: a reversal is explained."""
        self._after_passage()

    def _load_step(self) -> Callable[..., int]:
        """The compiled step (imports numba on first use); for the SC rule also the short path
        of :meth:`solve`, taken once the branch is known."""
        self._step = compiled.load().solve_step
        self._update_fast_step()
        return self._step

    def _update_fast_step(self) -> None:
        fast = self._branch is not None and self.rule != "path_factor"
        self._fast_step = self._step if fast else None

    def _set_branch(self, branch: int | None) -> None:
        super()._set_branch(branch)
        self._update_fast_step()

    def solve(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        *,
        self_motion_rate: float = 0.0,
        radial_velocity_over_s4: float | None = None,
        arm_angle_rate: float | None = None,
    ) -> Solution:
        """Joint rates that move the flange with the twist ``scale * twist``.

        Args:
            q: The robot's joint angles, (7,), radians.
            twist: Flange [v; omega] in the world frame, (6,), m/s and rad/s; with a tool
                (``SRSArm.with_tool``) the TCP's, v the velocity of the TCP point.
            self_motion_rate: Extra joint-space speed (rad/s) along the arm's unit self-motion
                (elbow swivel about the shoulder-wrist line); it does not move the flange.
            radial_velocity_over_s4: Path-factor rule only (required there): the path's radial
                wrist speed divided by S4, m/s; it replaces the radial part of the wrist
                velocity (``Solution.command`` shows the twist actually followed).
            arm_angle_rate: The arm angle's rate d psi / dt (rad/s, :mod:`srsik.model.arm_angle`)
                to achieve with the self-motion, the flange still moving with ``scale * twist``
                (``docs/derivation.md``, section "The arm angle at the velocity level"). It is
                not multiplied by the SC scale b (a self-motion is not part of the flange
                command), but the velocity limits' kappa slows it with the rest of the motion;
                the self-motion is at most ``arm_angle_self_motion_speed`` and fades out where
                it cannot turn the elbow (S2, S6 -> 0) and near the joint-1 axis line (where
                psi turns without the elbow); the limits' avoidance self-motion is off (the
                request owns the self-motion) and the position and rate bounds win.
                :attr:`Solution.arm_angle_rate` is the rate achieved, J_psi . qdot.

        Raises:
            InvalidParameterError: ``arm_angle_rate`` not a finite real number, or given
                together with a nonzero ``self_motion_rate``.
            InvalidInputError: bad shape, dtype or non-finite values of the arguments; with
                ``arm_angle_rate``, a ``q`` where psi is undefined (the elbow straight or
                folded, the wrist centre at the shoulder or on the joint-1 axis line).
            UnsupportedConfigurationError: ``q`` is on the north pole or the internal
                shoulder singularity, where n_sm = 0 and the decomposition is undefined.
            JointLimitError: a joint of ``q`` is outside its position limits (with limits on
                and ``LimitPolicy.outside == "raise"``).
        """
        if arm_angle_rate is not None:
            return self._solve_arm_angle(
                q, twist, self_motion_rate, radial_velocity_over_s4, arm_angle_rate
            )
        step = self._fast_step
        if step is not None and radial_velocity_over_s4 is None and type(self_motion_rate) is float:
            # The common call, kept short (a 1 kHz loop calls it): SC rule, float64 vectors.
            results = _empty(_OUTPUT_SIZE)
            try:
                status = step(q, twist, self_motion_rate, 0.0, self._parameters, results)
            except Exception:  # no matching compiled signature (a list, ints, an ndarray
                status = -1  # subclass...): the general path converts and checks
            if not status:  # layout.OK
                side = results[_S4] * self._side_sign
                if side >= 0.0:  # on the followed branch: nothing to report (the usual case)
                    self._last_side = side
                    return CompiledSolution(results, self)
                return self._observe(CompiledSolution(results, self))
        return self._solve(q, twist, self_motion_rate, radial_velocity_over_s4)

    def _solve(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
    ) -> Solution:
        """:meth:`solve` for any input: converted and checked, compiled where possible."""
        return self._from_start(
            q, lambda: self._solve_checked(q, twist, self_motion_rate, radial_velocity_over_s4)
        )

    def _solve_checked(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
    ) -> Solution:
        if self.backend == "compiled":
            step = self._step or self._load_step()
            if self.rule == "path_factor" or radial_velocity_over_s4 is not None:
                ratio = self._path_ratio(radial_velocity_over_s4)
            else:
                ratio = 0.0
            self_motion_rate = as_scalar(self_motion_rate, "self_motion_rate")
            q, twist = as_vector(q, "q", (7,)), as_vector(twist, "twist", (6,))
            results = np.empty(layout.OUTPUT_SIZE)
            status = step(q, twist, self_motion_rate, ratio, self._parameters, results)
            if status == layout.OK:
                return self._observed(CompiledSolution(results, self))
            # Non-finite input or an unsupported configuration: the reference raises the error.
        return self._observed(
            self._solve_reference(q, twist, self_motion_rate, radial_velocity_over_s4)
        )

    # ------------------------------------------------------------------ the arm-angle rate
    def _solve_arm_angle(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
        arm_angle_rate: object,
    ) -> Solution:
        """:meth:`solve` with ``arm_angle_rate``: the arguments checked, the branch taken."""
        rate = check_real(arm_angle_rate, "arm_angle_rate", minimum=-math.inf, unit=" rad/s")
        if as_scalar(self_motion_rate, "self_motion_rate") != 0.0:
            raise InvalidParameterError(
                "arm_angle_rate",
                arm_angle_rate,
                "cannot be combined with a nonzero self_motion_rate (both choose the self-motion)",
            )
        return self._from_start(
            q,
            lambda: self._observed(
                self._arm_angle_checked(q, twist, rate, radial_velocity_over_s4)
            ),
        )

    def _arm_angle_parameters(self, kind: str) -> np.ndarray:
        """The compiled step's parameters of the followed branch: ``"free"`` without limits,
        ``"held"`` with the limits but no avoidance self-motion."""
        key = (kind, self._model_sign)
        parameters = self._arm_angle_sets.get(key)
        if parameters is None:
            parameters = compiled.step_parameters(
                self.arm,
                rule=self.rule,
                n=self.n,
                elbow_sign=self._model_sign,
                regularization=self.regularization,
                limits=None if kind == "free" else self._held_limits(),
            )
            self._arm_angle_sets[key] = parameters
        return parameters

    def _held_limits(self) -> LimitPolicy | None:
        """The limit policy with an arm-angle rate: the same bounds, no avoidance self-motion."""
        if self.limits is None:
            return None
        return dataclasses.replace(self.limits, self_motion_gain=0.0)

    def _arm_angle_self_motion(
        self, gradient: np.ndarray, task: np.ndarray, null: np.ndarray, rate: float, weight: float
    ) -> float:
        """The self-motion speed mu (rad/s) along the unit null vector ``null`` (robot
        convention) that gives J_psi . (task + mu null) = ``rate`` where the swivel gain
        J_psi . n is at least ARM_ANGLE_SWIVEL_THRESHOLD, faded by its bounded reciprocal
        below it (zero at a zero gain), times ``weight`` (the fade near the joint-1 axis line),
        and bounded by arm_angle_self_motion_speed."""
        gain = float(gradient @ null)  # d psi / d mu: the swivel rate, >= 0 (derivation)
        needed = rate - float(gradient @ task)
        inverse, _ = filtered_reciprocal(gain, ARM_ANGLE_SWIVEL_THRESHOLD)
        mu = weight * needed * inverse
        bound = self.arm_angle_self_motion_speed
        return min(max(mu, -bound), bound)

    def _arm_angle_weight(self, q: np.ndarray) -> float:
        """1 away from the joint-1 axis line, 0 near it (ARM_ANGLE_AXIS_FADE), C1 between."""
        low, high = ARM_ANGLE_AXIS_FADE
        x = min(max((reference_plane_sine(self.arm, q) - low) / (high - low), 0.0), 1.0)
        return x * x * (3.0 - 2.0 * x)

    def _arm_angle_checked(
        self, q: ArrayLike, twist: ArrayLike, rate: float, radial_velocity_over_s4: float | None
    ) -> Solution:
        q, twist = as_vector(q, "q", (7,)), as_vector(twist, "twist", (6,))
        if self.rule == "path_factor" or radial_velocity_over_s4 is not None:
            ratio = self._path_ratio(radial_velocity_over_s4)
        else:
            ratio = None
        gradient = arm_angle_jacobian(self.arm, q)  # InvalidInputError where psi is undefined
        weight = self._arm_angle_weight(q)
        if self.backend == "compiled":
            step = self._step or self._load_step()
            free, held = self._arm_angle_parameters("free"), self._arm_angle_parameters("held")
            path_ratio = 0.0 if ratio is None else ratio
            exact, null = np.empty(layout.OUTPUT_SIZE), np.empty(layout.OUTPUT_SIZE)
            if (
                step(q, twist, 0.0, path_ratio, free, exact) == layout.OK
                and step(q, np.zeros(6), 1.0, 0.0, free, null) == layout.OK
            ):
                mu = self._arm_angle_self_motion(gradient, exact[:7], null[:7], rate, weight)
                results = np.empty(layout.OUTPUT_SIZE)
                if step(q, twist, mu, path_ratio, held, results) == layout.OK:
                    solution = CompiledSolution(results, self)
                    solution._arm_angle_rate = float(gradient @ results[:7])
                    return solution
            # An unsupported configuration or one outside the limits: the reference decides.
        return self._solve_reference(
            q, twist, 0.0, radial_velocity_over_s4, arm_angle=(gradient, rate, weight)
        )

    def _observed(self, solution: Solution) -> Solution:
        if self.rule != "path_factor":
            return self._observe(solution)
        return solution

    def solve_batch(
        self,
        q: ArrayLike,
        twists: ArrayLike,
        *,
        self_motion_rates: ArrayLike = 0.0,
        radial_velocities_over_s4: ArrayLike | None = None,
        threads: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`solve` for many configurations at once (workspace studies, sampling).

        Row i of the result is ``solve(q[i], twists[i], ...)``'s ``qdot`` and ``scale``, bit
        for bit whatever the thread count. The compiled backend runs small batches on the
        calling thread and larger ones on the cores other processes leave free
        (:func:`srsik._kernels.batch_threads`); the numpy backend runs on the calling thread.

        Args:
            q: Robot joint angles, (N, 7), radians.
            twists: Flange twists [v; omega], (N, 6), world frame, or one (6,) for every row.
            self_motion_rates: rad/s, a scalar or (N,).
            radial_velocities_over_s4: Path-factor rule only (required there), m/s, a scalar
                or (N,).
            threads: None (automatic) or the number of numba threads of the compiled
                backend, 1 to ``NUMBA_NUM_THREADS`` (1: the calling thread only).

        Returns:
            (qdot, scale): (N, 7) joint rates in rad/s and the (N,) applied scales.

        Raises:
            InvalidParameterError: ``threads`` not None nor an integer in that range.
            InvalidInputError: bad shapes or non-finite entries (named by their first row).
            UnsupportedConfigurationError: a row on the north pole or the internal shoulder
                singularity (the message names the row).
            JointLimitError: a row outside the position limits (its argument is ``q[row]``).
        """
        compiled_backend = self.backend == "compiled"
        compiled.check_threads(threads)
        q, twists, rates, ratios = self._batch_inputs(
            q, twists, self_motion_rates, radial_velocities_over_s4, finite=not compiled_backend
        )
        signs = self._row_signs(q)
        qdot, scale = np.empty((q.shape[0], 7)), np.empty(q.shape[0])
        rows: Iterable[int] = range(q.shape[0])
        if compiled_backend:
            rows = self._compiled_batch(q, twists, rates, ratios, signs, threads, qdot, scale)
        # The reference decides every row the kernel did not solve: it raises (naming the first
        # such row), or solves a row refused only by round-off at a tolerance.
        for row in rows:
            qdot[row], scale[row] = self._reference_row(
                row, q, twists, rates, ratios, signs, check=compiled_backend
            )
        return self._checked_batch(q, qdot, scale, signs)

    def _batch_inputs(
        self,
        q: ArrayLike,
        twists: ArrayLike,
        self_motion_rates: ArrayLike,
        radial_velocities_over_s4: ArrayLike | None,
        finite: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`solve_batch`'s inputs checked: q (N, 7), twists (N, 6), self-motion rates and
        radial ratios (N,) (zeros for the SC rule); ``finite``: check the entries here (the
        kernel checks its rows itself)."""
        q = as_rows(q, "q", 7, finite=finite)
        count = q.shape[0]
        twists = as_rows(twists, "twists", 6, count, finite=finite)
        rates = as_values(self_motion_rates, "self_motion_rates", count)
        path_factor = self.rule == "path_factor"
        if path_factor == (radial_velocities_over_s4 is None):
            # Raises the matching error.
            self._path_ratio(None if path_factor else 0.0, "radial_velocities_over_s4")
        ratios = as_values(
            0.0 if radial_velocities_over_s4 is None else radial_velocities_over_s4,
            "radial_velocities_over_s4",
            count,
        )
        return q, twists, rates, ratios

    def _compiled_batch(
        self,
        q: np.ndarray,
        twists: np.ndarray,
        rates: np.ndarray,
        ratios: np.ndarray,
        signs: np.ndarray,
        threads: int | None,
        qdot: np.ndarray,
        scale: np.ndarray,
    ) -> Iterable[int]:
        """Fill qdot (N, 7) and scale (N,) with the kernel, one call per elbow branch; the rows
        it did not solve (to be decided by the reference)."""
        status = np.empty(q.shape[0], dtype=np.int64)
        for sign in np.unique(signs):
            mine = signs == sign
            part = slice(None) if mine.all() else np.flatnonzero(mine)  # views, or copies
            outputs = qdot[part], scale[part], status[part]
            inputs = q[part], twists[part], rates[part], ratios[part]
            parameters = self._batch_parameter_sets[int(sign)]
            threads_ = compiled.batch_threads(outputs[1].size, threads)
            compiled.run_batch(*inputs, parameters, *outputs, threads_)
            if not isinstance(part, slice):
                qdot[part], scale[part], status[part] = outputs
        return (int(row) for row in np.flatnonzero(status != layout.OK))

    def _reference_row(
        self,
        row: int,
        q: np.ndarray,
        twists: np.ndarray,
        rates: np.ndarray,
        ratios: np.ndarray,
        signs: np.ndarray,
        check: bool,
    ) -> tuple[np.ndarray, float]:
        """Row ``row`` of the batch by the numpy reference: (qdot (7,), scale); errors name the
        row. ``check``: check the row's entries first (the kernel's rows were not)."""
        if check:
            as_vector(q[row], f"q[{row}]", (7,))
            as_vector(twists[row], f"twists[{row}]", (6,))
        try:
            solution = self._solve_reference(
                q[row],
                twists[row],
                float(rates[row]),
                float(ratios[row]) if self.rule == "path_factor" else None,
                model_sign=int(signs[row]),
            )
        except UnsupportedConfigurationError as error:
            kind, configuration, detail = error._arguments
            raise UnsupportedConfigurationError(
                kind, configuration, f"row {row}: {detail}"
            ) from None
        except JointLimitError as error:
            _, *values = error._arguments
            raise JointLimitError(f"q[{row}]", *values) from None
        return solution.qdot, solution.scale

    def _row_signs(self, q: np.ndarray) -> np.ndarray:
        """The model sign of S4 on the branch each row follows: its own with
        ``elbow_sign=None`` (every row is a start; +1 physical on the boundary), else the
        solver's."""
        if self.rule == "path_factor" or not self.follows_start:
            return np.full(q.shape[0], self._model_sign)
        s4 = self._row_s4(q)
        return np.where(s4 < 0.0, -1, np.where(s4 > 0.0, 1, self._joint4_sign))

    def _row_s4(self, q: np.ndarray) -> np.ndarray:
        """Model S4 of rows of robot angles (N, 7)."""
        return np.sin(q[:, 3] * self._joint4_sign + self.arm.joint_offsets[3])

    def _checked_batch(
        self, q: np.ndarray, qdot: np.ndarray, scale: np.ndarray, signs: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Warn (once per solver start) when rows move against the command off their branch."""
        if self.rule == "path_factor" or self.follows_start or self._batch_warned or not q.shape[0]:
            return qdot, scale
        s4 = self._row_s4(q)
        against = int(np.count_nonzero((scale < 0.0) & (s4 * signs < 0.0)))
        if against:
            self._batch_warned = True
            warnings.warn(
                f"{self.name}: {against} of {q.shape[0]} rows move against their command "
                f"(scale < 0): they are on elbow branch {-self._branch:+d} "  # type: ignore[operator]
                f"and elbow_sign is {self._branch:+d}; leave elbow_sign=None to follow each "
                "row's own branch",
                ReversalWarning,
                stacklevel=_user_stacklevel(),
            )
        return qdot, scale

    def _solve_reference(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
        model_sign: int | None = None,
        arm_angle: tuple[np.ndarray, float, float] | None = None,
    ) -> Solution:
        """The numpy implementation of :meth:`solve` (the reference); ``model_sign`` replaces
        the followed branch's model sign of S4 (a batch row's own); ``arm_angle``: (J_psi (7,),
        the requested d psi / dt) chooses the self-motion instead of ``self_motion_rate``."""
        state = self._state(q, (7,))
        twist = as_vector(twist, "twist", (6,))
        self_motion_rate = as_scalar(self_motion_rate, "self_motion_rate")
        ratio = self._path_ratio(radial_velocity_over_s4)
        model_twist = self.arm.vector_to_model(twist)
        assert state.flange_rotation is not None
        lever = self.arm.tool_lever(state.flange_rotation)
        if lever is not None:  # the flange twist of the TCP twist: v_f = v - omega x lever
            model_twist = np.concatenate(
                [model_twist[:3] - np.cross(model_twist[3:], lever), model_twist[3:]]
            )
        if ratio is None:
            b, b_over_s4 = self._scale(state.sin[3], state.cos[3], model_sign)
        else:
            b, b_over_s4 = 1.0, 0.0
            model_twist, twist = self._followed_twist(state, model_twist, ratio, lever)
        rates = complete_solution(
            state,
            model_twist,
            scale=b,
            scale_over_s4=b_over_s4,
            self_motion_rate=self_motion_rate,
            regularization=self.regularization,
            radial_velocity_over_s4=ratio,
        )
        task = self.arm.rates_from_model(rates.qdot)
        if arm_angle is None:
            qdot, limits = self._limited(state, task, rates.null_vector)
            return self._solution(
                state, qdot, b, twist, rates.regularized, limits, rates.wrist_sigma_min
            )
        gradient, rate, weight = arm_angle
        null = self.arm.rates_from_model(rates.null_vector)
        task = task + self._arm_angle_self_motion(gradient, task, null, rate, weight) * null
        qdot, limits = self._limited(state, task, rates.null_vector, self._held_limits())
        solution = self._solution(
            state, qdot, b, twist, rates.regularized, limits, rates.wrist_sigma_min
        )
        solution._arm_angle_rate = float(gradient @ qdot)
        return solution

    def _followed_twist(
        self,
        state: ArmState,
        model_twist: np.ndarray,
        ratio: float,
        tool_lever: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The twist the path-factor rule follows: the wrist's radial speed is S4 * ratio.

        Returns the flange twist in the model base frame and, in the world frame, the twist of
        the TCP (at ``tool_lever`` = p_tcp - p_f, model base frame, from the flange).
        """
        assert state.flange_position is not None
        velocity, angular = model_twist[:3], model_twist[3:]
        lever = state.flange_position - state.wrist_center
        e_z = state.singular_direction
        wrist_velocity = velocity - np.cross(angular, lever)
        correction = (state.sin[3] * ratio - wrist_velocity @ e_z) * e_z
        followed = np.concatenate([velocity + correction, angular])
        if tool_lever is None:
            world = self.arm.vector_from_model(followed)
        else:
            tcp_velocity = followed[:3] + np.cross(angular, tool_lever)
            world = self.arm.vector_from_model(np.concatenate([tcp_velocity, angular]))
        world.flags.writeable = False
        return followed, world


class PositioningSolver(_PaperSolver):
    """The positioning subchain alone (joints 1-4) driven by a wrist-centre velocity.

    Args:
        arm: The arm model.
        rule: ``"singularity_consistent"`` (eq. 23 restricted to joints 1-4: b = elbow_sign
            b_z scales the whole wrist velocity) or ``"path_factor"`` (section V.B: b = 1, the
            path passes its radial speed divided by S4, eqs. 24-25).
        n, elbow_sign, regularization: as for :class:`SingularityConsistentSolver` (n and
            elbow_sign are unused by the path-factor rule).
        limits: How to respect the limits of joints 1-4, or None to ignore them.
        backend: as for :class:`SingularityConsistentSolver`.
    """

    RULES = RULES
    _widths = (4, 7)

    def __init__(
        self,
        arm: SRSArm,
        rule: str = "singularity_consistent",
        n: int = 2,
        elbow_sign: int | None = None,
        regularization: Regularization = DEFAULT_REGULARIZATION,
        limits: LimitPolicy | None = DEFAULT_LIMIT_POLICY,
        backend: str = "auto",
    ) -> None:
        super().__init__(arm, rule, n, elbow_sign, regularization, limits, backend)

    @property
    def name(self) -> str:
        if self.rule == "path_factor":
            return "srsik path factor (positioning)"
        return f"srsik SC (positioning, n={self.n})"

    def solve(
        self,
        q: ArrayLike,
        wrist_velocity: ArrayLike,
        *,
        radial_velocity_over_s4: float | None = None,
        self_motion_coefficient: float = 0.0,
    ) -> Solution:
        """Joint rates for the wrist-centre velocity ``wrist_velocity`` (world, (3,), m/s).

        Args:
            q: The robot's joints 1-4 (4,) or all seven (7,), radians; the returned ``qdot``
                has the same length (zeros for joints 5-7).
            wrist_velocity: wrist-centre velocity in the world frame, (3,), m/s. With the
                path-factor rule only its components tangential to the shoulder-wrist sphere
                are used.
            radial_velocity_over_s4: path-factor rule only (required there): the path's radial
                wrist speed W p_z divided by S4, m/s, finite at the boundary (eqs. 24-25).
            self_motion_coefficient: b_sm of eq. (19), multiplies n_sm (1/m); pure self-motion.

        Raises:
            InvalidInputError: bad inputs, or a missing / superfluous radial_velocity_over_s4.
            UnsupportedConfigurationError: on the north pole or internal shoulder singularity.
            JointLimitError: a joint of ``q`` is outside its position limits (with limits on
                and ``LimitPolicy.outside == "raise"``).
        """
        if self.rule == "path_factor":
            return self._solve_any(
                q, wrist_velocity, radial_velocity_over_s4, self_motion_coefficient
            )
        solution = self._from_start(
            q,
            lambda: self._solve_any(
                q, wrist_velocity, radial_velocity_over_s4, self_motion_coefficient
            ),
        )
        return self._observe(solution)

    def _solve_any(
        self,
        q: ArrayLike,
        wrist_velocity: ArrayLike,
        radial_velocity_over_s4: float | None,
        self_motion_coefficient: float,
    ) -> Solution:
        if self.backend == "compiled":
            solution = self._solve_compiled(
                q, wrist_velocity, radial_velocity_over_s4, self_motion_coefficient
            )
            if solution is not None:
                return solution
        return self._solve_reference(
            q, wrist_velocity, radial_velocity_over_s4, self_motion_coefficient
        )

    def _solve_compiled(
        self,
        q: ArrayLike,
        wrist_velocity: ArrayLike,
        radial_velocity_over_s4: float | None,
        self_motion_coefficient: float,
    ) -> Solution | None:
        """The compiled step's Solution, or None where the reference must decide (it raises)."""
        # In the reference's order, so that the same input gives the same error.
        q, velocity = as_vector(q, "q", (4, 7)), as_vector(wrist_velocity, "wrist_velocity", (3,))
        b_sm = as_scalar(self_motion_coefficient, "self_motion_coefficient")
        ratio = self._path_ratio(radial_velocity_over_s4)
        results = np.empty(layout.OUTPUT_SIZE)
        step = compiled.load().positioning_step
        status = step(q, velocity, 0.0 if ratio is None else ratio, b_sm, self._parameters, results)
        if status != layout.OK:
            return None
        return CompiledPositioningSolution(results, self, q.shape[0])

    def _solve_reference(
        self,
        q: ArrayLike,
        wrist_velocity: ArrayLike,
        radial_velocity_over_s4: float | None,
        self_motion_coefficient: float,
    ) -> Solution:
        state = self._state(q, (4, 7))
        velocity = as_vector(wrist_velocity, "wrist_velocity", (3,))
        b_sm = as_scalar(self_motion_coefficient, "self_motion_coefficient")
        ratio = self._path_ratio(radial_velocity_over_s4)
        velocity_w = state.wrist_frame.T @ self.arm.vector_to_model(velocity)
        if ratio is not None:
            b, radial_over_s4 = 1.0, ratio
            # The command actually followed: the radial part is S4 times the path's ratio.
            velocity_w = np.array([velocity_w[0], velocity_w[1], state.sin[3] * ratio])
            velocity = self.arm.vector_from_model(state.wrist_frame @ velocity_w)
            velocity.flags.writeable = False
        else:
            b, b_over_s4 = self._scale(state.sin[3], state.cos[3])
            radial_over_s4 = b_over_s4 * velocity_w[2]
        rates = positioning_solution(
            state,
            velocity_w,
            radial_rate_over_s4=radial_over_s4,
            scale=b,
            self_motion_coefficient=b_sm,
            regularization=self.regularization,
        )
        null_model = np.zeros_like(state.q)
        null_model[:4] = state.self_motion / state.self_motion_norm
        task = np.zeros_like(state.q)
        task[:4] = self.arm.rates_from_model(rates.qdot)
        qdot, limits = self._limited(state, task, null_model)
        return self._solution(state, qdot, b, velocity, rates.regularized, limits)
