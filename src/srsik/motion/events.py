"""The events an integration step is split at: a change of the joint limits' active set.

The integrator (:mod:`srsik.motion.integrator`) splits a fixed step where the motion changes
character inside it (the elbow crossing S4 = 0, the end of a path, a joint limit becoming
active or inactive) and restarts RK4 there; it locates that point on the step's own RK4
sub-step length with the library's root finder (:func:`srsik.method.roots.bracket_root`).
"""

from __future__ import annotations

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
