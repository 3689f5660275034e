"""Compiled (numba) kernels of the position-level IK (``srsik.position_ik``): the closed form for
one pose (one branch or all eight) and the feasible arm-angle intervals, and the three of them
over N poses (``ik_rows``, ``ik_all_rows``, ``feasible_rows``, rows in parallel).

The NumPy implementation in :mod:`srsik.position_ik` is the reference (``docs/position_ik.md``
sections 2 and 3); ``tests/position_ik/test_ik_compiled.py`` compares the two to 1e-12 on every
preset. The stages work on scalars and small arrays and numba inlines them:

* :func:`model_flange` checks the pose (finite, |x| <= 1e100, its rotation orthonormal, the
  last row 0 0 0 1: a row that fails gets :data:`INVALID_INPUT` and the caller asks the
  reference, which raises the input error) and maps it to the model flange frame;
* :func:`pose_geometry` gives the wrist centre's arm-angle frame (u, v, w) and the elbow
  triangle (C4, |S4|, cos a, sin a) or the reason there is none (the codes of
  ``srsik.position_ik.batch.STATUS``);
* :func:`shoulder_terms` and :func:`wrist_terms` give R_03(psi) = A sin psi + B cos psi + C and
  R_47(psi) the same way, for one elbow sign;
* :func:`euler_zyz` and :func:`wrap_into_limits` turn them into the robot's joint angles.

All stages live in this one file: numba caches each function's machine code against its own
file. Importing this module imports numba; :mod:`srsik.position_ik` loads it on first use only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# ------------------------------------------------------------------ the parameter layout
D_BS, D_SE, D_EW, D_WF = 0, 1, 2, 3
JOINT_SIGNS = 4
JOINT_OFFSETS = 11
LOWER_LIMITS = 18
UPPER_LIMITS = 25
HAS_POSITION_LIMITS = 32
#: 4 x 4, row-major: the inverse of the base pose (identity without one).
BASE_INVERSE = 33
#: 4 x 4, row-major: the inverse of the tool pose (identity without one).
TOOL_INVERSE = 49
#: 3 x 3, row-major: the tip rotation transposed (identity without one).
TIP_TRANSPOSE = 65
#: The pose tolerance of the input check (a little below srsik's, so that a pose at the edge
#: goes to the reference check).
POSE_TOLERANCE = 74
#: Per joint 1 if both limits are finite and span less than 2 pi (the joint has limit
#: crossings in the interval construction), else 0.
CROSSING_JOINTS = 75
PARAMETER_SIZE = 82

# ------------------------------------------------------------------ the status codes
#: The codes of ``srsik.position_ik.batch.STATUS`` (same order).
OK = 0
OUT_OF_REACH = 1
INSIDE_INNER_BOUNDARY = 2
WRIST_AT_SHOULDER = 3
REFERENCE_PLANE_UNDEFINED = 4
ELBOW_STRAIGHT = 5
SHOULDER_SINGULAR = 6
WRIST_SINGULAR = 7
#: A pose or arm angle the kernel does not take (the reference decides and raises).
INVALID_INPUT = 8

#: ``srsik.position_ik.arm_angle.DEGENERACY``.
DEGENERACY = 1e-12
#: ``srsik.position_ik.intervals.SINGULAR_SPAN``.
SINGULAR_SPAN = 1e-7
#: ``srsik._validation.MAX_MAGNITUDE``.
MAX_MAGNITUDE = 1e100
#: Rows of one parallel task of :func:`ik_rows`.
ROWS_PER_TASK = 256
#: The most interval edges of one branch: -pi, pi, two roots for each of two limits of six
#: joints, two undefined points for each of joints 2 and 6.
MAX_EDGES = 30

_TWO_PI = 2.0 * math.pi


def pack_parameters(
    lengths: tuple[float, float, float, float],
    joint_signs: tuple[int, ...],
    joint_offsets: tuple[float, ...],
    limits: np.ndarray | None,
    base_inverse: np.ndarray,
    tool_inverse: np.ndarray,
    tip_transpose: np.ndarray,
    pose_tolerance: float,
) -> np.ndarray:
    """The read-only parameter array of an arm for the kernels of this module."""
    p = np.zeros(PARAMETER_SIZE)
    p[D_BS : D_WF + 1] = lengths
    p[JOINT_SIGNS : JOINT_SIGNS + 7] = joint_signs
    p[JOINT_OFFSETS : JOINT_OFFSETS + 7] = joint_offsets
    if limits is not None:
        p[HAS_POSITION_LIMITS] = 1.0
        p[LOWER_LIMITS : LOWER_LIMITS + 7] = limits[:, 0]
        p[UPPER_LIMITS : UPPER_LIMITS + 7] = limits[:, 1]
        span = limits[:, 1] - limits[:, 0]
        p[CROSSING_JOINTS : CROSSING_JOINTS + 7] = np.where(span < _TWO_PI, 1.0, 0.0)
    p[BASE_INVERSE : BASE_INVERSE + 16] = base_inverse.ravel()
    p[TOOL_INVERSE : TOOL_INVERSE + 16] = tool_inverse.ravel()
    p[TIP_TRANSPOSE : TIP_TRANSPOSE + 9] = tip_transpose.ravel()
    p[POSE_TOLERANCE] = pose_tolerance
    p.flags.writeable = False
    return p


# ------------------------------------------------------------------ the stages
@njit(cache=True, inline="always")
def pose_is_valid(pose: np.ndarray, tolerance: float) -> bool:
    """``srsik._validation.as_pose``'s test, a little stricter (the tolerance given)."""
    for i in range(4):
        for j in range(4):
            if not abs(pose[i, j]) <= MAX_MAGNITUDE:
                return False
    if not (pose[3, 0] == 0.0 and pose[3, 1] == 0.0 and pose[3, 2] == 0.0 and pose[3, 3] == 1.0):
        return False
    for i in range(3):
        for j in range(3):
            dot = pose[i, 0] * pose[j, 0] + pose[i, 1] * pose[j, 1] + pose[i, 2] * pose[j, 2]
            if not abs(dot - (1.0 if i == j else 0.0)) <= tolerance:
                return False
    det = (
        pose[0, 0] * (pose[1, 1] * pose[2, 2] - pose[1, 2] * pose[2, 1])
        - pose[0, 1] * (pose[1, 0] * pose[2, 2] - pose[1, 2] * pose[2, 0])
        + pose[0, 2] * (pose[1, 0] * pose[2, 1] - pose[1, 1] * pose[2, 0])
    )
    return det > 0.0


