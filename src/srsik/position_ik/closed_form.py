"""Closed-form position-level IK of an S-R-S arm for a pose, an arm angle and a branch.

Derivation (``docs/position_ik.md`` section 2). The wrist centre W = p - d_wf z_7 fixes
r = |W - S| and, by the law of cosines, C4 = (r^2 - d_se^2 - d_ew^2) / (2 d_se d_ew); the elbow
sign picks the sign of q4. For psi = 0 the elbow lies in the reference plane towards +z, so the
upper-arm frame {3} is, in the arm-angle frame (u, v, w) of :mod:`srsik.position_ik.arm_angle`,

    R_3^0 = [s4 (sin a u - cos a v), -s4 w, cos a u + sin a v],

with a the angle at the shoulder (cos a = (d_se + d_ew C4)/r, sin a = d_ew |S4|/r) and s4 the
sign of S4. Turning the elbow by psi about u turns the whole triangle:
R_03(psi) = Rot(u, psi) R_3^0 = A sin psi + B cos psi + C with A = [u]x R_3^0,
B = (I - u u^T) R_3^0, C = u u^T R_3^0 (the form of Shimizu et al. 2008). The wrist follows from
R_47 = Ry(q4)^T R_03^T R_07 = A_w sin psi + B_w cos psi + C_w. Joints 1-3 and 5-7 are the ZYZ
Euler angles of R_03 and R_47 with the sign of sin q2 (shoulder) and sin q6 (wrist) chosen:

    q1 = atan2(s R_12, s R_02), q2 = s arccos R_22, q3 = atan2(s R_21, -s R_20).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_scalar
from srsik.exceptions import InvalidInputError, UnreachableError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import wrap_angle
from srsik.position_ik.arm_angle import DEGENERACY, SIGN_JOINTS, model_pose, shoulder_wrist_frame
from srsik.position_ik.compiled import branch_number, kernels, plain_parameters

Branch = tuple[int, int, int]

#: The eight branches (shoulder, elbow, wrist) in the order :func:`ik_all` returns them.
BRANCHES: tuple[Branch, ...] = tuple((s, e, w) for s, e, w in product((1, -1), repeat=3))

_TWO_PI = 2.0 * math.pi


def check_branch(value: object) -> Branch:
    """``value`` as a (shoulder, elbow, wrist) triple of +-1 ints, or InvalidInputError."""
    items = tuple(value) if isinstance(value, (tuple, list, np.ndarray)) else ()
    signs = [
        int(s)
        for s in items
        if isinstance(s, numbers.Integral) and not isinstance(s, bool) and s in (1, -1)
    ]
    if len(items) != 3 or len(signs) != 3:
        raise InvalidInputError(
            "branch", f"must be a (shoulder, elbow, wrist) triple of +1/-1, got {value!r}"
        )
    return (signs[0], signs[1], signs[2])


@dataclass(frozen=True)
class SelfMotion:
    """One branch's joint angles as functions of the arm angle psi, for one pose.

    Attributes:
        shoulder: (3, 3, 3): A, B, C with R_03(psi) = A sin psi + B cos psi + C (model).
        wrist: (3, 3, 3): the same for R_47(psi).
        q4: The model elbow angle, rad (independent of psi).
        sines: The model signs of sin q2 and sin q6 (+-1.0).
        arm: The arm (its joint convention and limits).
    """

    shoulder: np.ndarray
    wrist: np.ndarray
    q4: float
    sines: tuple[float, float]
    arm: SRSArm

    def rotations(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """R_03 and R_47 at the arm angles ``psi`` (n,): (n, 3, 3) each."""
        sin, cos = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
        shoulder = sin * self.shoulder[0] + cos * self.shoulder[1] + self.shoulder[2]
        wrist = sin * self.wrist[0] + cos * self.wrist[1] + self.wrist[2]
        return shoulder, wrist

    def model_joints(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Model joint angles (n, 7), rad, at the arm angles ``psi`` (n,), and the (n, 2)
        values |sin q2|, |sin q6| (zero where the branch is undefined)."""
        shoulder, wrist = self.rotations(psi)
        joints = np.empty((len(psi), 7))
        spans = np.empty((len(psi), 2))
        for start, rotation, sign, column in ((0, shoulder, self.sines[0], 0),) + (
            (4, wrist, self.sines[1], 1),
        ):
            span = np.hypot(rotation[:, 0, 2], rotation[:, 1, 2])
            joints[:, start] = np.arctan2(sign * rotation[:, 1, 2], sign * rotation[:, 0, 2])
            joints[:, start + 1] = np.arctan2(sign * span, rotation[:, 2, 2])
            joints[:, start + 2] = np.arctan2(sign * rotation[:, 2, 1], -sign * rotation[:, 2, 0])
            spans[:, column] = span
        joints[:, 3] = self.q4
        return joints, spans

    def robot_joints(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The robot's joint angles (n, 7), rad, wrapped by :func:`wrap_into_limits`, and the
        spans of :meth:`model_joints`."""
        joints, spans = self.model_joints(psi)
        signs, offsets = np.array(self.arm.joint_signs), np.array(self.arm.joint_offsets)
        return wrap_into_limits(self.arm, signs * (joints - offsets)), spans


def wrap_into_limits(arm: SRSArm, theta: np.ndarray) -> np.ndarray:
    """Robot joint angles (..., 7), rad, each moved by a multiple of 2 pi: its principal value
    in (-pi, pi] when that is inside the joint's limits, else the shift inside them nearest
    the principal value (the lowest above the lower limit; with no lower limit, the highest
    below the upper one), else (no shift fits) the principal value."""
    principal = wrap_angle(theta)
    if arm.position_limits is None:
        return principal
    lower, upper = np.asarray(arm.lower_limits), np.asarray(arm.upper_limits)
    with np.errstate(invalid="ignore"):  # inf - inf for an unlimited joint
        up = principal + _TWO_PI * np.ceil((lower - principal) / _TWO_PI)
        down = principal - _TWO_PI * np.ceil((principal - upper) / _TWO_PI)
    inside = (principal >= lower) & (principal <= upper)
    shifted = np.where(np.isfinite(lower), up, down)
    fits = np.isfinite(shifted) & (shifted >= lower) & (shifted <= upper)
    return np.where(inside, principal, np.where(fits, shifted, principal))


def inside_limits(arm: SRSArm, theta: np.ndarray) -> np.ndarray:
    """Per row of robot joint angles (n, 7), whether every joint has a 2 pi shift inside its
    limits (all True without limits)."""
    if arm.position_limits is None:
        return np.ones(len(theta), dtype=bool)
    wrapped = wrap_into_limits(arm, theta)
    lower, upper = np.asarray(arm.lower_limits), np.asarray(arm.upper_limits)
    return np.all((wrapped >= lower) & (wrapped <= upper), axis=1)


def _elbow_triangle(arm: SRSArm, r: float) -> tuple[float, float, float, float]:
    """(C4, |S4|, cos a, sin a) for the shoulder-wrist distance r, or UnreachableError."""
    d3, d5 = arm.d_se, arm.d_ew
    outer, inner = d3 + d5, abs(d3 - d5)
    values = (("r", r), ("inner_reach", inner), ("outer_reach", outer))
    if r > outer:
        detail = f"the wrist centre is {r:.9g} m from the shoulder, beyond {outer:.9g} m"
        raise UnreachableError("pose", "out_of_reach", detail, values)
    if r < inner:
        detail = f"the wrist centre is {r:.9g} m from the shoulder, inside {inner:.9g} m"
        raise UnreachableError("pose", "inside_inner_boundary", detail, values)
    # 1 - C4 and 1 + C4 as products of differences: accurate near the boundaries.
    below = (outer - r) * (outer + r) / (2.0 * d3 * d5)
    above = (r - inner) * (r + inner) / (2.0 * d3 * d5)
    s4 = math.sqrt(below * above)
    if s4 * d5 <= DEGENERACY * d3:
        raise UnreachableError(
            "pose",
            "elbow_straight",
            "the wrist centre is on the reach boundary: the elbow is straight or folded, the "
            "arm angle and the elbow branch are undefined",
            values,
        )
    c4 = 1.0 - below
    return c4, s4, (d3 + d5 * c4) / r, d5 * s4 / r


@dataclass(frozen=True)
class PoseGeometry:
    """What a pose fixes for every branch: the model flange rotation R_07 (3, 3), the arm-angle
    frame [u v w] (3, 3) and the elbow triangle (C4, |S4|, cos a, sin a)."""

    rotation: np.ndarray
    frame: np.ndarray
    triangle: tuple[float, float, float, float]


def pose_geometry(arm: SRSArm, pose: ArrayLike) -> PoseGeometry:
    """The :class:`PoseGeometry` of a pose as :meth:`SRSArm.fk` returns it (4, 4).

    Raises:
        UnreachableError: the pose is out of reach, inside the inner boundary, on it (elbow
            straight), or its wrist centre on the joint-1 axis line (no arm angle).
    """
    rotation, position = model_pose(arm, pose)
    frame, r = shoulder_wrist_frame(arm, position - arm.d_wf * rotation[:, 2])
    return PoseGeometry(rotation, frame, _elbow_triangle(arm, r))


def branch_motion(arm: SRSArm, geometry: PoseGeometry, branch: Branch) -> SelfMotion:
    """The :class:`SelfMotion` of a pose's geometry on ``branch`` (a checked triple)."""
    c4, s4, cos_a, sin_a = geometry.triangle
    signs = [branch[i] * arm.joint_signs[j] for i, j in enumerate(SIGN_JOINTS)]
    frame = geometry.frame
    u, v, w = frame[:, 0], frame[:, 1], frame[:, 2]
    upper = np.column_stack(
        [signs[1] * (sin_a * u - cos_a * v), -signs[1] * w, cos_a * u + sin_a * v]
    )
    skew = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    along = np.outer(u, u)
    shoulder = np.stack([skew @ upper, upper - along @ upper, along @ upper])
    q4 = signs[1] * math.atan2(s4, c4)
    c, s = math.cos(q4), math.sin(q4)
    elbow_t = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])  # Ry(q4)^T
    wrist = np.stack([elbow_t @ term.T @ geometry.rotation for term in shoulder])
    return SelfMotion(shoulder, wrist, q4, (float(signs[0]), float(signs[2])), arm)


