"""Joint limits without losing the paper's guarantees.

For an arm with position and velocity limits (``SRSArm.position_limits``,
``SRSArm.velocity_limits``) the singularity-consistent solvers post-process their exact solution:

0. **Inside the limits.** A joint more than :data:`OUTSIDE_TOLERANCE` past a position limit is
   an error (:class:`srsik.exceptions.JointLimitError`), or, with
   ``LimitPolicy(outside="recover")``, only the joints outside move, back towards their range
   (the solution is then not exact: ``scale = 0``, ``"limits_recovery"`` in ``regularized``).
1. **Self-motion away from the position limits.** The arm's self-motion (the unit null vector
   n of the whole arm, an elbow swivel that moves no part of the flange) is driven along
   -grad H . n with H(q) = sum_i ((q_i - mid_i) / half_range_i)^2, bounded by
   ``self_motion_speed``: the desired rate mu_d. Pure self-motion: the flange twist is unchanged.
2. **Rate bounds.** Each joint may move at most at its velocity limit, and towards a position
   limit at most at ``position_gain`` times the distance left (so it can only approach the
   limit, exponentially).
3. **One scale for the whole motion.** The rates are kappa * task + mu * n with (kappa, mu) the
   maximiser of kappa |task| - w/2 (mu - mu_d)^2 (w = ``self_motion_weight``) over the polygon
   where every joint is within its bounds and 0 <= kappa <= 1. Where kappa = 1 leaves room for
   mu_d that is (1, mu_d), the unlimited solution plus the avoidance. Otherwise the task is
   slowed as little as the bounds allow, except that a self-motion is bought for a faster task
   only at w/2 rad/s of task joint speed per (rad/s)^2: the problem is strictly concave in mu,
   so its unique maximiser varies continuously (Lipschitz) with q, unlike the vertex of the
   linear programme "largest kappa" that jumps where a joint's null component changes sign
   (docs/derivation.md section 23 has what this costs against it). Direction preserved: the arm
   moves with kappa * scale * twist, like the SC factor itself, instead of one clipped joint
   distorting the motion. The rates are never clipped beyond round-off; where round-off would
   need more, (kappa, mu) shrink towards (0, 0), which stays exact.

The result says which joints bound kappa, so a user sees when a limit is active.

The numpy functions here are the reference; ``srsik._kernels.kernels`` mirrors them
(``_apply_limits``, ``_best_motion``) with the same candidates in the same order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srsik._validation import check_real
from srsik.exceptions import InvalidParameterError, JointLimitError
from srsik.model.arm import SRSArm

#: How far (rad) a joint may be past a position limit and still count as at it (round-off and
#: the integrators' overshoot stay far below it, docs/derivation.md section 23); beyond it the
#: configuration is outside the limits (an error, or a recovery).
OUTSIDE_TOLERANCE = 1e-6
#: What a solver does with a configuration outside the position limits.
OUTSIDE_MODES = ("raise", "recover")


@dataclass(frozen=True)
class LimitPolicy:
    """Parameters of the joint-limit handling (see the module docstring).

    Attributes:
        position_gain: 1/s; near a position limit a joint may approach it at most at this rate
            times the remaining distance. With a fixed control step dt keep position_gain * dt
            <= 1, or one step can overshoot the limit.
        self_motion_gain: rad/s per unit of the normalised limit-cost gradient along n.
        self_motion_speed: largest self-motion joint-space speed used for avoidance, rad/s.
        self_motion_weight: w, s/rad: the task's joint speed kappa |task| (rad/s) worth one
            (rad/s)^2 of self-motion away from the avoidance rate (module docstring, step 3);
            larger is smoother in q, smaller gets closer to the largest kappa.
        outside: ``"raise"`` (a JointLimitError when a joint is more than
            ``outside_tolerance`` past a position limit) or ``"recover"`` (rates that move
            only those joints back, at most at ``recovery_speed`` and their velocity limit).
        recovery_speed: largest rate of a joint moving back inside, rad/s.
        outside_tolerance: how far past a position limit (rad) still counts as at it:
            round-off by default (:data:`OUTSIDE_TOLERANCE`); measured joint angles with
            sensor noise need the noise's size here.
    """

    position_gain: float = 10.0
    self_motion_gain: float = 0.5
    self_motion_speed: float = 0.5
    self_motion_weight: float = 0.02
    outside: str = "raise"
    recovery_speed: float = 0.5
    outside_tolerance: float = OUTSIDE_TOLERANCE

    def __post_init__(self) -> None:
        for name in ("position_gain", "self_motion_weight", "recovery_speed"):
            object.__setattr__(self, name, check_real(getattr(self, name), name, minimum=0.0))
        for name in ("self_motion_gain", "self_motion_speed", "outside_tolerance"):  # 0 allowed
            value = check_real(getattr(self, name), name, minimum=0.0, allow_minimum=True)
            object.__setattr__(self, name, value)
        if self.outside not in OUTSIDE_MODES:
            raise InvalidParameterError("outside", self.outside, f"must be one of {OUTSIDE_MODES}")


DEFAULT_LIMIT_POLICY = LimitPolicy()


@dataclass(frozen=True)
class LimitStatus:
    """What the limit handling did in one solve.

    Attributes:
        velocity_scale: kappa in [0, 1], the factor applied to the whole commanded motion.
        limiting_joints: joints (0-based) whose bound set kappa (empty when kappa = 1).
        self_motion_rate: joint-space speed of the avoidance self-motion, rad/s.
        recovering: joints (0-based) outside their position limits that the rates move back
            (``LimitPolicy(outside="recover")``; then velocity_scale = 0 and nothing else moves).
    """

    velocity_scale: float = 1.0
    limiting_joints: tuple[int, ...] = ()
    self_motion_rate: float = 0.0
    recovering: tuple[int, ...] = ()

    @property
    def active(self) -> bool:
        """True when a limit reduced the motion."""
        return bool(self.limiting_joints) or bool(self.recovering)


def rate_bounds(
    arm: SRSArm, q: np.ndarray, policy: LimitPolicy
) -> tuple[np.ndarray, np.ndarray] | None:
    """(lower, upper) joint-rate bounds at robot angles q, rad/s, or None without limits."""
    n = q.shape[0]
    lower = np.full(n, -math.inf)
    upper = np.full(n, math.inf)
    speeds = arm.max_joint_rates
    if speeds is not None:
        lower, upper = -speeds[:n], speeds[:n].copy()
    low_limits, high_limits = arm.lower_limits, arm.upper_limits
    if low_limits is not None and high_limits is not None:
        low, high = low_limits[:n], high_limits[:n]
        gain = policy.position_gain
        # Past a limit (after a numerical overshoot) only motion back inside is allowed.
        upper = np.minimum(upper, np.maximum(gain * (high - q), 0.0))
        lower = np.maximum(lower, np.minimum(-gain * (q - low), 0.0))
    if speeds is None and arm.position_limits is None:
        return None
    return lower, upper


def avoidance_rate(arm: SRSArm, q: np.ndarray, null: np.ndarray, policy: LimitPolicy) -> float:
    """Self-motion speed (rad/s) along the unit null vector ``null`` that lowers H(q).

    Joints without a finite range do not contribute.
    """
    low_limits, high_limits = arm.lower_limits, arm.upper_limits
    if low_limits is None or high_limits is None or policy.self_motion_gain == 0.0:
        return 0.0
    n = q.shape[0]
    low, high = low_limits[:n], high_limits[:n]
    finite = np.isfinite(low) & np.isfinite(high)
    gradient = np.zeros(n)
    middle, half = 0.5 * (low[finite] + high[finite]), 0.5 * (high[finite] - low[finite])
    gradient[finite] = 2.0 * (q[finite] - middle) / half**2
    rate = -policy.self_motion_gain * float(gradient @ null)
    return max(-policy.self_motion_speed, min(policy.self_motion_speed, rate))


def outside_joints(
    arm: SRSArm, q: np.ndarray, tolerance: float = OUTSIDE_TOLERANCE
) -> tuple[int, ...]:
    """Joints (0-based) of robot angles q (n,) more than ``tolerance`` (rad) past a position
    limit; () for an arm without position limits."""
    low_limits, high_limits = arm.lower_limits, arm.upper_limits
    if low_limits is None or high_limits is None:
        return ()
    n = q.shape[0]
    beyond = (q > high_limits[:n] + tolerance) | (q < low_limits[:n] - tolerance)
    return tuple(int(i) for i in np.flatnonzero(beyond))


def joint_limit_error(
    arm: SRSArm, q: np.ndarray, joint: int, argument: str, tolerance: float = OUTSIDE_TOLERANCE
) -> JointLimitError:
    """The JointLimitError for joint ``joint`` of q (one of :func:`outside_joints`)."""
    assert arm.lower_limits is not None and arm.upper_limits is not None
    angle = float(q[joint])
    high = float(arm.upper_limits[joint])
    limit = high if angle > high else float(arm.lower_limits[joint])
    return JointLimitError(argument, joint, angle, limit, tolerance)


def recovery_rates(
    arm: SRSArm, q: np.ndarray, outside: tuple[int, ...], policy: LimitPolicy
) -> np.ndarray:
    """Rates (n,) that move only the joints ``outside`` back towards their range: position_gain
    times the distance to the limit, at most recovery_speed and the joint's velocity limit."""
    assert arm.lower_limits is not None and arm.upper_limits is not None
    rates = np.zeros(q.shape[0])
    speeds = arm.max_joint_rates
    for i in outside:
        limit = min(max(q[i], arm.lower_limits[i]), arm.upper_limits[i])
        speed = policy.recovery_speed if speeds is None else min(policy.recovery_speed, speeds[i])
        rates[i] = min(max(policy.position_gain * (limit - q[i]), -speed), speed)
    return rates