@njit(cache=True, inline="always")
def model_flange(pose: np.ndarray, p: np.ndarray, rotation: np.ndarray, position: np.ndarray):
    """``srsik.position_ik.arm_angle.model_pose``: the model flange rotation (3, 3) and position
    (3,) of a world TCP pose, written into ``rotation`` and ``position``."""
    flange = np.empty((4, 4))
    for i in range(4):  # the flange pose T_tcp T_tool^-1
        for k in range(4):
            total = 0.0
            for j in range(4):
                total += pose[i, j] * p[TOOL_INVERSE + 4 * j + k]
            flange[i, k] = total
    based = np.empty((3, 4))
    for i in range(3):  # base^-1 T_flange
        for k in range(4):
            total = p[BASE_INVERSE + 4 * i + k] if k == 3 else 0.0
            for j in range(3):
                total += p[BASE_INVERSE + 4 * i + j] * flange[j, k]
            based[i, k] = total
    for i in range(3):  # the rotation times the tip rotation transposed
        position[i] = based[i, 3]
        for k in range(3):
            total = 0.0
            for j in range(3):
                total += based[i, j] * p[TIP_TRANSPOSE + 3 * j + k]
            rotation[i, k] = total


@njit(cache=True, inline="always")
def pose_geometry(rotation: np.ndarray, position: np.ndarray, p: np.ndarray, frame: np.ndarray):
    """``srsik.position_ik.closed_form.pose_geometry``: writes the frame [u v w] (3, 3, columns) and
    returns (status, C4, |S4|, cos a, sin a)."""
    d3, d5 = p[D_SE], p[D_EW]
    x = position[0] - p[D_WF] * rotation[0, 2]
    y = position[1] - p[D_WF] * rotation[1, 2]
    z = position[2] - p[D_WF] * rotation[2, 2] - p[D_BS]
    r = math.sqrt(x * x + y * y + z * z)
    outer, inner = d3 + d5, abs(d3 - d5)
    if r <= DEGENERACY * outer:
        return WRIST_AT_SHOULDER, 0.0, 0.0, 0.0, 0.0
    u0, u1, u2 = x / r, y / r, z / r
    size = math.hypot(u0, u1)
    if size <= DEGENERACY:
        return REFERENCE_PLANE_UNDEFINED, 0.0, 0.0, 0.0, 0.0
    v0, v1, v2 = -u2 * u0 / size, -u2 * u1 / size, (1.0 - u2 * u2) / size
    frame[0, 0], frame[1, 0], frame[2, 0] = u0, u1, u2
    frame[0, 1], frame[1, 1], frame[2, 1] = v0, v1, v2
    frame[0, 2] = u1 * v2 - u2 * v1
    frame[1, 2] = u2 * v0 - u0 * v2
    frame[2, 2] = u0 * v1 - u1 * v0
    if r > outer:
        return OUT_OF_REACH, 0.0, 0.0, 0.0, 0.0
    if r < inner:
        return INSIDE_INNER_BOUNDARY, 0.0, 0.0, 0.0, 0.0
    # 1 - C4 and 1 + C4 as products of differences: accurate near the boundaries.
    below = (outer - r) * (outer + r) / (2.0 * d3 * d5)
    above = (r - inner) * (r + inner) / (2.0 * d3 * d5)
    s4 = math.sqrt(below * above)
    if s4 * d5 <= DEGENERACY * d3:
        return ELBOW_STRAIGHT, 0.0, 0.0, 0.0, 0.0
    c4 = 1.0 - below
    return OK, c4, s4, (d3 + d5 * c4) / r, d5 * s4 / r


