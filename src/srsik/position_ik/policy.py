"""A joint-limit policy that steers the arm angle with the exact feasible intervals.

At a configuration q the flange pose T = ``arm.fk(q)`` and the branch of q fix every joint as a
function of the arm angle psi alone; :func:`srsik.position_ik.feasible_arm_angles` gives the
exact set of psi at which every joint of that branch is inside ``arm.position_limits``
(``docs/position_ik.md`` section 3). The policy keeps psi inside the piece of that set that holds
it, at least ``margin`` from the piece's ends (in the spirit of Faria et al., Mechanism and
Machine Theory 121, 2018): the target is psi itself where it is that far inside, the nearest
point ``margin`` inside otherwise (the midpoint of a piece narrower than 2 margin), and the
requested rate is ``gain * (target - psi)``, at most ``max_rate``. The velocity-level solver
achieves it with the self-motion, the flange still moving with b * twist exactly
(``SingularityConsistentSolver.solve(q, twist, arm_angle_rate=...)``, ``docs/derivation.md``
section 27); :meth:`ArmAngleInterval.command` turns any command for :func:`srsik.simulate` into
one that carries the rate (``docs/derivation.md``, section "Keeping the arm angle inside its
feasible interval").

Angles are in radians, the arm angle that of :func:`srsik.model.arm_angle.arm_angle` (robot
joint angles q, the pose in the world frame as :meth:`SRSArm.fk` returns it), rates in rad/s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.arm_angle import arm_angle
from srsik.paths.commands import Command, CommandSample
from srsik.position_ik.arm_angle import branch
from srsik.position_ik.intervals import feasible_arm_angles

_TWO_PI = 2.0 * math.pi

#: An arc of the circle of arm angles: (start, length), start in [-pi, pi], length in
#: (0, 2 pi]; it holds start + s for 0 <= s <= length.
Arc = tuple[float, float]


def arcs(intervals: list[tuple[float, float]]) -> list[Arc]:
    """The feasible intervals of :func:`feasible_arm_angles` as arcs of the circle.

    A set that contains psi = pi comes as two pieces (low, pi) and (-pi, high): they are one
    arc (low, pi - low + high + pi). The whole circle [(-pi, pi)] is the arc (-pi, 2 pi).
    """
    pieces = [(float(low), float(high)) for low, high in intervals]
    if len(pieces) >= 2 and pieces[0][0] == -math.pi and pieces[-1][1] == math.pi:
        first, last = pieces.pop(0), pieces.pop()
        pieces.append((last[0], first[1] + _TWO_PI))
    return [(low, high - low) for low, high in pieces]


def arc_target(arcs_: list[Arc], psi: float, margin: float) -> float | None:
    """The wrapped step target - psi (rad) of the policy at arm angle ``psi``, or None for an
    empty set.

    Inside an arc: 0 where psi is at least ``margin`` from both ends (none for the whole
    circle), else the step to the point ``margin`` inside the nearer end (to the midpoint of an
    arc shorter than 2 margin). Outside every arc: the step to the point ``margin`` (or half
    the length) inside the nearest end of the nearest arc, the short way round.
    """
    best: float | None = None
    for start, length in arcs_:
        offset = (psi - start) % _TWO_PI  # in [0, 2 pi)
        if length >= _TWO_PI:
            return 0.0
        inset = min(margin, 0.5 * length)
        if offset <= length:  # inside (ends included)
            return min(max(offset, inset), length - inset) - offset
        ahead = _TWO_PI - offset  # forwards to the start
        behind = offset - length  # backwards to the end
        step = ahead + inset if ahead <= behind else -(behind + inset)
        if best is None or abs(step) < abs(best):
            best = step
    return best


class ArmAngleInterval:
    """Keeps psi inside its current feasible interval, ``margin`` from the ends.

    Args:
        arm: The arm (its ``position_limits`` define the feasible set; without limits only the
            points where the branch is undefined, sin q2 = 0 or sin q6 = 0, end the intervals).
        margin: How far inside the interval's ends to keep psi, rad, >= 0 and < pi.
        gain: The feedback gain, 1/s (> 0); with a step dt keep gain * dt well below 1.
        max_rate: The largest |rate| requested, rad/s (> 0), or None for no bound (the solver
            still bounds the self-motion by its ``arm_angle_self_motion_speed``).

    Raises:
        InvalidParameterError: a bad ``arm``, ``margin``, ``gain`` or ``max_rate``, naming it.
    """

    def __init__(
        self,
        arm: SRSArm,
        margin: float = 0.2,
        gain: float = 5.0,
        max_rate: float | None = None,
    ) -> None:
        check_arm(arm)
        self.arm = arm
        self.margin = check_real(
            margin, "margin", minimum=0.0, allow_minimum=True, maximum=math.pi, unit=" rad"
        )
        if self.margin == math.pi:
            raise InvalidParameterError("margin", margin, "must be < pi rad")
        self.gain = check_real(gain, "gain", minimum=0.0, unit=" 1/s")
        self.max_rate = (
            None
            if max_rate is None
            else check_real(max_rate, "max_rate", minimum=0.0, unit=" rad/s")
        )

    def __repr__(self) -> str:
        return (
            f"ArmAngleInterval(margin={self.margin:g}, gain={self.gain:g}, "
            f"max_rate={self.max_rate!r})"
        )

    def intervals(self, q: np.ndarray) -> list[tuple[float, float]]:
        """The feasible arm-angle intervals (rad, within [-pi, pi]) of q's pose and branch."""
        q = as_vector(q, "q", (7,))
        return feasible_arm_angles(self.arm, self.arm.fk(q), branch(self.arm, q))

    def rate(self, q: np.ndarray) -> float | None:
        """The arm-angle rate (rad/s) to request at robot joint angles ``q`` ((7,), rad), or
        None where the intervals give no request and the solver's own joint-limit policy acts.

        gain * (target - psi) with the step target - psi of :func:`arc_target` (the short way
        round), clipped to +-``max_rate``; 0 (psi held) inside the interval and at least
        ``margin`` from its ends. None where the feasible set is empty (no arm angle of this
        branch keeps the joints inside, e.g. joint 4, which psi does not move, is outside its
        limits) or is the whole circle, and where psi or the branch is undefined (the elbow
        straight or folded, the wrist centre on the joint-1 axis line, joint 2 or 6 at
        sin = 0 exactly, as at a home pose with q6 = 0).

        Raises:
            InvalidInputError: a bad ``q``.
        """
        q = as_vector(q, "q", (7,))
        try:
            psi = arm_angle(self.arm, q)
            intervals = self.intervals(q)
        except InvalidInputError:  # psi or the branch undefined: no request
            return None
        pieces = arcs(intervals)
        if not pieces or any(length >= _TWO_PI for _, length in pieces):
            return None  # empty, or the whole circle: nothing for the intervals to keep
        step = arc_target(pieces, psi, self.margin)
        if step is None:
            return None
        rate = self.gain * step
        if self.max_rate is not None:
            rate = max(-self.max_rate, min(self.max_rate, rate))
        return float(rate)

    def command(self, command: Command) -> ArmAngleCommand:
        """``command`` with this policy's rate on every sample (see :class:`ArmAngleCommand`).

        Raises:
            InvalidParameterError: ``command`` is not callable.
        """
        return ArmAngleCommand(self, command)