def recovery(
    arm: SRSArm, q: np.ndarray, policy: LimitPolicy, argument: str = "q"
) -> tuple[np.ndarray, LimitStatus] | None:
    """The rule for robot angles q (n,) outside the position limits: None when every joint is
    within ``policy.outside_tolerance`` of its range; else a JointLimitError naming
    ``argument`` (``outside="raise"``) or the rates that move only the joints outside back
    inside and their status (``outside="recover"``)."""
    outside = outside_joints(arm, q, policy.outside_tolerance)
    if not outside:
        return None
    if policy.outside == "raise":
        raise joint_limit_error(arm, q, outside[0], argument, policy.outside_tolerance)
    rates = recovery_rates(arm, q, outside, policy)
    return rates, LimitStatus(velocity_scale=0.0, limiting_joints=outside, recovering=outside)


def apply_limits(
    arm: SRSArm,
    q: np.ndarray,
    task_rates: np.ndarray,
    null_vector: np.ndarray | None,
    policy: LimitPolicy = DEFAULT_LIMIT_POLICY,
    argument: str = "q",
) -> tuple[np.ndarray, LimitStatus]:
    """Joint rates within the arm's limits: kappa * task_rates + mu * null_vector.

    (kappa, mu) maximise kappa |task| - w/2 (mu - mu_d)^2 within the bounds (module docstring).

    Args:
        q: robot joint angles, (n,) rad.
        task_rates: the solver's exact rates for the (scaled) command, robot convention.
        null_vector: unit self-motion vector (robot convention), or None if unavailable.
        argument: the name of q in the caller's signature, for the error.

    Returns:
        (rates, status); ``rates`` is ``task_rates`` itself when no limit applies.

    Raises:
        JointLimitError: a joint is more than ``policy.outside_tolerance`` past a position
            limit and ``policy.outside == "raise"``.
    """
    if arm.position_limits is None and arm.velocity_limits is None:
        return task_rates, LimitStatus()
    recovering = recovery(arm, q, policy, argument)
    if recovering is not None:
        return recovering
    bounds = rate_bounds(arm, q, policy)
    assert bounds is not None
    lower, upper = bounds
    if null_vector is None:
        null_vector = np.zeros_like(task_rates)
    desired = avoidance_rate(arm, q, null_vector, policy)
    kappa, rate, binding = _best_motion(
        task_rates, null_vector, lower, upper, desired, _weight(task_rates, policy)
    )
    if kappa == 1.0 and rate == 0.0:
        return task_rates, LimitStatus()
    kappa, rate = _shrink_into_bounds(task_rates, null_vector, lower, upper, kappa, rate)
    rates = np.clip(kappa * task_rates + rate * null_vector, lower, upper)
    return rates, LimitStatus(kappa, binding, rate)