@njit(cache=True, inline="always")
def shoulder_terms(frame: np.ndarray, s4: float, cos_a: float, sin_a: float, terms: np.ndarray):
    """A, B, C (3, 3, 3) of R_03(psi) = A sin psi + B cos psi + C for the elbow's model sign
    ``s4``: the columns s4 (sin a u - cos a v(psi)), -s4 w(psi), cos a u + sin a v(psi) with
    v(psi) = cos psi v + sin psi w and w(psi) = cos psi w - sin psi v."""
    for i in range(3):
        u, v, w = frame[i, 0], frame[i, 1], frame[i, 2]
        terms[0, i, 0], terms[1, i, 0], terms[2, i, 0] = (
            -s4 * cos_a * w,
            -s4 * cos_a * v,
            s4 * sin_a * u,
        )
        terms[0, i, 1], terms[1, i, 1], terms[2, i, 1] = s4 * v, -s4 * w, 0.0
        terms[0, i, 2], terms[1, i, 2], terms[2, i, 2] = sin_a * w, sin_a * v, cos_a * u


@njit(cache=True, inline="always")
def wrist_terms(shoulder: np.ndarray, rotation: np.ndarray, q4: float, terms: np.ndarray):
    """A_w, B_w, C_w (3, 3, 3): R_47(psi) = Ry(q4)^T R_03(psi)^T R_07, term by term."""
    c, s = math.cos(q4), math.sin(q4)
    for t in range(3):
        for k in range(3):
            row0 = row1 = row2 = 0.0
            for j in range(3):
                row0 += shoulder[t, j, 0] * rotation[j, k]
                row1 += shoulder[t, j, 1] * rotation[j, k]
                row2 += shoulder[t, j, 2] * rotation[j, k]
            terms[t, 0, k] = c * row0 - s * row2
            terms[t, 1, k] = row1
            terms[t, 2, k] = s * row0 + c * row2


@njit(cache=True, inline="always")
def at_angle(terms: np.ndarray, sin: float, cos: float, out: np.ndarray):
    """The rotation A sin + B cos + C (3, 3) into ``out``."""
    for i in range(3):
        for k in range(3):
            out[i, k] = terms[0, i, k] * sin + terms[1, i, k] * cos + terms[2, i, k]


