"""The arm angle psi of an S-R-S arm and its gradient d psi / d q.

Definitions (``docs/position_ik.md`` section 1). Let S be the shoulder centre, W the wrist centre,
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

psi depends on E and W only (S is fixed), so d psi / d q is non-zero for joints 2-4 at most:
joints 5-7 move neither point and joint 1 turns E, W and the reference plane together about z
(``docs/derivation.md``, section "The arm angle at the velocity level").
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidInputError, InvalidParameterError, UnreachableError
from srsik.model.arm import SRSArm, check_arm, triangle_legs
from srsik.model.rotations import shoulder_rotation

#: Below this, |z - (z.u) u| (dimensionless), the elbow's distance from the shoulder-wrist
#: line (relative to d_se) and |W - S| (relative to d_se + d_ew) count as zero: the reference
#: plane or the arm angle is undefined.
DEGENERACY = 1e-12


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


def _model_points(
    arm: SRSArm, q: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Model angles (7,), the upper-arm rotation R123 (3, 3) and the elbow and wrist centres
    (3,) in the model base frame."""
    model = np.asarray(arm.to_model(as_vector(q, "q", (7,))), dtype=float)
    rotation = shoulder_rotation(model)
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    along, lateral = triangle_legs(arm, float(model[3]))
    elbow = shoulder + arm.d_se * rotation[:, 2]
    wrist = shoulder + rotation @ np.array([lateral, 0.0, along])
    return model, rotation, elbow, wrist


def _frame_and_offset(
    arm: SRSArm, elbow: np.ndarray, wrist: np.ndarray
) -> tuple[np.ndarray, float, np.ndarray]:
    """The frame [u v w], r = |W - S| and the upper arm E - S; InvalidInputError naming ``q``
    where psi is undefined."""
    try:
        frame, r = shoulder_wrist_frame(arm, wrist, "q")
    except UnreachableError as error:
        raise InvalidInputError("q", f"the arm angle is undefined: {error}") from None
    upper = elbow - np.array([0.0, 0.0, arm.d_bs])
    if math.hypot(float(upper @ frame[:, 1]), float(upper @ frame[:, 2])) <= DEGENERACY * arm.d_se:
        raise InvalidInputError(
            "q", "the arm angle is undefined: the elbow is straight or folded (S4 = 0)"
        )
    return frame, r, upper


def reference_plane_sine(arm: SRSArm, q: ArrayLike) -> float:
    """|u x z|: the sine of the angle between the shoulder-wrist line and the joint-1 axis at
    robot angles q (7,). Near 0 the reference plane of the arm angle turns fast under any
    motion (psi is then a coordinate effect more than an elbow motion); 0 on the axis line."""
    _, _, _, wrist = _model_points(arm, q)
    relative = wrist - np.array([0.0, 0.0, arm.d_bs])
    r = float(np.linalg.norm(relative))
    return math.hypot(float(relative[0]), float(relative[1])) / r if r > 0.0 else 0.0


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
    _, _, elbow, wrist = _model_points(arm, q)
    frame, _, upper = _frame_and_offset(arm, elbow, wrist)
    psi = math.atan2(float(upper @ frame[:, 2]), float(upper @ frame[:, 1]))
    return math.pi if psi == -math.pi else psi


