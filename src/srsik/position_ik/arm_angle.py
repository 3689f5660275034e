"""The arm angle psi and the configuration signs (shoulder, elbow, wrist) of an S-R-S arm.

Definitions (``docs/notes/ik.md`` section 1). Let S be the shoulder centre, W the wrist centre,
E the elbow centre, u = (W - S)/|W - S| the shoulder-wrist direction and z the joint-1 axis (the
model base z axis). The reference plane is that of the virtual arm with joint 3 = 0 reaching the
same wrist position (Shimizu et al., IEEE T-RO 24(5), 2008): with q3 = 0 the whole arm lies in
the plane through z and W, so the reference plane is the plane through S spanned by z and u.
Its in-plane unit normal to u is v = (z - (z.u) u)/|z - (z.u) u| and w = u x v completes the
right-handed frame (u, v, w). The arm angle is

    psi = atan2((E - S).w, (E - S).v) in (-pi, pi],

the angle, right-handed about u, from the reference plane's "elbow up" half (psi = 0: the
elbow on the side of +z) to the plane S-E-W. It is the same angle for all eight solutions of a
pose (it fixes the elbow point); of the two elbow positions of the virtual arm, psi = 0 is the
one nearer +z and psi = pi the other one. It is undefined where W = S, where u is parallel to z
(the wrist centre on the joint-1 axis line) and where the elbow is straight or folded (E on the
shoulder-wrist line).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_pose, as_vector
from srsik.exceptions import InvalidInputError, UnreachableError
from srsik.model.arm import SRSArm, check_arm, triangle_legs
from srsik.model.rotations import shoulder_rotation

#: Below this, |z - (z.u) u| (dimensionless), the elbow's distance from the shoulder-wrist
#: line (relative to d_se) and |W - S| (relative to d_se + d_ew) count as zero: the reference
#: plane or the arm angle is undefined.
DEGENERACY = 1e-12

#: Which model joint's sign defines each configuration sign: joint 2 (shoulder), joint 4
#: (elbow) and joint 6 (wrist), 0-based indices.
SIGN_JOINTS = (1, 3, 5)
_SIGN_NAMES = ("shoulder", "elbow", "wrist")


def model_pose(arm: SRSArm, pose: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The model flange rotation (3, 3) and position (3,), m, in the model base frame, of a
    world pose as :meth:`SRSArm.fk` returns it (the TCP with a tool, the flange without)."""
    flange = arm.flange_from_tcp(as_pose(pose, "pose"))
    rotation, position = flange[:3, :3], flange[:3, 3]
    if arm.base_pose is not None:
        base = np.array(arm.base_pose)
        rotation = base[:3, :3].T @ rotation
        position = base[:3, :3].T @ (position - base[:3, 3])
    if arm.tip_rotation is not None:
        rotation = rotation @ np.array(arm.tip_rotation).T
    return rotation, position


def shoulder_wrist_frame(
    arm: SRSArm, wrist: np.ndarray, argument: str = "pose"
) -> tuple[np.ndarray, float]:
    """The frame [u v w] (3, 3, columns) of the arm angle and r = |W - S| (m) for the model
    wrist centre ``wrist`` (3,), model base frame.

    Raises:
        UnreachableError: W = S (|W - S| <= DEGENERACY (d_se + d_ew)), or W on the joint-1
            axis line (no reference plane).
    """
    relative = wrist - np.array([0.0, 0.0, arm.d_bs])
    r = float(np.linalg.norm(relative))
    if r <= DEGENERACY * arm.outer_reach:
        raise UnreachableError(
            argument, "wrist_at_shoulder", "the wrist centre is at the shoulder", (("r", r),)
        )
    u = relative / r
    normal = np.array([-u[2] * u[0], -u[2] * u[1], 1.0 - u[2] * u[2]])
    size = math.hypot(u[0], u[1])  # |z - (z.u) u| = |u x z|
    if size <= DEGENERACY:
        raise UnreachableError(
            argument,
            "reference_plane_undefined",
            "the wrist centre lies on the joint-1 axis line through the shoulder: the "
            "reference plane (and so the arm angle) is undefined",
            (("r", r), ("distance_from_axis", size * r)),
        )
    v = normal / size
    w = np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
    return np.column_stack([u, v, w]), r


def _model_points(arm: SRSArm, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model angles (7,) and the elbow and wrist centres (3,) in the model base frame."""
    model = np.asarray(arm.to_model(as_vector(q, "q", (7,))), dtype=float)
    rotation = shoulder_rotation(model)
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    along, lateral = triangle_legs(arm, float(model[3]))
    elbow = shoulder + arm.d_se * rotation[:, 2]
    wrist = shoulder + rotation @ np.array([lateral, 0.0, along])
    return model, elbow, wrist


def arm_angle(arm: SRSArm, q: ArrayLike) -> float:
    """The arm angle psi of the robot's joint angles ``q`` ((7,), rad), in (-pi, pi], rad.

    See the module docstring for the definition (Shimizu et al. 2008's reference plane of the
    virtual arm with joint 3 = 0; psi = 0 the elbow towards +z, positive right-handed about the
    shoulder-wrist line).

    Raises:
        InvalidInputError: ``q`` is not a finite (7,) vector, or psi is undefined there (the
            wrist centre at the shoulder or on the joint-1 axis line, the elbow straight or
            folded).
    """
    check_arm(arm)
    _, elbow, wrist = _model_points(arm, q)
    try:
        frame, _ = shoulder_wrist_frame(arm, wrist, "q")
    except UnreachableError as error:
        raise InvalidInputError("q", f"the arm angle is undefined: {error}") from None
    upper = elbow - np.array([0.0, 0.0, arm.d_bs])
    across, normal = float(upper @ frame[:, 1]), float(upper @ frame[:, 2])
    if math.hypot(across, normal) <= DEGENERACY * arm.d_se:
        raise InvalidInputError(
            "q", "the arm angle is undefined: the elbow is straight or folded (S4 = 0)"
        )
    psi = math.atan2(normal, across)
    return math.pi if psi == -math.pi else psi


def branch(arm: SRSArm, q: ArrayLike) -> tuple[int, int, int]:
    """The configuration signs (shoulder, elbow, wrist), each +1 or -1, of the robot's joint
    angles ``q`` ((7,), rad).

    Each is joint_signs[j] * sign(sin q_j) of the model angle q_j of joint 2 (shoulder), 4
    (elbow) and 6 (wrist): the sign of the robot's own joint angle for a robot whose joint is
    zero on the stretched arm (every preset). The elbow sign is :meth:`SRSArm.elbow_branch`.

    Raises:
        InvalidInputError: ``q`` is not a finite (7,) vector, or one of the three joints is at
            sin = 0 exactly (its sign, and the branch, undefined).
    """
    check_arm(arm)
    model = np.asarray(arm.to_model(as_vector(q, "q", (7,))), dtype=float)
    signs = []
    for joint, name in zip(SIGN_JOINTS, _SIGN_NAMES, strict=True):
        sine = math.sin(float(model[joint]))
        if sine == 0.0:
            raise InvalidInputError(
                "q", f"joint {joint + 1} is at sin = 0: the {name} sign is undefined"
            )
        signs.append(arm.joint_signs[joint] * (1 if sine > 0.0 else -1))
    return signs[0], signs[1], signs[2]