@njit(cache=True, inline="always")
def euler_zyz(rotation: np.ndarray, sign: float, model: np.ndarray, start: int) -> float:
    """ZYZ Euler angles of ``rotation`` with sin b of ``sign`` into model[start : start + 3];
    returns |sin b|."""
    span = math.hypot(rotation[0, 2], rotation[1, 2])
    model[start] = math.atan2(sign * rotation[1, 2], sign * rotation[0, 2])
    model[start + 1] = math.atan2(sign * span, rotation[2, 2])
    model[start + 2] = math.atan2(sign * rotation[2, 1], -sign * rotation[2, 0])
    return span


@njit(cache=True, inline="always")
def wrap_into_limits(p: np.ndarray, joint: int, theta: float) -> float:
    """``srsik.position_ik.closed_form.wrap_into_limits`` for one joint."""
    principal = math.pi - (math.pi - theta) % _TWO_PI
    if p[HAS_POSITION_LIMITS] == 0.0:
        return principal
    lower, upper = p[LOWER_LIMITS + joint], p[UPPER_LIMITS + joint]
    if lower <= principal <= upper:
        return principal
    if math.isfinite(lower):
        shifted = principal + _TWO_PI * math.ceil((lower - principal) / _TWO_PI)
    elif math.isfinite(upper):  # no lower limit: the highest shift below the upper one
        shifted = principal - _TWO_PI * math.ceil((principal - upper) / _TWO_PI)
    else:
        return principal
    if lower <= shifted <= upper:
        return shifted
    return principal


@njit(cache=True, inline="always")
def robot_joints(p: np.ndarray, model: np.ndarray, out: np.ndarray, row: int):
    """The robot's joint angles of the model angles (7,), wrapped, into out[row]."""
    for j in range(7):
        theta = p[JOINT_SIGNS + j] * (model[j] - p[JOINT_OFFSETS + j])
        out[row, j] = wrap_into_limits(p, j, theta)


@njit(cache=True, inline="always")
def inside_limits(p: np.ndarray, theta: np.ndarray, row: int) -> bool:
    """Whether every wrapped joint angle of theta[row] is inside its limits."""
    if p[HAS_POSITION_LIMITS] == 0.0:
        return True
    for j in range(7):
        if not (p[LOWER_LIMITS + j] <= theta[row, j] <= p[UPPER_LIMITS + j]):
            return False
    return True


@njit(cache=True, inline="always")
def branch_signs(p: np.ndarray, index: int) -> tuple[float, float, float]:
    """The model signs of sin q2, sin q4, sin q6 of branch number ``index`` of
    ``srsik.position_ik.BRANCHES`` ((1, 1, 1), (1, 1, -1), ..., (-1, -1, -1))."""
    shoulder = 1.0 if index < 4 else -1.0
    elbow = 1.0 if index % 4 < 2 else -1.0
    wrist = 1.0 if index % 2 == 0 else -1.0
    return (
        shoulder * p[JOINT_SIGNS + 1],
        elbow * p[JOINT_SIGNS + 3],
        wrist * p[JOINT_SIGNS + 5],
    )


@njit(cache=True, inline="always")
def _solve_row(
    pose: np.ndarray,
    psi: float,
    index: int,
    p: np.ndarray,
    out: np.ndarray,
    row: int,
    work: np.ndarray,
    terms: np.ndarray,
    model: np.ndarray,
) -> int:
    """One pose on one branch into out[row]; the status (NaN joints unless OK)."""
    if not (pose_is_valid(pose, p[POSE_TOLERANCE]) and abs(psi) <= MAX_MAGNITUDE):
        return INVALID_INPUT
    rotation, frame, turned = work[0], work[1], work[2]
    model_flange(pose, p, rotation, model)
    status, c4, s4, cos_a, sin_a = pose_geometry(rotation, model, p, frame)
    if status != OK:
        return status
    sine, elbow, wrist = branch_signs(p, index)
    q4 = elbow * math.atan2(s4, c4)
    shoulder, after = terms[0], terms[1]
    shoulder_terms(frame, elbow, cos_a, sin_a, shoulder)
    wrist_terms(shoulder, rotation, q4, after)
    sin, cos = math.sin(psi), math.cos(psi)
    at_angle(shoulder, sin, cos, turned)
    if euler_zyz(turned, sine, model, 0) <= DEGENERACY:
        return SHOULDER_SINGULAR
    at_angle(after, sin, cos, turned)
    if euler_zyz(turned, wrist, model, 4) <= DEGENERACY:
        return WRIST_SINGULAR
    model[3] = q4
    robot_joints(p, model, out, row)
    return OK