def self_motion(arm: SRSArm, pose: ArrayLike, branch: Branch) -> SelfMotion:
    """The :class:`SelfMotion` of a pose (as :meth:`SRSArm.fk` returns it) on ``branch``.

    Raises:
        UnreachableError: as :func:`pose_geometry`.
    """
    return branch_motion(arm, pose_geometry(arm, pose), branch)


def _check_spans(spans: np.ndarray, psi: float) -> None:
    for column, (reason, joint) in enumerate((("shoulder_singular", 2), ("wrist_singular", 6))):
        if spans[0, column] <= DEGENERACY:
            raise UnreachableError(
                "branch",
                reason,
                f"joint {joint} is at sin = 0 for this arm angle: the branch is undefined",
                (("arm_angle", psi), (f"sin_q{joint}", float(spans[0, column]))),
            )


def ik(
    arm: SRSArm, pose: ArrayLike, arm_angle: float, branch: Branch, *, backend: str = "auto"
) -> np.ndarray:
    """The robot's joint angles (7,), rad, that put the TCP at ``pose`` with the arm angle
    ``arm_angle`` (rad, :func:`srsik.position_ik.arm_angle`) on ``branch`` ((shoulder, elbow, wrist)
    signs, :func:`srsik.position_ik.branch`).

    Args:
        pose: world pose (4, 4) of the TCP as :meth:`SRSArm.fk` returns it (the flange
            without a tool), metres.

    Each joint is wrapped into its limits where a 2 pi shift allows (:func:`wrap_into_limits`);
    the answer may still be outside them (:func:`feasible_arm_angles` gives where it is not).

    ``backend``: ``"auto"`` (compiled when numba is installed), ``"compiled"`` or ``"numpy"``
    (the reference); both give the same angles to round-off.

    Raises:
        InvalidInputError: a bad ``pose``, ``arm_angle`` or ``branch``.
        InvalidParameterError: an unknown ``backend``, or ``"compiled"`` without numba.
        UnreachableError: the pose out of reach or inside the inner boundary, the elbow
            straight, the wrist centre on the joint-1 axis line, or joint 2 or 6 at sin = 0
            for this arm angle (reason in ``.reason``).
    """
    p = plain_parameters(backend, arm, pose)
    if p is not None and isinstance(arm_angle, float):
        number = branch_number(branch)
        if number is not None:
            q = np.empty(7)
            if kernels().ik_one(pose, arm_angle, number, p, q) == 0:
                return q
    check_arm(arm)
    psi = as_scalar(arm_angle, "arm_angle")
    motion = self_motion(arm, pose, check_branch(branch))
    sin, cos = math.sin(psi), math.cos(psi)
    first = _euler_zyz(
        sin * motion.shoulder[0] + cos * motion.shoulder[1] + motion.shoulder[2], motion.sines[0]
    )
    last = _euler_zyz(
        sin * motion.wrist[0] + cos * motion.wrist[1] + motion.wrist[2], motion.sines[1]
    )
    _check_spans(np.array([[first[3], last[3]]]), psi)
    model = np.array([*first[:3], motion.q4, *last[:3]])
    return wrap_into_limits(arm, np.array(arm.joint_signs) * (model - np.array(arm.joint_offsets)))


