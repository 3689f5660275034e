"""Joint limits without losing the paper's guarantees.

For an arm with position and velocity limits (``SRSArm.position_limits``,
``SRSArm.velocity_limits``) the singularity-consistent solvers post-process their exact solution:

1. **Self-motion away from the position limits.** The arm's self-motion (the unit null vector
   n of the whole arm, an elbow swivel that moves no part of the flange) is driven along
   -grad H . n with H(q) = sum_i ((q_i - mid_i) / half_range_i)^2, bounded by
   ``self_motion_speed``. Pure self-motion: the flange twist is unchanged.
2. **Rate bounds.** Each joint may move at most at its velocity limit, and towards a position
   limit at most at ``position_gain`` times the distance left (so it can only approach the
   limit, exponentially).
3. **One scale for the whole motion.** The task part of the rates is multiplied by the largest
   kappa in [0, 1] for which some self-motion keeps every joint within its bounds, and the
   avoidance self-motion is then clipped into what is left: the task has priority, avoidance
   never slows it. Direction preserved: the arm moves with kappa * scale * twist, like the SC
   factor itself, instead of one clipped joint distorting the motion.

The result says which joints bound kappa, so a user sees when a limit is active.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srsik._validation import check_real
from srsik.arm import SRSArm


@dataclass(frozen=True)
class LimitPolicy:
    """Parameters of the joint-limit handling (see the module docstring).

    Attributes:
        position_gain: 1/s; near a position limit a joint may approach it at most at this rate
            times the remaining distance. With a fixed control step dt keep position_gain * dt
            <= 1, or one step can overshoot the limit.
        self_motion_gain: rad/s per unit of the normalised limit-cost gradient along n.
        self_motion_speed: largest self-motion joint-space speed used for avoidance, rad/s.
    """

    position_gain: float = 10.0
    self_motion_gain: float = 0.5
    self_motion_speed: float = 0.5

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "position_gain", check_real(self.position_gain, "position_gain", minimum=0.0)
        )
        for name in ("self_motion_gain", "self_motion_speed"):  # 0 switches the avoidance off
            value = check_real(getattr(self, name), name, minimum=0.0, allow_minimum=True)
            object.__setattr__(self, name, value)


DEFAULT_LIMIT_POLICY = LimitPolicy()


@dataclass(frozen=True)
class LimitStatus:
    """What the limit handling did in one solve.

    Attributes:
        velocity_scale: kappa in [0, 1], the factor applied to the whole commanded motion.
        limiting_joints: joints (0-based) whose bound set kappa (empty when kappa = 1).
        self_motion_rate: joint-space speed of the avoidance self-motion, rad/s.
    """

    velocity_scale: float = 1.0
    limiting_joints: tuple[int, ...] = ()
    self_motion_rate: float = 0.0

    @property
    def active(self) -> bool:
        """True when a limit reduced the motion."""
        return bool(self.limiting_joints)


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


def apply_limits(
    arm: SRSArm,
    q: np.ndarray,
    task_rates: np.ndarray,
    null_vector: np.ndarray | None,
    policy: LimitPolicy = DEFAULT_LIMIT_POLICY,
) -> tuple[np.ndarray, LimitStatus]:
    """Joint rates within the arm's limits: kappa * task_rates + mu * null_vector.

    The task has priority: kappa is the largest the bounds allow for some self-motion mu, and mu
    is then the avoidance rate clipped into what is left (so avoiding a limit never slows the
    commanded motion).

    Args:
        q: robot joint angles, (n,) rad.
        task_rates: the solver's exact rates for the (scaled) command, robot convention.
        null_vector: unit self-motion vector (robot convention), or None if unavailable.

    Returns:
        (rates, status); ``rates`` is ``task_rates`` itself when no limit applies.
    """
    if arm.position_limits is None and arm.velocity_limits is None:
        return task_rates, LimitStatus()
    bounds = rate_bounds(arm, q, policy)
    assert bounds is not None
    lower, upper = bounds
    if null_vector is None:
        null_vector = np.zeros_like(task_rates)
    kappa, mu_low, mu_high, binding = _best_scale(task_rates, null_vector, lower, upper)
    desired = avoidance_rate(arm, q, null_vector, policy)
    # The avoidance inside the slack left by the task (mu = 0 when it is not needed).
    rate = min(max(desired, mu_low), mu_high) if np.isfinite(mu_low) else desired
    if kappa == 1.0 and rate == 0.0:
        return task_rates, LimitStatus()
    # Joints treated as not moved by the self-motion (|null| <= NULL_COMPONENT_MOVES) can be off
    # by |mu| * 1e-9, and a vertex's rounding by as much: clip that, never more (tested).
    rates = np.clip(kappa * task_rates + rate * null_vector, lower, upper)
    return rates, LimitStatus(kappa, binding, rate)


# A joint whose unit-null-vector component is at most this is treated as not moved by the
# self-motion. Below it the pair crossings that set kappa divide by ~|null| and the mu they
# imply is rounded by eps / |null| (1e-5 rad/s at 1e-11, seen on the iiwa at degenerate
# vertices); ignoring the component costs at most |mu| * 1e-9 before the final clip.
NULL_COMPONENT_MOVES = 1e-9


def _best_scale(
    task: np.ndarray, null: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[float, float, float, tuple[int, ...]]:
    """The largest kappa in [0, 1] for which some self-motion speed mu keeps
    lower <= kappa task + mu null <= upper, and the mu interval [mu_low, mu_high] left there.

    Returns (kappa, mu_low, mu_high, joints that bind kappa). For each joint with a non-zero
    null component the bounds give a mu interval whose ends are linear in kappa; the largest
    lower end minus the smallest upper end is concave in kappa, so kappa_max is the smallest
    crossing over the pairs of ends (closed form, no search), and no crossing lies below a kappa
    at which the interval is not empty (checked first). Joints the self-motion does not move
    bound kappa directly. (kappa, mu) = (0, 0) is always feasible since lower <= 0 <= upper.
    """
    moves = np.abs(null) > NULL_COMPONENT_MOVES
    kappa, binding = 1.0, []
    # Joints the self-motion cannot help: kappa * task within the bounds.
    for i in np.flatnonzero(~moves):
        if task[i] > 0.0 and task[i] > upper[i]:
            limit = upper[i] / task[i]
        elif task[i] < 0.0 and task[i] < lower[i]:
            limit = lower[i] / task[i]
        else:
            continue
        if limit < kappa:
            kappa, binding = limit, [int(i)]
    # mu interval ends: (bound - kappa task) / null, i.e. c + kappa d, lower and upper ends.
    index = np.flatnonzero(moves)
    nm, tm = null[index], task[index]
    low_bound = np.where(nm > 0, lower[index], upper[index])
    high_bound = np.where(nm > 0, upper[index], lower[index])
    if index.size == 0:
        return kappa, -math.inf, math.inf, tuple(binding)
    # The usual case: the interval is not empty at this kappa. Every pair's gap is then >= 0
    # there and at kappa = 0, so (linear in kappa) no crossing lies below it.
    mu_low = float(np.max((low_bound - kappa * tm) / nm))
    mu_high = float(np.min((high_bound - kappa * tm) / nm))
    if mu_low <= mu_high:
        return kappa, mu_low, mu_high, tuple(binding)
    first, second = low_bound / nm, high_bound / nm  # the lower and upper ends at kappa = 0
    slope = -tm / nm
    # Pair (i, j): upper_j - lower_i = (second_j - first_i) + kappa (slope_j - slope_i)
    gap0 = second[None, :] - first[:, None]
    gap_slope = slope[None, :] - slope[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = np.where(gap_slope < 0.0, gap0 / -gap_slope, np.inf)
    if crossing.size and crossing.min() < kappa:
        kappa = float(max(crossing.min(), 0.0))
        i, j = np.unravel_index(int(np.argmin(crossing)), crossing.shape)
        binding = sorted({int(index[i]), int(index[j])})
    # (bound - kappa task) / null rather than c + kappa d: no cancellation of large ends for
    # joints the self-motion barely moves.
    mu_low = float(np.max((low_bound - kappa * tm) / nm))
    mu_high = float(np.min((high_bound - kappa * tm) / nm))
    return kappa, mu_low, max(mu_low, mu_high), tuple(binding)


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