# ------------------------------------------------------------------ one pose
@njit(cache=True)
def ik_one(pose: np.ndarray, psi: float, index: int, p: np.ndarray, out: np.ndarray) -> int:
    """``srsik.position_ik.ik`` of one pose (4, 4) on branch number ``index`` into out (7,); the
    status (not OK: the caller asks the reference)."""
    rows = out.reshape((1, 7))
    return _solve_row(
        pose, psi, index, p, rows, 0, np.empty((3, 3, 3)), np.empty((2, 3, 3, 3)), np.empty(7)
    )


@njit(cache=True, inline="always")
def _all_branches(
    pose: np.ndarray,
    psi: float,
    p: np.ndarray,
    angles: np.ndarray,
    spans: np.ndarray,
    work: np.ndarray,
    terms: np.ndarray,
    model: np.ndarray,
) -> int:
    """The model joint angles of the eight branches of one pose into angles (8, 7) and their
    |sin q2|, |sin q6| into spans (8, 2); the pose's status (angles and spans unset unless OK)."""
    if not (pose_is_valid(pose, p[POSE_TOLERANCE]) and abs(psi) <= MAX_MAGNITUDE):
        return INVALID_INPUT
    rotation, frame, turned = work[0], work[1], work[2]
    model_flange(pose, p, rotation, model)
    status, c4, s4, cos_a, sin_a = pose_geometry(rotation, model, p, frame)
    if status != OK:
        return status
    shoulder, after = terms[0], terms[1]
    sin, cos = math.sin(psi), math.cos(psi)
    for elbow_index in range(2):  # R_03 and R_47 depend on the elbow sign only
        _, elbow, _ = branch_signs(p, 2 * elbow_index)
        q4 = elbow * math.atan2(s4, c4)
        shoulder_terms(frame, elbow, cos_a, sin_a, shoulder)
        wrist_terms(shoulder, rotation, q4, after)
        at_angle(shoulder, sin, cos, turned)
        for half in range(2):
            index = 4 * half + 2 * elbow_index
            sine, _, _ = branch_signs(p, index)
            spans[index, 0] = euler_zyz(turned, sine, angles[index], 0)
            for k in range(3):
                angles[index + 1, k] = angles[index, k]
            spans[index + 1, 0] = spans[index, 0]
        at_angle(after, sin, cos, turned)
        for wrist_index in range(2):
            _, _, wrist = branch_signs(p, 2 * elbow_index + wrist_index)
            first = 2 * elbow_index + wrist_index
            spans[first, 1] = euler_zyz(turned, wrist, angles[first], 4)
            for k in range(4, 7):
                angles[first + 4, k] = angles[first, k]
            spans[first + 4, 1] = spans[first, 1]
        for index in range(2 * elbow_index, 8, 4):
            angles[index, 3] = angles[index + 1, 3] = q4
    return OK


@njit(cache=True)
def ik_all_one(pose: np.ndarray, psi: float, p: np.ndarray, out: np.ndarray, ok: np.ndarray) -> int:
    """``srsik.position_ik.ik_all``: the eight branches of one pose into out (8, 7), ok[i] whether
    branch i is defined (joint 2 and 6 off sin = 0); the pose's status."""
    angles, spans = np.empty((8, 7)), np.empty((8, 2))
    status = _all_branches(
        pose, psi, p, angles, spans, np.empty((3, 3, 3)), np.empty((2, 3, 3, 3)), np.empty(7)
    )
    if status != OK:
        return status
    for index in range(8):
        ok[index] = spans[index, 0] > DEGENERACY and spans[index, 1] > DEGENERACY
        robot_joints(p, angles[index], out, index)
    return OK