class ArmAngleCommand:
    """A command whose samples carry the arm-angle rate of an :class:`ArmAngleInterval`.

    ``command(t, q)`` returns the wrapped command's sample (a vector becomes a
    :class:`CommandSample` with it as ``value``) with ``arm_angle_rate = policy.rate(q)``. Any
    other attribute (``reference_pose``, ``deviations``, ... of the wrapped command) is the
    wrapped command's, so the metrics of :mod:`srsik.motion.metrics` measure the run against the
    same path.

    Raises:
        InvalidParameterError: ``command`` is not callable; at a call, naming ``command``, a
            sample that already carries an ``arm_angle_rate``.
    """

    def __init__(self, policy: ArmAngleInterval, command: Command) -> None:
        if not isinstance(policy, ArmAngleInterval):
            raise InvalidParameterError("policy", policy, "must be an ArmAngleInterval")
        if not callable(command):
            raise InvalidParameterError("command", command, "must be callable: command(t, q)")
        self.policy = policy
        self.inner = command

    def __call__(self, t: float, q: np.ndarray) -> CommandSample:
        sample = self.inner(t, q)
        rate = self.policy.rate(q)
        if isinstance(sample, CommandSample):
            if sample.arm_angle_rate is not None:
                raise InvalidParameterError("command", sample, "already carries an arm_angle_rate")
            return dataclasses.replace(sample, arm_angle_rate=rate)
        return CommandSample(np.asarray(sample, dtype=float), arm_angle_rate=rate)

    def __getattr__(self, name: str) -> Any:
        if name in ("inner", "policy") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.inner, name)
