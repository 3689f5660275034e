"""The arm angle psi and the configuration signs (shoulder, elbow, wrist) of an S-R-S arm.

The arm angle, its reference frame and its gradient are geometry of the arm model:
:mod:`srsik.model.arm_angle` defines them (the convention of ``docs/position_ik.md`` section 1,
Shimizu et al., IEEE T-RO 24(5), 2008) and this module re-exports ``arm_angle``,
``shoulder_wrist_frame`` and ``DEGENERACY`` for the position IK. The configuration signs are
here.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_pose, as_vector
from srsik.exceptions import InvalidInputError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.arm_angle import DEGENERACY, arm_angle, shoulder_wrist_frame

__all__ = [
    "DEGENERACY",
    "SIGN_JOINTS",
    "arm_angle",
    "branch",
    "model_pose",
    "shoulder_wrist_frame",
]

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