@njit(cache=True, inline="always")
def sinusoid_roots(a: float, b: float, c: float, edges: np.ndarray, count: int) -> int:
    """``srsik.position_ik.intervals.sinusoid_roots``: appends the psi in (-pi, pi] with
    a sin psi + b cos psi + c = 0 to edges[count:]; the new count."""
    amplitude = math.hypot(a, b)
    if amplitude == 0.0 or abs(c) > amplitude:
        return count
    phase = math.atan2(a, b)
    spread = math.acos(max(-1.0, min(1.0, -c / amplitude)))
    edges[count] = math.pi - (math.pi - (phase - spread)) % _TWO_PI
    edges[count + 1] = math.pi - (math.pi - (phase + spread)) % _TWO_PI
    return count + 2


@njit(cache=True, inline="always")
def joint_breakpoints(
    p: np.ndarray, terms: np.ndarray, start: int, edges: np.ndarray, count: int
) -> int:
    """``srsik.position_ik.intervals._joint_breakpoints``: the limit crossings of the three joints
    of ``terms`` (the first model joint ``start``) appended to edges[count:]; the new count."""
    for offset in range(3):
        joint = start + offset
        if p[CROSSING_JOINTS + joint] == 0.0:
            continue
        sign, shift = p[JOINT_SIGNS + joint], p[JOINT_OFFSETS + joint]
        for limit in (p[LOWER_LIMITS + joint], p[UPPER_LIMITS + joint]):
            m = sign * limit + shift
            cos, sin = math.cos(m), math.sin(m)
            if offset == 1:  # X = R_22 = cos m
                a, b, c = terms[0, 2, 2], terms[1, 2, 2], terms[2, 2, 2] - cos
            elif offset == 0:  # atan2(R_12, R_02)
                a = terms[0, 1, 2] * cos - terms[0, 0, 2] * sin
                b = terms[1, 1, 2] * cos - terms[1, 0, 2] * sin
                c = terms[2, 1, 2] * cos - terms[2, 0, 2] * sin
            else:  # atan2(R_21, -R_20)
                a = terms[0, 2, 1] * cos + terms[0, 2, 0] * sin
                b = terms[1, 2, 1] * cos + terms[1, 2, 0] * sin
                c = terms[2, 2, 1] * cos + terms[2, 2, 0] * sin
            count = sinusoid_roots(a, b, c, edges, count)
    return count


@njit(cache=True, inline="always")
def singular_points(terms: np.ndarray, edges: np.ndarray, count: int) -> int:
    """``srsik.position_ik.intervals._singular_points``: the psi where X = R_22 reaches +-1,
    appended."""
    a, b, c = terms[0, 2, 2], terms[1, 2, 2], terms[2, 2, 2]
    phase = math.atan2(a, b)
    for psi in (phase, phase + math.pi):
        value = a * math.sin(psi) + b * math.cos(psi) + c
        if math.sqrt(max(0.0, 1.0 - value * value)) <= SINGULAR_SPAN:
            edges[count] = math.pi - (math.pi - psi) % _TWO_PI
            count += 1
    return count


@njit(cache=True, inline="always")
def candidate_ends(
    p: np.ndarray,
    shoulder: np.ndarray,
    after: np.ndarray,
    edges: np.ndarray,
    singular: np.ndarray,
) -> tuple[np.ndarray, int]:
    """The sorted distinct candidate interval ends in [-pi, pi] of one elbow sign (R_03's terms
    ``shoulder``, R_47's ``after``) and the count of singular points in ``singular``: -pi, pi,
    the singular points and the joint limits' breakpoints (``edges`` the scratch)."""
    count = singular_points(shoulder, singular, 0)
    count = singular_points(after, singular, count)
    edges[0], edges[1] = -math.pi, math.pi
    for k in range(count):
        edges[2 + k] = singular[k]
    total = joint_breakpoints(p, shoulder, 0, edges, 2 + count)
    total = joint_breakpoints(p, after, 4, edges, total)
    return np.unique(np.minimum(np.maximum(edges[:total], -math.pi), math.pi)), count


@njit(cache=True, inline="always")
def _feasible_middle(
    shoulder: np.ndarray,
    after: np.ndarray,
    signs: tuple[float, float, float],
    q4: float,
    psi: float,
    p: np.ndarray,
    turned: np.ndarray,
    model: np.ndarray,
    theta: np.ndarray,
) -> bool:
    """Whether the branch at ``psi`` is defined (sin q2, sin q6 not 0) and inside the limits."""
    sin, cos = math.sin(psi), math.cos(psi)
    at_angle(shoulder, sin, cos, turned)
    defined = euler_zyz(turned, signs[0], model, 0) > 0.0
    at_angle(after, sin, cos, turned)
    defined = euler_zyz(turned, signs[2], model, 4) > 0.0 and defined
    model[3] = q4
    robot_joints(p, model, theta, 0)
    return defined and inside_limits(p, theta, 0)


