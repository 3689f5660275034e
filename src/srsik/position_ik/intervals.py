"""The exact set of arm angles at which one branch of a pose keeps every joint in its limits.

Construction (``docs/position_ik.md`` section 3). On a branch every joint angle is a function of
psi of one of two types (:mod:`srsik.position_ik.closed_form`): q = atan2(N(psi), D(psi)) (joints 1,
3, 5, 7) or q = +-arccos(X(psi)) (joints 2, 6), with N, D, X each of the form
a sin psi + b cos psi + c (Shimizu et al., IEEE T-RO 2008; Faria et al., Mechanism and Machine
Theory 121, 2018, section 5). Joint 4 does not depend on psi. The joint reaches a limit value m
(a limit in the model's terms, modulo 2 pi) only where

    N cos m - D sin m = 0   (atan2 type)      or      X = cos m   (arccos type),

both of the form a sin psi + b cos psi + c = 0, solved in closed form:
psi = atan2(a, b) +- arccos(-c / hypot(a, b)). These equations also hold at q = m + pi and at
q = -m: extra breakpoints, harmless. The only other places where a joint angle can jump are
where its branch is undefined (sin q2 = 0 or sin q6 = 0: the stationary points of X at which
|X| = 1), added as breakpoints. Between two consecutive breakpoints every joint is continuous
and crosses no limit, so the whole sub-interval is feasible or not: one evaluation at its
midpoint decides. Feasible neighbours are merged, except across a point where the branch is
undefined (that point is not in the set).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import wrap_angle
from srsik.position_ik.closed_form import (
    Branch,
    SelfMotion,
    check_branch,
    inside_limits,
    self_motion,
)
from srsik.position_ik.compiled import branch_number, kernels, plain_parameters

#: A branch counts as undefined at a stationary point of X = cos q2 (or cos q6) where
#: sin q2 = sqrt(1 - X^2) is below this (an exact zero computes as ~sqrt(eps)).
SINGULAR_SPAN = 1e-7

_TWO_PI = 2.0 * math.pi


def sinusoid_roots(a: float, b: float, c: float) -> list[float]:
    """The psi in (-pi, pi] with a sin psi + b cos psi + c = 0 (none, one or two)."""
    amplitude = math.hypot(a, b)
    if amplitude == 0.0 or abs(c) > amplitude:
        return []
    phase = math.atan2(a, b)
    spread = math.acos(max(-1.0, min(1.0, -c / amplitude)))
    return [float(x) for x in wrap_angle(np.array([phase - spread, phase + spread]))]


def _limit_values(arm: SRSArm, joint: int) -> list[float]:
    """The joint's finite limits as model angles (empty where the joint can turn a full
    circle inside its limits or has none)."""
    if arm.position_limits is None:
        return []
    lower, upper = arm.position_limits[joint]
    if not upper - lower < _TWO_PI:
        return []
    sign, offset = arm.joint_signs[joint], arm.joint_offsets[joint]
    return [sign * lower + offset, sign * upper + offset]


def _joint_breakpoints(motion: SelfMotion, terms: np.ndarray, start: int) -> list[float]:
    """Limit crossings of the three joints whose rotation is ``terms`` (3, 3, 3), the first
    of them model joint ``start``."""
    points: list[float] = []
    rows = ((1, 2), (0, 2)), None, ((2, 1), (2, 0))
    for offset in range(3):
        for m in _limit_values(motion.arm, start + offset):
            cos, sin = math.cos(m), math.sin(m)
            if offset == 1:  # X = R_22 = cos m
                coefficients = terms[:, 2, 2] - np.array([0.0, 0.0, cos])
            else:
                (ni, nj), (di, dj) = rows[offset]  # type: ignore[misc]
                numerator = terms[:, ni, nj]
                denominator = terms[:, di, dj] * (-1.0 if offset == 2 else 1.0)
                coefficients = numerator * cos - denominator * sin
            points += sinusoid_roots(*(float(x) for x in coefficients))
    return points


def _singular_points(terms: np.ndarray) -> list[float]:
    """The psi where X = R_22 (a sin + b cos + c) reaches +-1: the branch undefined."""
    a, b, c = (float(x) for x in terms[:, 2, 2])
    phase = math.atan2(a, b)
    points = []
    for psi in (phase, phase + math.pi):
        value = a * math.sin(psi) + b * math.cos(psi) + c
        if math.sqrt(max(0.0, 1.0 - value * value)) <= SINGULAR_SPAN:
            points.append(float(wrap_angle(np.array([psi]))[0]))
    return points


def _merge(
    edges: np.ndarray, feasible: np.ndarray, singular: set[float]
) -> list[tuple[float, float]]:
    """Consecutive feasible pieces [edges[i], edges[i + 1]] joined, except at singular edges."""
    intervals: list[tuple[float, float]] = []
    for i in np.flatnonzero(feasible):
        low, high = float(edges[i]), float(edges[i + 1])
        if intervals and intervals[-1][1] == low and low not in singular:
            intervals[-1] = (intervals[-1][0], high)
        else:
            intervals.append((low, high))
    return intervals


def feasible_arm_angles(
    arm: SRSArm, pose: ArrayLike, branch: Branch, *, backend: str = "auto"
) -> list[tuple[float, float]]:
    """The arm angles (rad) at which :func:`srsik.position_ik.ik` of ``pose`` on ``branch`` has
    every joint inside ``arm.position_limits`` (up to a 2 pi shift), as sorted disjoint intervals
    (low, high) within [-pi, pi].

    A set that contains psi = pi is returned as two pieces, (low, pi) and (-pi, high); the whole
    circle is [(-pi, pi)]. Points where the branch is undefined (joint 2 or 6 at sin = 0) split
    the set and are not in it. Without position limits the answer is the whole circle minus
    those points. The ends are exact up to round-off in the limit-crossing equations (about
    1e-15 rad, sqrt(eps) where a joint is stationary at its limit).

    Args:
        pose: world pose (4, 4) of the TCP as :meth:`SRSArm.fk` returns it.
        branch: (shoulder, elbow, wrist) signs, :func:`srsik.position_ik.branch`.
        backend: ``"auto"`` (compiled when numba is installed), ``"compiled"`` or ``"numpy"``
            (the reference).

    Raises:
        InvalidInputError: a bad ``pose`` or ``branch``.
        InvalidParameterError: an unknown ``backend``, or ``"compiled"`` without numba.
        UnreachableError: the pose has no arm angle on this branch (as
        :func:`srsik.position_ik.ik`).
    """
    p = plain_parameters(backend, arm, pose)
    number = None if p is None else branch_number(branch)
    if number is not None:
        module = kernels()
        out = np.empty((module.MAX_EDGES, 2))
        count = module.feasible_one(pose, number, p, out)
        if count >= 0:
            return [(low, high) for low, high in out[:count].tolist()]
    check_arm(arm)
    motion = self_motion(arm, pose, check_branch(branch))
    joints, _ = motion.robot_joints(np.array([0.0]))
    if not _elbow_inside(arm, joints):
        return []
    singular = _singular_points(motion.shoulder) + _singular_points(motion.wrist)
    points = _joint_breakpoints(motion, motion.shoulder, 0)
    points += _joint_breakpoints(motion, motion.wrist, 4)
    edges = np.unique(np.clip(np.array([-math.pi, math.pi, *points, *singular]), -math.pi, math.pi))
    middles = 0.5 * (edges[:-1] + edges[1:])
    theta, spans = motion.robot_joints(middles)
    feasible = inside_limits(arm, theta) & np.all(spans > 0.0, axis=1)
    return _merge(edges, feasible, set(singular))


def _elbow_inside(arm: SRSArm, joints: np.ndarray) -> bool:
    """Whether joint 4 (independent of psi) is inside its limits up to a 2 pi shift."""
    if arm.position_limits is None:
        return True
    lower, upper = arm.position_limits[3]
    return bool(lower <= joints[0, 3] <= upper)
