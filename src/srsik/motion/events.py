"""Locating events inside an integration step: one root finder for every split.

Both integrators split a fixed step where the motion changes character inside it (the elbow
crossing S4 = 0, the end of a path, a joint limit becoming active or inactive) and restart RK4
there; they locate that point on the step's own RK4 sub-step length with this search.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from srsik.method.limits import LimitPolicy, bound_pattern
from srsik.model.arm import SRSArm

if TYPE_CHECKING:
    from srsik.solvers.base import Solution

#: Limit events (a joint reaching or leaving a rate bound) one step may be split at.
MAX_LIMIT_SPLITS = 16
#: A limit event is located to this fraction of the step (bisection on the sub-step length).
LIMIT_EVENT_WIDTH = 1e-10

#: The joint limits' active set of a solution (see :func:`limit_signature`).
LimitSignature = tuple[tuple[int, ...], tuple[int, ...], bool]


def _root_bracket_end(
    function: Callable[[float], float],
    low: float,
    high: float,
    f_low: float,
    f_high: float,
    *,
    width: float,
    tolerance: float | None = None,
) -> float:
    """Regula falsi (Illinois) on a sign change of ``function`` in [low, high]: the end of the
    final bracket on ``f_high``'s side (the first point known past the root) once the bracket
    is narrower than ``width``, or a point where |function| <= ``tolerance``.

    ``f_high`` must be non-zero. A point where ``function`` is exactly 0 is not past the root:
    it closes the bracket from the low side, so the point returned (without ``tolerance``)
    always has ``f_high``'s strict sign. A two-valued ``function`` (+1 / -1: "before" / "after"
    some change) makes this a bisection on where the change happens."""
    high_positive = f_high > 0.0
    side = 0
    for _ in range(60):
        if high - low <= width:
            break
        middle = (low * f_high - high * f_low) / (f_high - f_low)
        if not low < middle < high:
            middle = 0.5 * (low + high)
        f_middle = function(middle)
        if tolerance is not None and abs(f_middle) <= tolerance:
            return middle
        if not (f_middle > 0.0 if high_positive else f_middle < 0.0):
            low, f_low = middle, f_middle
            if side == -1:
                f_high *= 0.5  # Illinois: the end that stays is halved
            side = -1
        else:
            high, f_high = middle, f_middle
            if side == 1:
                f_low *= 0.5
            side = 1
    return high


def limit_policy(solver: object) -> LimitPolicy | None:
    """The solver's limit policy if it acts (an arm with position or velocity limits)."""
    policy, arm = getattr(solver, "limits", None), getattr(solver, "arm", None)
    if not isinstance(policy, LimitPolicy) or not isinstance(arm, SRSArm):
        return None
    if arm.position_limits is None and arm.velocity_limits is None:
        return None
    return policy


def limit_signature(solution: Solution, policy: LimitPolicy) -> LimitSignature:
    """The joint limits' active set of a solution: the joints that bound kappa, which rate
    bound each joint is on (:func:`srsik.method.limits.bound_pattern`) and whether the avoidance
    self-motion is at its speed. While it is constant along a motion the rates are smooth in q;
    where it changes they can have a kink or a jump, and an integrator splits its step there."""
    limits = solution.limits
    pattern = bound_pattern(solution.arm, solution.q, solution.qdot, policy)
    speed = policy.self_motion_speed
    saturated = speed > 0.0 and abs(limits.self_motion_rate) == speed
    return limits.limiting_joints, pattern, saturated
