"""The paper's solvers: the complete SC scheme (eq. 23) and the positioning-only modes.

Which rule for which experiment (ERRATA item 10, ``docs/derivation.md`` section 10):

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
joint limits (``srsik.limits``): velocity limits by scaling the whole motion, position limits
by the arm's self-motion and rate bounds, so the direction stays exact.
"""

from __future__ import annotations

import numbers
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable

import numpy as np
from numpy.typing import ArrayLike

from srsik import compiled
from srsik._validation import (
    as_rows,
    as_scalar,
    as_values,
    as_vector,
    check_arm,
)
from srsik.arm import SRSArm
from srsik.compiled import layout
from srsik.decomposition import (
    DEFAULT_REGULARIZATION,
    Regularization,
    _complete_rates,
    check_self_motion_defined,
    positioning_rates,
)
from srsik.exceptions import (
    InvalidInputError,
    InvalidParameterError,
    UnsupportedConfigurationError,
)
from srsik.limits import DEFAULT_LIMIT_POLICY, LimitPolicy, LimitStatus, apply_limits
from srsik.scaling import check_region_order, sc_factors
from srsik.singularity import SingularityMeasures
from srsik.solvers.base import CompiledPositioningSolution, CompiledSolution, Solution
from srsik.state import ArmState, arm_state

RULES = ("singularity_consistent", "path_factor")


_empty = np.empty
_OUTPUT_SIZE = layout.OUTPUT_SIZE
assert layout.OK == 0  # the fast path of SingularityConsistentSolver.solve tests "not status"


