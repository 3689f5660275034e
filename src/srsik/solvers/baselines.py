"""Baselines behind the same protocol, so that comparisons are fair.

* :class:`PseudoinverseSolver`: eq. (3), qdot = J^+ twist, on the full 6x7 flange Jacobian (or
  the 3x4 wrist Jacobian J_v for the positioning subchain). Joint rates blow up near S4 = 0.
* :class:`DampedLeastSquaresSolver`: qdot = J^T (J J^T + lambda^2 I)^-1 twist with a fixed
  damping lambda, or with the variable damping lambda^2 = lambda_max^2 (1 - (sigma_min / t)^2)
  for sigma_min < t (zero otherwise), the classic scheme that damps only near the singularity.
  Bounded, but with a directional error there.

Neither has a construction that guarantees exactness, so their solutions are measured: the
residual J qdot - twist is computed from the Jacobian the solver used, and a solution is marked
``"inexact"`` in ``Solution.regularized`` when it exceeds 1e-9 of |twist| (a rank-deficient or
badly conditioned J), besides ``"damping"`` when a damping acted.

For an arm with joint limits the baselines do what users of such solvers commonly do: clip each
joint rate to its bounds (the same bounds as ``srsik.method.limits.rate_bounds``), reported as
``"clipped"``. Clipping one joint changes the direction of the motion; srsik scales the whole
motion instead. A configuration outside the position limits is treated as by the paper's
solvers (``srsik.method.limits.apply_limits``): a JointLimitError, or with
``LimitPolicy(outside="recover")`` rates that move only the joints outside back.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from srsik import _kernels as compiled
from srsik._kernels import layout
from srsik._kernels import results as compiled_results
from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidParameterError
from srsik.method.limits import (
    DEFAULT_LIMIT_POLICY,
    LimitPolicy,
    LimitStatus,
    rate_bounds,
    recovery,
)
from srsik.method.linalg import EXACTNESS_TOLERANCE
from srsik.method.singularity import SingularityMeasures, singularity_measures
from srsik.model.arm import SRSArm, check_arm
from srsik.solvers.base import Solution

_SUBCHAINS = ("full", "positioning")


class _JacobianSolver:
    """Shared plumbing: input checks, the Jacobian of the chosen subchain, the result."""

    name = "jacobian solver"

    def __init__(
        self, arm: SRSArm, subchain: str, limits: LimitPolicy | None, backend: str
    ) -> None:
        check_arm(arm)
        if not isinstance(subchain, str) or subchain not in _SUBCHAINS:
            raise InvalidParameterError("subchain", subchain, f"must be one of {_SUBCHAINS}")
        if limits is not None and not isinstance(limits, LimitPolicy):
            raise InvalidParameterError("limits", limits, "must be an srsik.LimitPolicy or None")
        self.arm = arm
        self.subchain = subchain
        self.limits = limits
        self.backend = compiled.resolve_backend(backend)
        self._parameters = compiled.arm_parameters(arm, limits=limits)

    def _solve_compiled(
        self, q: ArrayLike, twist: ArrayLike, kind: int, damping: float, threshold: float
    ) -> Solution | None:
        """The whole step compiled (srsik._kernels.kernels.baseline_step), or None where the
        numpy path must decide (bad input: it raises)."""
        full = self.subchain == "full"
        q = as_vector(q, "q", (7,) if full else (4, 7))
        twist = as_vector(twist, "twist", (6,) if full else (3,))
        out = np.empty(layout.BASELINE_OUTPUT_SIZE)
        step = compiled.load().baseline_step
        if step(q, twist, self._parameters, kind, damping, threshold, out) != layout.OK:
            return None
        clipped = compiled_results.baseline_clipped(out)
        return Solution(
            qdot=out[: q.shape[0]].copy(),
            scale=1.0,
            command=twist,
            measures=compiled_results.baseline_measures(out, self.arm, q.shape[0]),
            method=self.name,
            arm=self.arm,
            q=q,
            regularized=compiled_results.baseline_regularized(out, clipped),
            limits=LimitStatus(limiting_joints=clipped),
        )

    def _inputs(
        self, q: ArrayLike, twist: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, SingularityMeasures]:
        """(q, twist, Jacobian of the subchain, singularity measures), checked (the numpy path;
        the compiled one computes them inside baseline_step)."""
        full = self.subchain == "full"
        q = as_vector(q, "q", (7,) if full else (4, 7))
        twist = as_vector(twist, "twist", (6,) if full else (3,))
        jacobian = self.arm.jacobian(q) if full else self.arm.position_jacobian(q)
        return q, twist, jacobian, singularity_measures(self.arm, q)

    def _solution(
        self,
        q: np.ndarray,
        twist: np.ndarray,
        jac: np.ndarray,
        measures: SingularityMeasures,
        rates: np.ndarray,
        damped: bool,
    ) -> Solution:
        qdot = np.zeros_like(q)
        recovering = None if self.limits is None else recovery(self.arm, q, self.limits)
        if recovering is not None:  # the rule of srsik.method.limits.apply_limits
            return Solution(
                qdot=recovering[0],
                scale=0.0,
                command=twist,
                measures=measures,
                method=self.name,
                arm=self.arm,
                q=q,
                regularized=("limits_recovery",),
                limits=recovering[1],
            )
        qdot[: rates.shape[0]] = rates
        clipped: tuple[int, ...] = ()
        bounds = None if self.limits is None else rate_bounds(self.arm, q, self.limits)
        if bounds is not None:
            lower, upper = (b[: rates.shape[0]] for b in bounds)
            limited = np.clip(rates, lower, upper)
            clipped = tuple(int(i) for i in np.flatnonzero(limited != rates))
            rates = limited
            qdot[: rates.shape[0]] = rates
        residual = float(np.linalg.norm(jac @ rates - twist))
        inexact = residual > EXACTNESS_TOLERANCE * float(np.linalg.norm(twist))
        flags = (
            (("damping",) if damped else ())
            + (("clipped",) if clipped else ())
            + (("inexact",) if inexact else ())
        )
        return Solution(
            qdot=qdot,
            scale=1.0,
            command=twist,
            measures=measures,
            method=self.name,
            arm=self.arm,
            q=q,
            regularized=flags,
            limits=LimitStatus(limiting_joints=clipped),
        )


class PseudoinverseSolver(_JacobianSolver):
    """Eq. (3): the plain Moore-Penrose pseudoinverse of the flange (or wrist) Jacobian.

    Args:
        arm: The arm model.
        subchain: ``"full"`` (7 joints, flange twist (6,)) or ``"positioning"`` (joints 1-4,
            wrist-centre velocity (3,)).
        limits: bounds for per-joint clipping on an arm with limits, or None to ignore them.
        backend: where the Jacobian and the measures come from: ``"auto"`` (compiled with numba
            when installed), ``"compiled"`` or ``"numpy"`` (SRSArm's own methods).
    """

    name = "pseudoinverse"

    def __init__(
        self,
        arm: SRSArm,
        subchain: str = "full",
        limits: LimitPolicy | None = DEFAULT_LIMIT_POLICY,
        backend: str = "auto",
    ) -> None:
        super().__init__(arm, subchain, limits, backend)

    def solve(self, q: ArrayLike, twist: ArrayLike) -> Solution:
        """qdot = pinv(J) twist: singular values below 1e-15 sigma_max are dropped (numpy's
        default cut-off)."""
        if self.backend == "compiled":
            solution = self._solve_compiled(q, twist, layout.PSEUDOINVERSE, 0.0, 0.0)
            if solution is not None:
                return solution
        q, twist, jac, measures = self._inputs(q, twist)
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        large = sigma > 1e-15 * sigma[0]
        gains = np.divide(1.0, sigma, out=np.zeros_like(sigma), where=large)
        rates = vt.T @ (gains * (u.T @ twist))
        return self._solution(q, twist, jac, measures, rates, damped=False)


class DampedLeastSquaresSolver(_JacobianSolver):
    """Damped least squares, fixed or adaptive damping.

    Args:
        arm: The arm model.
        damping: lambda (fixed) or lambda_max (adaptive), in the Jacobian's units, in
            [1e-100, 1e100].
        adaptive: If True, damp only when the smallest singular value drops below
            ``threshold``: lambda^2 = damping^2 (1 - (sigma_min / threshold)^2).
        threshold: sigma_min below which adaptive damping starts (> 0).
        subchain: ``"full"`` or ``"positioning"``, as for :class:`PseudoinverseSolver`.
        limits, backend: as for :class:`PseudoinverseSolver`.
    """

    def __init__(
        self,
        arm: SRSArm,
        damping: float = 0.05,
        adaptive: bool = False,
        threshold: float = 0.1,
        subchain: str = "full",
        limits: LimitPolicy | None = DEFAULT_LIMIT_POLICY,
        backend: str = "auto",
    ) -> None:
        super().__init__(arm, subchain, limits, backend)
        # Bounds keep lambda^2 a normal, non-zero float.
        self.damping = check_real(
            damping, "damping", minimum=1e-100, allow_minimum=True, maximum=1e100
        )
        self.threshold = check_real(threshold, "threshold", minimum=0.0, maximum=1e100)
        if not isinstance(adaptive, bool):
            raise InvalidParameterError("adaptive", adaptive, "must be True or False")
        self.adaptive = adaptive
        kind = "adaptive" if adaptive else "fixed"
        self.name = f"DLS {kind} (lambda={self.damping:g})"

    def damping_squared(self, sigma_min: float) -> float:
        """lambda^2 used at smallest singular value ``sigma_min``."""
        if not self.adaptive:
            return self.damping**2
        if sigma_min >= self.threshold:
            return 0.0
        return self.damping**2 * (1.0 - (sigma_min / self.threshold) ** 2)

    def solve(self, q: ArrayLike, twist: ArrayLike) -> Solution:
        """qdot = V diag(sigma / (sigma^2 + lambda^2)) U^T twist."""
        if self.backend == "compiled":
            kind = layout.DAMPED_ADAPTIVE if self.adaptive else layout.DAMPED_FIXED
            solution = self._solve_compiled(q, twist, kind, self.damping, self.threshold)
            if solution is not None:
                return solution
        q, twist, jac, measures = self._inputs(q, twist)
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        lam2 = self.damping_squared(float(sigma[-1]))
        denominator = sigma**2 + lam2
        # With no damping (adaptive, sigma_min >= threshold > 0) every sigma is > 0.
        gains = np.divide(sigma, denominator, out=np.zeros_like(sigma), where=denominator > 0.0)
        rates = vt.T @ (gains * (u.T @ twist))
        return self._solution(q, twist, jac, measures, rates, damped=lam2 > 0.0)
