"""Per-configuration kinematic quantities, computed once and shared by everything that needs them.

:func:`arm_state` evaluates the sines and cosines, the shoulder-wrist triangle (r_s, alpha, beta),
the wrist frame {W} of eq. (6), the self-motion vector n_sm of eq. (8) and, for a 7-joint q, the
flange pose. The decomposition (:mod:`srsik.method.decomposition`) and the solvers read from it,
the way mink's and pink's ``Configuration`` objects run forward kinematics once per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector
from srsik.exceptions import UnsupportedConfigurationError
from srsik.model.arm import SRSArm, check_arm, triangle_legs
from srsik.model.rotations import rot_y, rot_z, shoulder_rotation

#: Below this relative shoulder-wrist distance r_s / (d3 + d5) the singular direction e_z is
#: undefined (folded arm with d3 == d5): the configuration is refused.
WRIST_AT_SHOULDER_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class ArmState:
    """Kinematic quantities of one configuration (see ``docs/derivation.md`` for each symbol).

    All quantities are those of the model (the paper's convention, model base frame); ``q`` is
    what the caller passed, in the robot's joint convention (see :class:`~srsik.SRSArm`).

    Attributes:
        arm: The arm model.
        q: Robot joint angles, shape (7,) or (4,) (positioning joints only), radians.
        model_q: The model angles of ``q`` (joint_signs * q + joint_offsets), radians.
        sin, cos: sin, cos of the model angles, same shape as ``q``.
        r_s: Shoulder-wrist distance, metres.
        sin_alpha, cos_alpha: Angle alpha at the shoulder between upper arm and the
            shoulder-wrist line (eq. 6): sin = d5 S4 / r_s, cos = (d3 + d5 C4) / r_s.
        sin_beta, cos_beta: Angle beta at the wrist between that line and the forearm
            (eq. 11): sin = d3 S4 / r_s, cos = (d3 C4 + d5) / r_s. alpha + beta = q4.
        c_term: The paper's c = (d3 + d5 C4) S2 + d5 C2 C3 S4, metres.
        shoulder_rotation: R123 = Rz(q1) Ry(q2) Rz(q3), base frame, (3, 3).
        wrist_frame: 0_W R = R123 Ry(alpha) of eq. (6), (3, 3); its z column is e_z (eq. 7).
        wrist_center: Wrist centre W in the model base frame, (3,), metres.
        self_motion: n_sm of eq. (8), (4,), metres (q1..q4 rates per unit self-motion rate).
        self_motion_gram: D = n_sm . n_sm, m^2 (the corrected eq. 15).
        self_motion_norm: |n_sm| = sqrt(D), metres.
        flange_rotation, flange_position: Model flange pose in the model base frame (None for
            a 4-joint q).
    """

    arm: SRSArm
    q: np.ndarray
    model_q: np.ndarray
    sin: np.ndarray
    cos: np.ndarray
    r_s: float
    sin_alpha: float
    cos_alpha: float
    sin_beta: float
    cos_beta: float
    c_term: float
    shoulder_rotation: np.ndarray
    wrist_frame: np.ndarray
    wrist_center: np.ndarray
    self_motion: np.ndarray
    self_motion_gram: float
    self_motion_norm: float
    flange_rotation: np.ndarray | None
    flange_position: np.ndarray | None

    @property
    def alpha(self) -> float:
        """alpha in (-pi, pi], radians (sign of S4, as the paper's sgn(S4) acos form)."""
        return math.atan2(self.sin_alpha, self.cos_alpha)

    @property
    def beta(self) -> float:
        """beta in (-pi, pi], radians."""
        return math.atan2(self.sin_beta, self.cos_beta)

    @property
    def singular_direction(self) -> np.ndarray:
        """e_z of eq. (7): unit shoulder-to-wrist direction in the base frame, (3,)."""
        return self.wrist_frame[:, 2]

    @property
    def forearm_rotation(self) -> np.ndarray:
        """Rotation of the forearm frame {4} = R123 Ry(q4) = 0_W R Ry(beta), (3, 3)."""
        return self.wrist_frame @ rot_y(self.beta)


def self_motion_terms(
    arm: SRSArm, sin: np.ndarray, cos: np.ndarray, radial: float
) -> tuple[float, np.ndarray, float]:
    """(c, n_sm, D): the paper's c (eq. 1), n_sm of eq. (8) and D = n_sm . n_sm (eq. 15)."""
    s2, s3, s4 = sin[1], sin[2], sin[3]
    c2, c3 = cos[1], cos[2]
    d5 = arm.d_ew
    c_term = radial * s2 + d5 * c2 * c3 * s4
    self_motion = np.array([-d5 * c3 * s4, d5 * s2 * s3 * s4, c_term, 0.0])
    gram = c_term * c_term + (d5 * s4) ** 2 * (c3 * c3 + (s2 * s3) ** 2)
    return c_term, self_motion, gram


def arm_state(arm: SRSArm, q: ArrayLike, *, lengths: tuple[int, ...] = (7, 4)) -> ArmState:
    """Evaluate the per-configuration quantities of ``arm`` at ``q`` ((7,) or (4,), radians).

    Args:
        lengths: accepted lengths of ``q`` (a solver passes the one it needs).

    Raises:
        InvalidParameterError: ``arm`` is not an SRSArm.
        InvalidInputError: ``q`` has a wrong shape, dtype or non-finite entries.
        UnsupportedConfigurationError: the wrist centre coincides with the shoulder
            (folded arm with d3 == d5), where the singular direction is undefined.
    """
    check_arm(arm)
    q = as_vector(q, "q", lengths)
    model_q = arm.to_model(q)
    sin, cos = np.sin(model_q), np.cos(model_q)
    d3, d5 = arm.d_se, arm.d_ew

    radial, lateral = triangle_legs(arm, float(model_q[3]))
    r_s = math.hypot(radial, lateral)
    if r_s <= WRIST_AT_SHOULDER_TOLERANCE * (d3 + d5):
        raise UnsupportedConfigurationError(
            "wrist_at_shoulder",
            q,
            f"the wrist centre is at the shoulder (r_s = {r_s:.3g} m, folded arm with "
            "d_se == d_ew); the singular direction e_z is undefined",
        )
    half = math.cos(0.5 * model_q[3])
    sin_alpha, cos_alpha = lateral / r_s, radial / r_s
    # d3 C4 + d5 = (d5 - d3) + 2 d3 cos^2(q4/2), accurate near the folded arm as above.
    sin_beta, cos_beta = d3 * sin[3] / r_s, ((d5 - d3) + 2.0 * d3 * half * half) / r_s
    c_term, self_motion, self_motion_gram = self_motion_terms(arm, sin, cos, radial)

    shoulder = shoulder_rotation(model_q)
    wrist_frame = shoulder @ np.array(
        [[cos_alpha, 0.0, sin_alpha], [0.0, 1.0, 0.0], [-sin_alpha, 0.0, cos_alpha]]
    )  # eq. (6)
    wrist_center = np.array([0.0, 0.0, arm.d_bs]) + r_s * wrist_frame[:, 2]

    flange_rotation = flange_position = None
    if q.shape[0] == 7:
        m = model_q
        flange_rotation = shoulder @ rot_y(m[3]) @ rot_z(m[4]) @ rot_y(m[5]) @ rot_z(m[6])
        flange_position = wrist_center + arm.d_wf * flange_rotation[:, 2]

    return ArmState(
        arm=arm,
        q=q,
        model_q=model_q,
        sin=sin,
        cos=cos,
        r_s=r_s,
        sin_alpha=sin_alpha,
        cos_alpha=cos_alpha,
        sin_beta=sin_beta,
        cos_beta=cos_beta,
        c_term=c_term,
        shoulder_rotation=shoulder,
        wrist_frame=wrist_frame,
        wrist_center=wrist_center,
        self_motion=self_motion,
        self_motion_gram=self_motion_gram,
        self_motion_norm=math.sqrt(self_motion_gram),
        flange_rotation=flange_rotation,
        flange_position=flange_position,
    )