class _PaperSolver(ABC):
    """Parameters shared by the paper's solvers, the applied scale b = elbow_sign b_z, the
    path-factor rule's radial ratio and the joint-limit post-processing."""

    arm: SRSArm
    rule: str
    n: int
    elbow_sign: int
    regularization: Regularization
    limits: LimitPolicy | None
    backend: str
    _parameters: np.ndarray

    def __init__(
        self,
        arm: SRSArm,
        rule: str,
        n: int,
        elbow_sign: int,
        regularization: Regularization,
        limits: LimitPolicy | None,
        backend: str,
    ) -> None:
        check_arm(arm)
        if rule not in RULES:
            raise InvalidParameterError("rule", rule, f"must be one of {RULES}")
        if (
            isinstance(elbow_sign, bool)
            or not isinstance(elbow_sign, numbers.Integral)
            or elbow_sign not in (1, -1)
        ):
            raise InvalidParameterError("elbow_sign", elbow_sign, "must be +1 or -1")
        if not isinstance(regularization, Regularization):
            raise InvalidParameterError(
                "regularization", regularization, "must be an srsik.Regularization"
            )
        if limits is not None and not isinstance(limits, LimitPolicy):
            raise InvalidParameterError("limits", limits, "must be an srsik.LimitPolicy or None")
        self.arm = arm
        self.rule = rule
        self.n = check_region_order(n)
        self.elbow_sign = int(elbow_sign)
        self.regularization = regularization
        self.limits = limits
        self.backend = compiled.resolve_backend(backend)
        # The compiled step's read-only parameters (srsik.compiled.layout).
        self._parameters = compiled.step_parameters(
            arm,
            rule=rule,
            n=self.n,
            elbow_sign=self.elbow_sign,
            regularization=regularization,
            limits=limits,
        )

    def scale(self, q4: float) -> tuple[float, float]:
        """(b, b / S4) at model elbow angle ``q4`` (radians): the SC rule's scale and its
        ratio to S4."""
        q4 = as_scalar(q4, "q4")
        return self._scale(np.sin(q4), np.cos(q4))

    def _scale(self, s4: float, c4: float) -> tuple[float, float]:
        b_z, b_z_over_s4 = sc_factors(float(s4), float(c4), self.n)
        return self.elbow_sign * b_z, self.elbow_sign * b_z_over_s4

    def _path_ratio(self, radial_velocity_over_s4: float | None) -> float | None:
        """The path-factor rule's ratio (required there, refused otherwise)."""
        if self.rule == "path_factor":
            if radial_velocity_over_s4 is None:
                raise InvalidInputError(
                    "radial_velocity_over_s4", "required by the path-factor rule (eqs. 24-25)"
                )
            return as_scalar(radial_velocity_over_s4, "radial_velocity_over_s4")
        if radial_velocity_over_s4 is not None:
            raise InvalidInputError("radial_velocity_over_s4", "only used by the path-factor rule")
        return None

    def _suffix(self) -> str:
        if self.rule == "path_factor":
            return "path factor"
        branch = "" if self.elbow_sign == 1 else ", elbow_sign=-1"
        return f"SC (n={self.n}{branch})"

    @property
    @abstractmethod
    def name(self) -> str:
        """Short human-readable name, used in tables and plots."""

    def _limited(
        self, state: ArmState, qdot: np.ndarray, null_model: np.ndarray
    ) -> tuple[np.ndarray, LimitStatus]:
        if self.limits is None:
            return qdot, LimitStatus()
        null = self.arm.rates_from_model(null_model)
        return apply_limits(self.arm, state.q, qdot, null, self.limits)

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
        n: Order of the SC region (eq. 17); the region is |S4| <= sin(pi / 2^(n+1)).
        elbow_sign: The elbow branch on which the command is followed forwards: +1 for S4 > 0,
            -1 for S4 < 0. The applied scale is elbow_sign * b_z(q4): 1 away from the singular
            region on that branch, -1 on the other (motion reflected, ERRATA item 10).
        regularization: Thresholds of the bounded inverses near the ERRATA-5 sets.
        rule: ``"singularity_consistent"`` (default) or ``"path_factor"`` (see the module).
        limits: How to respect the arm's joint limits (default policy), or None to ignore them.
        backend: ``"auto"`` (compiled with numba when it is installed), ``"compiled"`` or
            ``"numpy"`` (the reference implementation). Both give the same results to ~1e-12.
    """

    def __init__(
        self,
        arm: SRSArm,
        n: int = 2,
        elbow_sign: int = 1,
        regularization: Regularization = DEFAULT_REGULARIZATION,
        rule: str = "singularity_consistent",
        limits: LimitPolicy | None = DEFAULT_LIMIT_POLICY,
        backend: str = "auto",
    ) -> None:
        super().__init__(arm, rule, n, elbow_sign, regularization, limits, backend)
        self._name = f"srsik {self._suffix()}"
        self._step: Callable[..., int] | None = None
        self._fast_step: Callable[..., int] | None = None  # set by _load_step (SC rule)
        self._batch_parameters = compiled.batch_parameters(self._parameters)

    @property
    def name(self) -> str:
        return self._name

    def _load_step(self) -> Callable[..., int]:
        """The compiled step (imports numba on first use); for the SC rule also the short path
        of :meth:`solve`."""
        self._step = compiled.load().solve_step
        if self.rule != "path_factor":
            self._fast_step = self._step
        return self._step

    def solve(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        *,
        self_motion_rate: float = 0.0,
        radial_velocity_over_s4: float | None = None,
    ) -> Solution:
        """Joint rates that move the flange with the twist ``scale * twist``.

        Args:
            q: The robot's joint angles, (7,), radians.
            twist: Flange [v; omega] in the world frame, (6,), m/s and rad/s.
            self_motion_rate: Extra joint-space speed (rad/s) along the arm's unit self-motion
                (elbow swivel about the shoulder-wrist line); it does not move the flange.
            radial_velocity_over_s4: Path-factor rule only (required there): the path's radial
                wrist speed divided by S4, m/s; it replaces the radial part of the wrist
                velocity (``Solution.command`` shows the twist actually followed).

        Raises:
            InvalidInputError: bad shape, dtype or non-finite values of the arguments.
            UnsupportedConfigurationError: ``q`` is on the north pole or the internal
                shoulder singularity, where n_sm = 0 and the decomposition is undefined.
        """
        step = self._fast_step
        if step is not None and radial_velocity_over_s4 is None and type(self_motion_rate) is float:
            # The common call, kept short (a 1 kHz loop calls it): SC rule, float64 vectors.
            results = _empty(_OUTPUT_SIZE)
            try:
                status = step(q, twist, self_motion_rate, 0.0, self._parameters, results)
            except Exception:  # no matching compiled signature (a list, ints, an ndarray
                status = -1  # subclass...): the general path converts and checks
            if not status:  # layout.OK
                return CompiledSolution(results, self)
        return self._solve(q, twist, self_motion_rate, radial_velocity_over_s4)

    def _solve(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
    ) -> Solution:
        """:meth:`solve` for any input: converted and checked, compiled where possible."""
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
                return CompiledSolution(results, self)
            # Non-finite input or an unsupported configuration: the reference raises the error.
        return self._solve_reference(q, twist, self_motion_rate, radial_velocity_over_s4)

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
        (:func:`srsik.compiled.batch_threads`); the numpy backend runs on the calling thread.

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
        """
        compiled_backend = self.backend == "compiled"
        compiled.check_threads(threads)
        q = as_rows(q, "q", 7, finite=not compiled_backend)  # the kernel checks its rows
        count = q.shape[0]
        twists = as_rows(twists, "twists", 6, count, finite=not compiled_backend)
        rates = as_values(self_motion_rates, "self_motion_rates", count)
        path_factor = self.rule == "path_factor"
        if path_factor == (radial_velocities_over_s4 is None):
            self._path_ratio(None if path_factor else 0.0)  # raises the matching error
        ratios = as_values(
            0.0 if radial_velocities_over_s4 is None else radial_velocities_over_s4,
            "radial_velocities_over_s4",
            count,
        )
        qdot, scale = np.empty((count, 7)), np.empty(count)
        if compiled_backend:
            status = np.empty(count, dtype=np.int64)
            compiled.run_batch(
                q,
                twists,
                rates,
                ratios,
                self._batch_parameters,
                qdot,
                scale,
                status,
                compiled.batch_threads(count, threads),
            )
            failed = np.flatnonzero(status != layout.OK)
            if failed.size == 0:
                return qdot, scale
            # The reference decides every row the kernel did not solve: it raises (naming the
            # first such row), or solves a row refused only by round-off at a tolerance.
            rows: Iterable[int] = (int(row) for row in failed)
        else:
            rows = range(count)
        for row in rows:
            if compiled_backend:  # the numpy path checked every row above
                as_vector(q[row], f"q[{row}]", (7,))
                as_vector(twists[row], f"twists[{row}]", (6,))
            try:
                solution = self._solve_reference(
                    q[row],
                    twists[row],
                    float(rates[row]),
                    float(ratios[row]) if path_factor else None,
                )
            except UnsupportedConfigurationError as error:
                kind, configuration, detail = error._arguments
                raise UnsupportedConfigurationError(
                    kind, configuration, f"row {row}: {detail}"
                ) from None
            qdot[row], scale[row] = solution.qdot, solution.scale
        return qdot, scale

    def _solve_reference(
        self,
        q: ArrayLike,
        twist: ArrayLike,
        self_motion_rate: float,
        radial_velocity_over_s4: float | None,
    ) -> Solution:
        """The numpy implementation of :meth:`solve` (the reference)."""
        state = self._state(q, (7,))
        twist = as_vector(twist, "twist", (6,))
        self_motion_rate = as_scalar(self_motion_rate, "self_motion_rate")
        ratio = self._path_ratio(radial_velocity_over_s4)
        model_twist = self.arm.vector_to_model(twist)
        if ratio is None:
            b, b_over_s4 = self._scale(state.sin[3], state.cos[3])
        else:
            b, b_over_s4 = 1.0, 0.0
            model_twist, twist = self._followed_twist(state, model_twist, ratio)
        rates = _complete_rates(
            state, model_twist, b, b_over_s4, self_motion_rate, self.regularization, ratio
        )
        qdot, limits = self._limited(
            state, self.arm.rates_from_model(rates.qdot), rates.null_vector
        )
        return self._solution(
            state, qdot, b, twist, rates.regularized, limits, rates.wrist_sigma_min
        )

    def _followed_twist(
        self, state: ArmState, model_twist: np.ndarray, ratio: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The twist the path-factor rule follows: the wrist's radial speed is S4 * ratio.

        Returns it in the model base frame and in the world frame.
        """
        assert state.flange_position is not None
        velocity, angular = model_twist[:3], model_twist[3:]
        lever = state.flange_position - state.wrist_center
        e_z = state.singular_direction
        wrist_velocity = velocity - np.cross(angular, lever)
        correction = (state.sin[3] * ratio - wrist_velocity @ e_z) * e_z
        followed = np.concatenate([velocity + correction, angular])
        world = self.arm.vector_from_model(followed)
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

    def __init__(
        self,
        arm: SRSArm,
        rule: str = "singularity_consistent",
        n: int = 2,
        elbow_sign: int = 1,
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
        """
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
        rates = positioning_rates(
            state,
            velocity_w,
            tangential_scale=b,
            radial_rate_over_s4=radial_over_s4,
            regularization=self.regularization,
        )
        null_model = np.zeros_like(state.q)
        null_model[:4] = state.self_motion / state.self_motion_norm
        task = np.zeros_like(state.q)
        task[:4] = self.arm.rates_from_model(rates.qdot + b_sm * state.self_motion)
        qdot, limits = self._limited(state, task, null_model)
        return self._solution(state, qdot, b, velocity, rates.regularized, limits)