def arm_angle_jacobian(arm: SRSArm, q: ArrayLike) -> np.ndarray:
    """d psi / d q (7,), rad/rad, at the robot's joint angles ``q`` ((7,), rad), in the robot's
    joint convention (joint signs applied): the arm angle's rate is ``arm_angle_jacobian(arm, q)
    @ qdot``. Entries 1 and 5-7 are zero (joint 1 turns E, W and the reference plane together;
    joints 5-7 move neither E nor W).

    With e = E - S, psi = atan2(Y, X), Y = u . (z x e), X = (u x z) . (u x e) (the common factor
    |u x z| cancels), so d psi = (X dY - Y dX) / (X^2 + Y^2) with de = dE and
    du = (I - u u^T) dW / |W - S| (``docs/derivation.md``, section "The arm angle at the velocity
    level"). It stays bounded as S4 -> 0 from either side (psi has one-sided limits there and
    jumps by pi across S4 = 0) and grows where the wrist centre nears the joint-1 axis line
    (the reference plane turns fast).

    Raises:
        InvalidInputError: ``q`` is not a finite (7,) vector, or psi is undefined there (as
            :func:`arm_angle`).
    """
    check_arm(arm)
    model, rotation, elbow, wrist = _model_points(arm, q)
    frame, r, e = _frame_and_offset(arm, elbow, wrist)
    # Plain floats: a handful of 3-vectors, faster than numpy's small arrays (a solve per step).
    ux, uy, uz = (float(value) for value in frame[:, 0])
    ex, ey, ez = (float(value) for value in e)
    u_e = ux * ex + uy * ey + uz * ez
    y_value = uy * ex - ux * ey  # u . (z x e), z x e = (-ey, ex, 0)
    x_value = ez - uz * u_e
    size = x_value * x_value + y_value * y_value
    # grad_e psi = (X (u x z) - Y (z - (u.z) u)) / size, u x z = (uy, -ux, 0).
    gex = (x_value * uy + y_value * uz * ux) / size
    gey = (-x_value * ux + y_value * uz * uy) / size
    gez = -y_value * (1.0 - uz * uz) / size
    # grad_u psi = (X (z x e) + Y ((u.e) z + (u.z) e)) / size, then grad_W = (I - u u^T) grad_u / r.
    gux = (-x_value * ey + y_value * uz * ex) / size
    guy = (x_value * ex + y_value * uz * ey) / size
    guz = y_value * (u_e + uz * ez) / size
    along = ux * gux + uy * guy + uz * guz
    gwx, gwy, gwz = (gux - along * ux) / r, (guy - along * uy) / r, (guz - along * uz) / r
    # A joint turning E and W about axis a through S changes psi by a . (e x grad_e + w x
    # grad_W) (the triple product of dE = a x e, dW = a x w), w = W - S = r u.
    wx, wy, wz = r * ux, r * uy, r * uz
    mx = ey * gez - ez * gey + wy * gwz - wz * gwy
    my = ez * gex - ex * gez + wz * gwx - wx * gwz
    mz = ex * gey - ey * gex + wx * gwy - wy * gwx
    # Joint 4 turns W alone about R123 y through E: a4 . ((W - E) x grad_W).
    fx, fy, fz = wx - ex, wy - ey, wz - ez
    c1, s1 = math.cos(float(model[0])), math.sin(float(model[0]))
    a3x, a3y, a3z = (float(value) for value in rotation[:, 2])
    a4x, a4y, a4z = (float(value) for value in rotation[:, 1])
    gradient = np.zeros(7)  # joint 1: z . m = 0 exactly (the arm and the reference plane turn)
    gradient[1] = -s1 * mx + c1 * my  # axis Rz(q1) y
    gradient[2] = a3x * mx + a3y * my + a3z * mz  # axis R123 z = R12 z
    gradient[3] = (
        a4x * (fy * gwz - fz * gwy) + a4y * (fz * gwx - fx * gwz) + a4z * (fx * gwy - fy * gwx)
    )
    return arm.rates_from_model(gradient)


def wrapped(angle: float) -> float:
    """``angle`` (rad) wrapped into (-pi, pi]."""
    wrapped_angle = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped_angle == -math.pi else wrapped_angle


def arm_angle_feedback(
    arm: SRSArm, q: ArrayLike, target: float, gain: float, *, target_elbow: int
) -> float:
    """The arm-angle rate (rad/s) that holds psi at ``target`` (rad): gain * (target - psi),
    the difference wrapped into (-pi, pi] (the short way round), for
    ``SingularityConsistentSolver.solve(q, twist, arm_angle_rate=...)``. With a step dt keep
    gain * dt well below 1 (explicit Euler overshoots at gain * dt > 1).

    ``target_elbow`` is the elbow branch (``arm.elbow_branch``, +1 or -1) on which ``target``
    was taken. When the elbow passes the boundary S4 = 0 the elbow point crosses the
    shoulder-wrist line and psi jumps by pi (``docs/position_ik.md`` section 7): on the other
    branch the same elbow plane is psi = target + pi, and that is what is held, so a hold
    through a passage keeps the elbow where it was instead of swinging it half a turn.

    Raises:
        InvalidParameterError: ``target`` not a finite real number, ``gain`` not a finite
            real number >= 0, ``target_elbow`` not +1 or -1.
        InvalidInputError: bad ``q``, or psi undefined there (as :func:`arm_angle`).
    """
    target = check_real(target, "target", minimum=-math.inf)
    gain = check_real(gain, "gain", minimum=0.0, allow_minimum=True, unit=" 1/s")
    if (
        isinstance(target_elbow, bool)
        or not isinstance(target_elbow, numbers.Integral)
        or int(target_elbow) not in (1, -1)
    ):
        raise InvalidParameterError("target_elbow", target_elbow, "must be +1 or -1")
    psi = arm_angle(arm, q)
    if arm.elbow_branch(q) != target_elbow:
        target += math.pi
    return gain * wrapped(target - psi)