def _weight(task: np.ndarray, policy: LimitPolicy) -> float:
    """The weight of (mu - mu_d)^2 against kappa: self_motion_weight / |task|, so that the
    trade is between the task's joint speed kappa |task| (rad/s) and the self-motion, the
    same for a command and its multiples (a fast command's small kappa is not given up for a
    self-motion any more readily than a slow one's large kappa)."""
    speed = math.sqrt(sum(float(t) * float(t) for t in task))  # in the kernel's order
    return policy.self_motion_weight / speed if speed > 0.0 else policy.self_motion_weight


#: Relative violation of a rate bound (of |kappa task_i| + |mu null_i| + |bound_i|) accepted
#: as round-off when a candidate of the limits' problem is checked, and then clipped.
ROUND_OFF = 1e-12


#: A component of the unit null vector this small is round-off (the vector is known to ~1e-15,
#: eps / sigma_min near the wrist singularity): the limits' problem takes it as zero, so that
#: a joint exactly at a limit (a zero bound) does not forbid every self-motion of one sign on
#: the strength of a 1e-17 component; the final clip removes its |mu| * 1e-14 at most.
NULL_ROUND_OFF = 1e-14


def _constraints(
    task: np.ndarray, null: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The bounds as rows a kappa + b mu <= c: joint i's upper bound (row i), its lower bound
    (row 7 + i for 7 joints), kappa <= 1, -kappa <= 0; only rows with a finite c and (a, b) not
    zero. Null components of round-off size (NULL_ROUND_OFF) count as zero. Returns (row
    numbers, a, b, c)."""
    null = np.where(np.abs(null) <= NULL_ROUND_OFF, 0.0, null)
    a = np.concatenate([task, -task, [1.0, -1.0]])
    b = np.concatenate([null, -null, [0.0, 0.0]])
    c = np.concatenate([upper, -lower, [1.0, 0.0]])
    rows = np.flatnonzero(np.isfinite(c) & ((a != 0.0) | (b != 0.0)))
    return rows, a[rows], b[rows], c[rows]


def _best_motion(
    task: np.ndarray,
    null: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    desired: float,
    weight: float,
) -> tuple[float, float, tuple[int, ...]]:
    """(kappa, mu, joints that bind kappa) maximising kappa - weight/2 (mu - desired)^2 subject
    to lower <= kappa task + mu null <= upper and 0 <= kappa <= 1.

    The objective is linear in kappa and strictly concave in mu, so the maximiser is unique and
    lies where one or two rows a kappa + b mu <= c are active (KKT): on one row bounding kappa
    from above (a > 0) at mu = desired - b / (a weight), or at the vertex of two rows. Every
    such candidate is checked against all rows (to ROUND_OFF) and the best feasible one is
    taken; (0, 0) is always feasible since lower <= 0 <= upper. Closed form, no iteration.
    """
    n = task.shape[0]
    rows, a, b, c = _constraints(task, null, lower, upper)
    # The usual case first: kappa = 1 with the desired self-motion is feasible (and optimal).
    if _feasible(a, b, c, np.array([1.0]), np.array([desired]))[0]:
        return 1.0, desired, ()
    upward = np.flatnonzero(a > 0.0)
    first, second = np.triu_indices(rows.size, 1)
    # Tiny or huge rows can overflow a candidate: it is then infinite and never feasible.
    with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
        single_mu = desired - b[upward] / (a[upward] * weight)
        single_kappa = (c[upward] - b[upward] * single_mu) / a[upward]
        det = a[first] * b[second] - a[second] * b[first]
        pairs = det != 0.0
        first, second, det = first[pairs], second[pairs], det[pairs]
        pair_kappa = (c[first] * b[second] - c[second] * b[first]) / det
        pair_mu = (a[first] * c[second] - a[second] * c[first]) / det
    kappas = np.concatenate([single_kappa, pair_kappa])
    mus = np.concatenate([single_mu, pair_mu])
    active = np.concatenate(
        [np.column_stack([upward, upward]), np.column_stack([first, second])]
    ).astype(np.int64)
    with np.errstate(invalid="ignore", over="ignore"):
        feasible = _feasible(a, b, c, kappas, mus)
        value = np.where(feasible, kappas - 0.5 * weight * (mus - desired) ** 2, -np.inf)
    if value.size == 0 or not np.isfinite(value.max()):
        return 0.0, 0.0, ()
    best = int(np.argmax(value))
    kappa, mu = float(kappas[best]), float(mus[best])
    if kappa >= 1.0:
        return 1.0, mu, ()
    joints = sorted({int(rows[r]) % n for r in active[best] if rows[r] < 2 * n})
    return max(kappa, 0.0), mu, tuple(joints)


def _feasible(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, kappas: np.ndarray, mus: np.ndarray
) -> np.ndarray:
    """Whether each (kappa, mu) satisfies every row a kappa + b mu <= c to ROUND_OFF."""
    task_part = a[None, :] * kappas[:, None]
    null_part = b[None, :] * mus[:, None]
    slack = task_part + null_part - c[None, :]
    size = np.abs(task_part) + np.abs(null_part) + np.abs(c[None, :])
    return np.all(slack <= ROUND_OFF * size, axis=1) & np.isfinite(kappas) & np.isfinite(mus)


def _shrink_into_bounds(
    task: np.ndarray,
    null: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    kappa: float,
    mu: float,
) -> tuple[float, float]:
    """(kappa, mu) times the largest s in [0, 1] that keeps kappa task + mu null within every
    non-zero bound: an exact motion rather than a clip of one joint. Violations of a few ulps
    (SHRINK_ROUND_OFF), and those of a zero bound (a joint exactly at its limit, where only
    s = 0 would do), are left to the final clip."""
    s = 1.0
    for i in range(task.shape[0]):
        task_part, null_part = kappa * task[i], mu * null[i]
        rate = task_part + null_part
        margin = SHRINK_ROUND_OFF * (abs(task_part) + abs(null_part))
        if rate > upper[i] + margin and upper[i] > 0.0:
            s = min(s, upper[i] / rate)
        elif rate < lower[i] - margin and lower[i] < 0.0:
            s = min(s, lower[i] / rate)
    return kappa * s, mu * s


#: Relative excess over a rate bound that the final clip removes without shrinking the motion.
SHRINK_ROUND_OFF = 4.0 * float(np.finfo(float).eps)


def bound_pattern(
    arm: SRSArm, q: np.ndarray, rates: np.ndarray, policy: LimitPolicy
) -> tuple[int, ...]:
    """Which rate bound each joint is on at robot angles q with joint rates ``rates`` (rad/s).

    Per joint: 0 strictly inside its bounds; +1 / -1 on the upper / lower bound where the
    velocity limit sets it, +2 / -2 where the position term (``position_gain`` times the
    distance left) sets it, +3 / -3 where that bound is 0 (at or past the position limit).
    "On" means within 1e-9 (relative, at least 1e-9 rad/s) of the bound. The pattern is
    constant while the limits' active set is, and changes where a joint reaches or leaves a
    bound or a bound changes its form, i.e. where the joint rates can have a kink or a jump in
    q: an integrator that splits its step there keeps its order. () without limits.
    """
    bounds = rate_bounds(arm, q, policy)
    if bounds is None:
        return ()
    lower, upper = bounds
    n = rates.shape[0]
    speeds = arm.max_joint_rates
    speed = np.full(n, math.inf) if speeds is None else speeds[:n]
    pattern = []
    for i in range(n):
        rate = float(rates[i])
        for sign, bound in ((1, float(upper[i])), (-1, float(lower[i]))):
            if abs(rate - bound) <= 1e-9 * max(1.0, abs(bound)):
                form = 3 if bound == 0.0 else 1 if abs(bound) == speed[i] else 2
                pattern.append(sign * form)
                break
        else:
            pattern.append(0)
    return tuple(pattern)


def check_step(dt: float, policy: object, arm: SRSArm) -> None:
    """Refuse a fixed integration step too long for the position limits' rate bound: with
    position_gain * dt > 1 one explicit step can carry a joint past its limit."""
    if (
        isinstance(policy, LimitPolicy)
        and arm.position_limits is not None
        and policy.position_gain * dt > 1.0
    ):
        raise InvalidParameterError(
            "dt",
            dt,
            f"must be <= 1 / position_gain = {1.0 / policy.position_gain:g} s with the joint "
            "limits on (a longer step can carry a joint past its limit); use a shorter step "
            "or a LimitPolicy with a smaller position_gain",
        )