def ik_all(
    arm: SRSArm, pose: ArrayLike, arm_angle: float, *, backend: str = "auto"
) -> list[tuple[Branch, np.ndarray]]:
    """Every branch's :func:`ik` for ``pose`` and ``arm_angle``: (branch, q) pairs in the
    order of :data:`BRANCHES`; eight unless joint 2 or 6 is at sin = 0 for this arm angle
    (then the branches it makes undefined are left out). ``backend``: as :func:`ik`.

    Raises:
        InvalidInputError, InvalidParameterError, UnreachableError: as :func:`ik` for the pose
            (not for a branch).
    """
    p = plain_parameters(backend, arm, pose)
    if p is not None and isinstance(arm_angle, float):
        joints, defined = np.empty((8, 7)), np.empty(8, dtype=np.bool_)
        if kernels().ik_all_one(pose, arm_angle, p, joints, defined) == 0:
            return [(BRANCHES[k], joints[k]) for k, ok in enumerate(defined.tolist()) if ok]
    check_arm(arm)
    psi = as_scalar(arm_angle, "arm_angle")
    return _all_branches(arm, pose_geometry(arm, pose), psi)


def _all_branches(
    arm: SRSArm, geometry: PoseGeometry, psi: float
) -> list[tuple[Branch, np.ndarray]]:
    """The reference :func:`ik_all` of a pose's geometry at the arm angle ``psi``."""
    sin, cos = math.sin(psi), math.cos(psi)
    rotations = {}
    for elbow in (1, -1):
        # R_03 and R_47 depend on the elbow sign only; the other two pick the decomposition.
        motion = branch_motion(arm, geometry, (1, elbow, 1))
        shoulder = sin * motion.shoulder[0] + cos * motion.shoulder[1] + motion.shoulder[2]
        wrist = sin * motion.wrist[0] + cos * motion.wrist[1] + motion.wrist[2]
        rotations[elbow] = (shoulder, wrist, motion.q4)
    rows: list[list[float]] = []
    valid: list[bool] = []
    for signs in BRANCHES:
        shoulder, wrist, q4 = rotations[signs[1]]
        first = _euler_zyz(shoulder, signs[0] * arm.joint_signs[1])
        last = _euler_zyz(wrist, signs[2] * arm.joint_signs[5])
        rows.append([*first[:3], q4, *last[:3]])
        valid.append(first[3] > DEGENERACY and last[3] > DEGENERACY)
    theta = np.array(arm.joint_signs) * (np.array(rows) - np.array(arm.joint_offsets))
    joints = wrap_into_limits(arm, theta)
    return [(signs, joints[k]) for k, signs in enumerate(BRANCHES) if valid[k]]


def _euler_zyz(rotation: np.ndarray, sign: float) -> tuple[float, float, float, float]:
    """ZYZ Euler angles (a, b, c) of a rotation (3, 3) with sin b of ``sign``, and |sin b|
    (the same operations as :meth:`SelfMotion.model_joints`, on one rotation)."""
    r02, r12, r22 = float(rotation[0, 2]), float(rotation[1, 2]), float(rotation[2, 2])
    span = math.hypot(r02, r12)
    return (
        math.atan2(sign * r12, sign * r02),
        math.atan2(sign * span, r22),
        math.atan2(sign * float(rotation[2, 1]), -sign * float(rotation[2, 0])),
        span,
    )
