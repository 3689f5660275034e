"""Elementary rotations and small vector helpers (right-handed, radians)."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles (rad, any shape) moved by multiples of 2 pi into (-pi, pi]."""
    return math.pi - np.mod(math.pi - angle, 2.0 * math.pi)


def rot_y(angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the y axis, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the z axis, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def shoulder_rotation(q: np.ndarray) -> np.ndarray:
    """R123 = Rz(q1) Ry(q2) Rz(q3): orientation of the upper arm, base frame, (3, 3)."""
    return rot_z(q[0]) @ rot_y(q[1]) @ rot_z(q[2])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (numpy.cross is ~20x slower for a single pair)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def skew(vector: np.ndarray) -> np.ndarray:
    """The (3, 3) matrix [v]x with [v]x w = v x w."""
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def exp_so3(rotation_vector: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector theta * axis (Rodrigues' formula), (3, 3)."""
    theta = float(np.linalg.norm(rotation_vector))
    k = skew(rotation_vector)
    if theta < 1e-8:  # second-order series: exact to round-off there
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + math.sin(theta) / theta * k + (1.0 - math.cos(theta)) / theta**2 * k @ k


def rotation_angle(rotation: np.ndarray) -> float:
    """Angle in [0, pi] of a rotation matrix, accurate near 0 and pi (atan2, not acos)."""
    sine = 0.5 * math.hypot(
        rotation[2, 1] - rotation[1, 2],
        rotation[0, 2] - rotation[2, 0],
        rotation[1, 0] - rotation[0, 1],
    )
    return math.atan2(sine, 0.5 * (float(np.trace(rotation)) - 1.0))


def log_so3(rotation: np.ndarray) -> np.ndarray:
    """Rotation vector theta * axis (3,) of a rotation matrix, the inverse of :func:`exp_so3`;
    accurate near 0 (the skew part) and near pi (the symmetric part gives the axis)."""
    angle = rotation_angle(rotation)
    skew_part = np.array(
        [
            rotation[2, 1] - rotation[1, 2],
            rotation[0, 2] - rotation[2, 0],
            rotation[1, 0] - rotation[0, 1],
        ]
    )
    if angle < 1e-8:
        return 0.5 * skew_part
    if angle < math.pi - 1e-6:
        return angle / (2.0 * math.sin(angle)) * skew_part
    # Near pi: R ~ 2 a a^T - I; the axis from the largest diagonal entry, the sign from the skew.
    symmetric = 0.5 * (rotation + rotation.T)
    outer = (symmetric - math.cos(angle) * np.eye(3)) / (1.0 - math.cos(angle))
    column = int(np.argmax(np.diag(outer)))
    axis = outer[:, column] / math.sqrt(outer[column, column])
    if skew_part @ axis < 0.0:
        axis = -axis
    return angle * axis


def left_jacobian_so3(rotation_vector: np.ndarray) -> np.ndarray:
    """J_l(phi) (3, 3) with d/dt exp(phi) = [J_l(phi) phi-dot]x exp(phi): the world-frame
    angular velocity of R = exp(phi) is J_l(phi) phi-dot,
    J_l = I + (1 - cos t) / t^2 [phi]x + (t - sin t) / t^3 [phi]x^2, t = |phi|."""
    theta = float(np.linalg.norm(rotation_vector))
    k = skew(rotation_vector)
    if theta < 1e-5:  # series to second order: the next term is ~theta^4 / 120
        return np.eye(3) + 0.5 * k + k @ k / 6.0
    return (
        np.eye(3)
        + (1.0 - math.cos(theta)) / theta**2 * k
        + (theta - math.sin(theta)) / theta**3 * k @ k
    )