@njit(cache=True, inline="always")
def _feasible_row(
    pose: np.ndarray,
    index: int,
    p: np.ndarray,
    out: np.ndarray,
    work: np.ndarray,
    terms: np.ndarray,
    model: np.ndarray,
    theta: np.ndarray,
    edges: np.ndarray,
    singular: np.ndarray,
) -> int:
    """The feasible intervals of one pose on branch number ``index`` into out (MAX_EDGES, 2);
    their count, or minus the status."""
    if not pose_is_valid(pose, p[POSE_TOLERANCE]):
        return -INVALID_INPUT
    rotation, frame, turned = work[0], work[1], work[2]
    model_flange(pose, p, rotation, model)
    status, c4, s4, cos_a, sin_a = pose_geometry(rotation, model, p, frame)
    if status != OK:
        return -status
    signs = branch_signs(p, index)
    q4 = signs[1] * math.atan2(s4, c4)
    model[3] = q4
    robot_joints(p, model, theta, 0)  # joint 4 does not depend on psi
    if p[HAS_POSITION_LIMITS] != 0.0 and not (
        p[LOWER_LIMITS + 3] <= theta[0, 3] <= p[UPPER_LIMITS + 3]
    ):
        return 0
    shoulder, after = terms[0], terms[1]
    shoulder_terms(frame, signs[1], cos_a, sin_a, shoulder)
    wrist_terms(shoulder, rotation, q4, after)
    ordered, count = candidate_ends(p, shoulder, after, edges, singular)
    intervals = 0
    for i in range(len(ordered) - 1):
        low, high = ordered[i], ordered[i + 1]
        middle = 0.5 * (low + high)
        if not _feasible_middle(shoulder, after, signs, q4, middle, p, turned, model, theta):
            continue
        joined = intervals > 0 and out[intervals - 1, 1] == low
        for k in range(count):
            joined = joined and singular[k] != low
        if joined:
            out[intervals - 1, 1] = high
        else:
            out[intervals, 0], out[intervals, 1] = low, high
            intervals += 1
    return intervals


@njit(cache=True)
def feasible_one(pose: np.ndarray, index: int, p: np.ndarray, out: np.ndarray) -> int:
    """``srsik.position_ik.feasible_arm_angles`` of one pose on branch number ``index``: the
    intervals into out (MAX_EDGES, 2); their count, or minus the status (the caller asks the
    reference)."""
    return _feasible_row(
        pose,
        index,
        p,
        out,
        np.empty((3, 3, 3)),
        np.empty((2, 3, 3, 3)),
        np.empty(7),
        np.empty((1, 7)),
        np.empty(MAX_EDGES),
        np.empty(4),
    )


# ------------------------------------------------------------------ N poses
@njit(cache=True, inline="always")
def _ik_rows(
    start: int,
    stop: int,
    poses: np.ndarray,
    psi: np.ndarray,
    index: int,
    p: np.ndarray,
    q: np.ndarray,
    status: np.ndarray,
):
    work, terms, model = np.empty((3, 3, 3)), np.empty((2, 3, 3, 3)), np.empty(7)
    for row in range(start, stop):
        code = _solve_row(poses[row], psi[row], index, p, q, row, work, terms, model)
        status[row] = code
        if code != OK:
            for j in range(7):
                q[row, j] = np.nan


@njit(cache=True, parallel=True)
def ik_rows(
    poses: np.ndarray, psi: np.ndarray, index: int, p: np.ndarray, q: np.ndarray, status: np.ndarray
):
    """``srsik.position_ik.ik_batch`` of poses (N, 4, 4) at the arm angles psi (N,) on branch number
    ``index`` into q (N, 7) and status (N,) (int8), in tasks of :data:`ROWS_PER_TASK` rows on
    numba's threads."""
    rows = poses.shape[0]
    tasks = (rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in prange(tasks):
        start = task * ROWS_PER_TASK
        _ik_rows(start, min(rows, start + ROWS_PER_TASK), poses, psi, index, p, q, status)


@njit(cache=True)
def ik_rows_serial(
    poses: np.ndarray, psi: np.ndarray, index: int, p: np.ndarray, q: np.ndarray, status: np.ndarray
):
    """:func:`ik_rows` on the calling thread only."""
    _ik_rows(0, poses.shape[0], poses, psi, index, p, q, status)


@njit(cache=True, inline="always")
def _ik_all_rows(
    start: int,
    stop: int,
    poses: np.ndarray,
    psi: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    status: np.ndarray,
):
    work, terms, model = np.empty((3, 3, 3)), np.empty((2, 3, 3, 3)), np.empty(7)
    angles, spans = np.empty((8, 7)), np.empty((8, 2))
    for row in range(start, stop):
        code = _all_branches(poses[row], psi[row], p, angles, spans, work, terms, model)
        for index in range(8):
            branch_code = code
            if code == OK:  # the order of the checks of one branch (_solve_row)
                if not spans[index, 0] > DEGENERACY:
                    branch_code = SHOULDER_SINGULAR
                elif not spans[index, 1] > DEGENERACY:
                    branch_code = WRIST_SINGULAR
            status[row, index] = branch_code
            if branch_code == OK:
                robot_joints(p, angles[index], q[row], index)
            else:
                for j in range(7):
                    q[row, index, j] = np.nan


@njit(cache=True, parallel=True)
def ik_all_rows(
    poses: np.ndarray, psi: np.ndarray, p: np.ndarray, q: np.ndarray, status: np.ndarray
):
    """``srsik.position_ik.ik_all_batch`` of poses (N, 4, 4) at the arm angles psi (N,) into
    q (N, 8, 7) and status (N, 8) (int8), the branches in the order of
    ``srsik.position_ik.BRANCHES``, in tasks of :data:`ROWS_PER_TASK` rows on numba's threads."""
    rows = poses.shape[0]
    tasks = (rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in prange(tasks):
        start = task * ROWS_PER_TASK
        _ik_all_rows(start, min(rows, start + ROWS_PER_TASK), poses, psi, p, q, status)


@njit(cache=True)
def ik_all_rows_serial(
    poses: np.ndarray, psi: np.ndarray, p: np.ndarray, q: np.ndarray, status: np.ndarray
):
    """:func:`ik_all_rows` on the calling thread only."""
    _ik_all_rows(0, poses.shape[0], poses, psi, p, q, status)


@njit(cache=True, inline="always")
def _feasible_rows(
    start: int,
    stop: int,
    poses: np.ndarray,
    index: int,
    p: np.ndarray,
    out: np.ndarray,
    counts: np.ndarray,
):
    work, terms, model = np.empty((3, 3, 3)), np.empty((2, 3, 3, 3)), np.empty(7)
    theta, edges, singular = np.empty((1, 7)), np.empty(MAX_EDGES), np.empty(4)
    for row in range(start, stop):
        counts[row] = _feasible_row(
            poses[row], index, p, out[row], work, terms, model, theta, edges, singular
        )


@njit(cache=True, parallel=True)
def feasible_rows(
    poses: np.ndarray, index: int, p: np.ndarray, out: np.ndarray, counts: np.ndarray
):
    """``srsik.position_ik.feasible_arm_angles_batch`` of poses (N, 4, 4) on branch number
    ``index``: row i's intervals into out[i] (MAX_EDGES, 2) and their count, or minus the
    status, into counts[i] (int64), in tasks of :data:`ROWS_PER_TASK` rows on numba's threads."""
    rows = poses.shape[0]
    tasks = (rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in prange(tasks):
        start = task * ROWS_PER_TASK
        _feasible_rows(start, min(rows, start + ROWS_PER_TASK), poses, index, p, out, counts)


@njit(cache=True)
def feasible_rows_serial(
    poses: np.ndarray, index: int, p: np.ndarray, out: np.ndarray, counts: np.ndarray
):
    """:func:`feasible_rows` on the calling thread only."""
    _feasible_rows(0, poses.shape[0], poses, index, p, out, counts)
