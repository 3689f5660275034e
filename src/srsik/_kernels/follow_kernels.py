"""Compiled (numba) rates and RK4 step of :class:`srsik.PathFollower`.

The twins of the follower's Python path, stage for stage: :func:`path_point` of
``FlangePath.pose`` / ``tangent`` (and ``segment_pose`` / ``segment_tangent``) for the shipped
segments (``StraightPath``, ``ArcPath``, ``SplinePath``, chained by ``CompositePath``; their
``compiled_form()`` in the rows of :mod:`srsik._kernels.follow_layout`), :func:`flange_pose` of
``SRSArm.fk`` (``srsik._kernels.flange_pose_function``), :func:`pose_error` of
``srsik.motion.following.pose_error`` (with :func:`log_so3`, :func:`exp_so3` and
:func:`left_jacobian_so3` of ``srsik.model.rotations``), :func:`follow_rates` of
``PathFollower.rates`` (the SC rule's command and scale, or inside a tangent window the
path-factor rule with :func:`radial_velocity_over_s4` of
``TangentFactor.radial_velocity_over_s4_at``; then ``kernels.solve_step``), and
:func:`follow_rk4` of ``srsik.motion.integrator.rk4_step`` over those rates (the same
stages in the same order). Where the Python path would report or raise (a solve whose status
is not OK, the arm on the other side of the boundary from the followed branch, a non-finite s)
they return ``PYTHON`` and the follower takes that step in Python; where the arm is on the
other side of the boundary from the followed branch (a reflected motion) the command is
computed here and the solver solves it (``SOLVER``), so that its reversal report sees it.

The solve is :func:`srsik._kernels.kernels.solve_step` itself. numba caches machine code
against the caller's source file only, so the cache of this module is stamped with
``kernels.py`` too (:mod:`srsik._kernels.cache_stamp`): an edit of either file recompiles
these kernels.

Importing this module imports numba; ``srsik._kernels.load_follow`` does so on first use only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from srsik._kernels import cache_stamp, kernels
from srsik._kernels.follow_layout import (
    ALONG,
    ARC,
    AXIS,
    BAND,
    BASE,
    BINORMAL,
    COMPOSITE,
    CONTACT,
    DIRECTION,
    GAIN,
    HAS_BASE,
    HAS_TIP,
    HAS_TOOL,
    HELD,
    INNER_SQUARED,
    KIND,
    KNOTS,
    NODE_COUNT,
    NODES,
    OUTER,
    OUTER_SQUARED,
    PATH_END,
    PATH_START,
    PIECES,
    POSITION,
    POSITIONS,
    PRODUCT,
    PYTHON,
    RADIAL,
    RADIUS,
    RATE,
    ROTATE,
    ROTATION,
    S4_SIGN,
    S_SPEED,
    S_START,
    S_WAITS,
    SHOULDER,
    SKEW,
    SKEW2,
    SLOPES,
    SOLVER,
    SPEED,
    STRAIGHT,
    TANGENT,
    THRESHOLD,
    TIP,
    TOOL,
    TOOL_INVERSE,
    TURN_COSINE,
    TURN_SINE,
    TURNS,
)
from srsik._kernels.follow_layout import OK as FOLLOW_OK
from srsik._kernels.follow_layout import PASS_TOLERANCE as PASS
from srsik._kernels.kernels import _model_angle, model_flange_pose, sc_factors, solve_step
from srsik._kernels.layout import (
    D_WF,
    ELBOW_SIGN,
    HAS_JOINT_MAP,
    OK,
    QDOT,
    REGION_ORDER,
    REGION_THRESHOLD,
    S4,
    SCALE,
)


# ------------------------------------------------------------------ rotations
@njit(cache=True, inline="always")
def _matmul3(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a @ b for (3, 3) arrays (out distinct from both)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _skew_terms(phi: np.ndarray, k: np.ndarray, k2: np.ndarray) -> float:
    """[phi]x into k, its square into k2; returns |phi|."""
    x, y, z = phi[0], phi[1], phi[2]
    k[0, 0], k[0, 1], k[0, 2] = 0.0, -z, y
    k[1, 0], k[1, 1], k[1, 2] = z, 0.0, -x
    k[2, 0], k[2, 1], k[2, 2] = -y, x, 0.0
    _matmul3(k, k, k2)
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def exp_so3(phi: np.ndarray, out: np.ndarray) -> None:
    """srsik.model.rotations.exp_so3 of the rotation vector phi (3,) into out (3, 3)."""
    k, k2 = np.empty((3, 3)), np.empty((3, 3))
    theta = _skew_terms(phi, k, k2)
    if theta < 1e-8:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / theta**2
    for i in range(3):
        for j in range(3):
            out[i, j] = (1.0 if i == j else 0.0) + a * k[i, j] + b * k2[i, j]


@njit(cache=True)
def left_jacobian_so3(phi: np.ndarray, rate: np.ndarray, out: np.ndarray) -> None:
    """srsik.model.rotations.left_jacobian_so3(phi) @ rate (3,) into out (3,)."""
    k, k2 = np.empty((3, 3)), np.empty((3, 3))
    theta = _skew_terms(phi, k, k2)
    if theta < 1e-5:
        a, b = 0.5, 1.0 / 6.0
    else:
        a = (1.0 - math.cos(theta)) / theta**2
        b = (theta - math.sin(theta)) / theta**3
    for i in range(3):
        total = 0.0
        for j in range(3):
            total += ((1.0 if i == j else 0.0) + a * k[i, j] + b * k2[i, j]) * rate[j]
        out[i] = total


@njit(cache=True)
def log_so3(r: np.ndarray, out: np.ndarray) -> None:
    """srsik.model.rotations.log_so3 of a rotation (3, 3) into out (3,): accurate near 0 (the
    skew part) and near pi (the symmetric part gives the axis)."""
    w0, w1, w2 = r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]
    sine = 0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    angle = math.atan2(sine, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0))
    if angle < 1e-8:
        out[0], out[1], out[2] = 0.5 * w0, 0.5 * w1, 0.5 * w2
        return
    if angle < math.pi - 1e-6:
        factor = angle / (2.0 * math.sin(angle))
        out[0], out[1], out[2] = factor * w0, factor * w1, factor * w2
        return
    cosine = math.cos(angle)
    outer = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            symmetric = 0.5 * (r[i, j] + r[j, i])
            outer[i, j] = (symmetric - (cosine if i == j else 0.0)) / (1.0 - cosine)
    column = 0
    for i in range(1, 3):
        if outer[i, i] > outer[column, column]:
            column = i
    root = math.sqrt(outer[column, column])
    a0, a1, a2 = outer[0, column] / root, outer[1, column] / root, outer[2, column] / root
    if w0 * a0 + w1 * a1 + w2 * a2 < 0.0:
        a0, a1, a2 = -a0, -a1, -a2
    out[0], out[1], out[2] = angle * a0, angle * a1, angle * a2


# ------------------------------------------------------------------ the path
@njit(cache=True)
def _piece(knots: np.ndarray, s: float) -> int:
    """_Cubic's piece of s: searchsorted(knots, s, 'right') - 1, within [0, P - 1]."""
    low, high = 0, knots.shape[0]
    while low < high:  # the first knot > s
        middle = (low + high) // 2
        if knots[middle] <= s:
            low = middle + 1
        else:
            high = middle
    return min(max(low - 1, 0), knots.shape[0] - 2)


@njit(cache=True)
def _cubic(
    data: np.ndarray,
    start: int,
    pieces: int,
    piece: int,
    x: float,
    value: np.ndarray,
    rate: np.ndarray,
) -> None:
    """A cubic spline's value and first derivative (3,) on ``piece`` at x from its knot
    (coefficients (4, pieces, 3) at data[start:], highest power first; Horner, as _Cubic)."""
    for d in range(3):
        c3 = data[start + piece * 3 + d]
        c2 = data[start + (pieces + piece) * 3 + d]
        c1 = data[start + (2 * pieces + piece) * 3 + d]
        c0 = data[start + (3 * pieces + piece) * 3 + d]
        value[d] = ((c3 * x + c2) * x + c1) * x + c0
        rate[d] = (3.0 * c3 * x + 2.0 * c2) * x + c1


@njit(cache=True)
def _spline_point(
    row: np.ndarray,
    data: np.ndarray,
    s: float,
    rotation: np.ndarray,
    position: np.ndarray,
    tangent: np.ndarray,
) -> None:
    """SplinePath.pose and .tangent at s."""
    pieces, first = int(row[PIECES]), int(row[KNOTS])
    knots = data[first : first + pieces + 1]
    piece = _piece(knots, s)
    x = s - knots[piece]
    _cubic(data, int(row[POSITIONS]), pieces, piece, x, position, tangent[:3])
    if row[HELD] != 0.0:
        for i in range(9):
            rotation[i // 3, i % 3] = row[ROTATION + i]
        tangent[3:] = 0.0
        return
    phi, phi_rate, turn = np.empty(3), np.empty(3), np.empty((3, 3))
    _cubic(data, int(row[TURNS]), pieces, piece, x, phi, phi_rate)
    exp_so3(phi, turn)
    for i in range(3):  # turn @ the first rotation
        for j in range(3):
            rotation[i, j] = (
                turn[i, 0] * row[ROTATION + j]
                + turn[i, 1] * row[ROTATION + 3 + j]
                + turn[i, 2] * row[ROTATION + 6 + j]
            )
    left_jacobian_so3(phi, phi_rate, tangent[3:])


@njit(cache=True)
def _segment_point(
    row: np.ndarray,
    data: np.ndarray,
    s: float,
    rotation: np.ndarray,
    position: np.ndarray,
    tangent: np.ndarray,
) -> None:
    """One segment's pose (rotation (3, 3), position (3,)) and tangent (6,) at its own s."""
    if row[KIND] == STRAIGHT:
        rate = row[RATE]
        c, sn = (math.cos(rate * s), math.sin(rate * s)) if rate > 0.0 else (1.0, 0.0)
        for i in range(9):
            value = row[ROTATION + i]
            if rate > 0.0:
                value = value + sn * row[TURN_SINE + i] + (1.0 - c) * row[TURN_COSINE + i]
            rotation[i // 3, i % 3] = value
        for i in range(3):
            position[i] = row[POSITION + i] + s * row[DIRECTION + i]
        for i in range(6):
            tangent[i] = row[TANGENT + i]
    elif row[KIND] == ARC:
        radius = row[RADIUS]
        theta = s / radius
        c, sn = math.cos(theta), math.sin(theta)
        for i in range(3):
            position[i] = row[ALONG + i] + c * row[RADIAL + i] + sn * row[BINORMAL + i]
            tangent[i] = (c * row[BINORMAL + i] - sn * row[RADIAL + i]) / radius
            tangent[3 + i] = row[AXIS + i] / radius if row[ROTATE] != 0.0 else 0.0
        for i in range(3):
            for j in range(3):
                if row[ROTATE] == 0.0:
                    rotation[i, j] = row[ROTATION + 3 * i + j]
                    continue
                total = 0.0
                for m in range(3):
                    eye = 1.0 if i == m else 0.0
                    turn = eye + sn * row[SKEW + 3 * i + m] + (1.0 - c) * row[SKEW2 + 3 * i + m]
                    total += turn * row[ROTATION + 3 * m + j]
                rotation[i, j] = total
    else:
        _spline_point(row, data, s, rotation, position, tangent)


@njit(cache=True)
def path_point(
    rows: np.ndarray,
    data: np.ndarray,
    offsets: np.ndarray,
    composite: bool,
    segment: int,
    s: float,
    rotation: np.ndarray,
    position: np.ndarray,
    tangent: np.ndarray,
) -> None:
    """The path's pose and tangent at s: FlangePath.pose / .tangent (segment < 0), or a
    CompositePath's segment_pose / segment_tangent of ``segment`` (continued past its ends)."""
    if not composite:
        _segment_point(rows[0], data, s, rotation, position, tangent)
        return
    k = segment
    if k < 0:  # CompositePath._locate: searchsorted(offsets, s, 'right') - 1, clipped
        k = 0
        while k + 1 < offsets.shape[0] and offsets[k + 1] <= s:
            k += 1
        k = min(k, rows.shape[0] - 1)
    _segment_point(rows[k], data, rows[k, S_START] + (s - offsets[k]), rotation, position, tangent)


# ------------------------------------------------------------------ the flange and the error
@njit(cache=True)
def flange_pose(q: np.ndarray, p: np.ndarray, st: np.ndarray, pose: np.ndarray) -> None:
    """srsik._kernels.flange_pose_function's pose (4, 4), world frame: the model flange pose,
    then the tip rotation, the tool and the base pose of the settings ``st``."""
    model_flange_pose(q, p, pose)
    scratch = np.empty((4, 4))
    if st[HAS_TIP] != 0.0:
        for i in range(3):
            for j in range(3):
                scratch[i, j] = (
                    pose[i, 0] * st[TIP + j]
                    + pose[i, 1] * st[TIP + 3 + j]
                    + pose[i, 2] * st[TIP + 6 + j]
                )
        pose[:3, :3] = scratch[:3, :3]
    if st[HAS_TOOL] != 0.0:
        for i in range(4):
            for j in range(4):
                total = 0.0
                for m in range(4):
                    total += pose[i, m] * st[TOOL + 4 * m + j]
                scratch[i, j] = total
        pose[:, :] = scratch
    if st[HAS_BASE] != 0.0:
        for i in range(4):
            for j in range(4):
                total = 0.0
                for m in range(4):
                    total += st[BASE + 4 * i + m] * pose[m, j]
                scratch[i, j] = total
        pose[:, :] = scratch


@njit(cache=True)
def pose_error(
    rotation: np.ndarray, position: np.ndarray, pose: np.ndarray, out: np.ndarray
) -> None:
    """srsik.motion.following.pose_error: [p_target - p; log(R_target R^T)] (6,) into out."""
    relative = np.empty((3, 3))
    for i in range(3):
        out[i] = position[i] - pose[i, 3]
        for j in range(3):
            relative[i, j] = (
                rotation[i, 0] * pose[j, 0]
                + rotation[i, 1] * pose[j, 1]
                + rotation[i, 2] * pose[j, 2]
            )
    log_so3(relative, out[3:])


# ------------------------------------------------------------------ the rates and the step
@njit(cache=True)
def _clamp(turning: np.ndarray, tolerance: float, s: float) -> float:
    """PathFollower._clamp: the first unresolved turning contact >= s - tolerance, or NaN."""
    for contact in turning:
        if contact >= s - tolerance:
            return contact
    return math.nan


@njit(cache=True)
def _wrist(
    rotation: np.ndarray, position: np.ndarray, st: np.ndarray, d_wf: float, out: np.ndarray
) -> None:
    """SRSArm.wrist_center_from_tcp of a TCP pose (rotation (3, 3), position (3,)) into out
    (3,): the flange pose T_tcp T_tool^-1, then d_wf back along the last joint axis (the tip
    rotation undone)."""
    tool = st[HAS_TOOL] != 0.0
    tip = st[HAS_TIP] != 0.0
    for i in range(3):
        r0, r1, r2 = rotation[i, 0], rotation[i, 1], rotation[i, 2]
        point = position[i]
        if tool:  # row i of R T_inv[:3, :3] and of R T_inv[:3, 3] + p
            t = TOOL_INVERSE
            point = r0 * st[t + 3] + r1 * st[t + 7] + r2 * st[t + 11] + point
            r0, r1, r2 = (
                rotation[i, 0] * st[t] + rotation[i, 1] * st[t + 4] + rotation[i, 2] * st[t + 8],
                rotation[i, 0] * st[t + 1]
                + rotation[i, 1] * st[t + 5]
                + rotation[i, 2] * st[t + 9],
                rotation[i, 0] * st[t + 2]
                + rotation[i, 1] * st[t + 6]
                + rotation[i, 2] * st[t + 10],
            )
        axis = (
            r0 * st[TIP + 6] + r1 * st[TIP + 7] + r2 * st[TIP + 8] if tip else r2
        )  # (R tip^T)[:, 2]
        out[i] = point - d_wf * axis


@njit(cache=True)
def _lagrange(window: np.ndarray, s: float) -> float:
    """boundary._lagrange: the polynomial through the window's nodes and slopes at s."""
    count, total = int(window[NODE_COUNT]), 0.0
    for i in range(count):
        weight = 1.0
        for j in range(count):
            if j != i:
                weight *= (s - window[NODES + j]) / (window[NODES + i] - window[NODES + j])
        total += window[SLOPES + i] * weight
    return total


@njit(cache=True)
def radial_velocity_over_s4(
    window: np.ndarray,
    st: np.ndarray,
    s: float,
    point: np.ndarray,
    velocity: np.ndarray,
    s_rate: float,
) -> float:
    """TangentFactor.radial_velocity_over_s4_at: r-dot / S4 at s from the wrist path's point
    (3,) and dp/ds (3,) there at path speed s_rate (before the window's sigma)."""
    product = st[PRODUCT]
    r0, r1, r2_ = point[0] - st[SHOULDER], point[1] - st[SHOULDER + 1], point[2] - st[SHOULDER + 2]
    r2 = r0 * r0 + r1 * r1 + r2_ * r2_
    outer_g = (st[OUTER_SQUARED] - r2) / product
    inner_g = (r2 - st[INNER_SQUARED]) / product
    outer = window[OUTER] != 0.0
    g, other = (outer_g, inner_g) if outer else (inner_g, outer_g)
    offset = s - window[CONTACT]
    if abs(offset) < window[BAND]:
        slope = _lagrange(window, s)
    else:
        along = r0 * velocity[0] + r1 * velocity[1] + r2_ * velocity[2]
        g_slope = 2.0 * along / product * (-1.0 if outer else 1.0)
        slope = g_slope / (2.0 * math.copysign(math.sqrt(max(g, 0.0)), offset))
    half_cosine = math.sqrt(max(other, 0.0) / 4.0)
    sign = -1.0 if outer else 1.0
    return sign * window[S4_SIGN] * product * slope * s_rate / (math.sqrt(r2) * half_cosine)


@njit(cache=True)
def _window_rates(
    q: np.ndarray,
    s: float,
    s_eval: float,
    command: tuple[float, np.ndarray, np.ndarray],
    poses: tuple[np.ndarray, np.ndarray, np.ndarray],
    st: np.ndarray,
    window: tuple[np.ndarray, float, float, bool],
    p: np.ndarray,
    out: np.ndarray,
    rates: np.ndarray,
) -> int:
    """PathFollower._window_rates: the path-factor rule at full speed in the window's
    direction, with the window's ratio and the feedback's radial part."""
    speed, tangent, error = command
    rotation, position, pose = poses
    row, sigma, direction, ends = window
    if ends and ((s <= st[PATH_START] and direction < 0) or (s >= st[PATH_END] and direction > 0)):
        speed = 0.0
    s_rate = direction * speed
    wrist = np.empty(3)
    d_wf = p[D_WF]
    _wrist(rotation, position, st, d_wf, wrist)
    lever, velocity = np.empty(3), np.empty(3)
    for i in range(3):
        lever[i] = position[i] - wrist[i]
    _minus_cross(tangent[:3], tangent[3:], lever, velocity)
    ratio = sigma * radial_velocity_over_s4(row, st, s_eval, wrist, velocity, s_rate)
    feedback, twist = np.empty(6), np.empty(6)
    for i in range(6):
        feedback[i] = st[GAIN] * error[i]
    # PathFollower._radial_feedback_over_s4
    _wrist(pose[:3, :3], pose[:3, 3], st, d_wf, wrist)
    for i in range(3):
        lever[i] = pose[i, 3] - wrist[i]
    _minus_cross(feedback[:3], feedback[3:], lever, velocity)
    d0, d1, d2 = wrist[0] - st[SHOULDER], wrist[1] - st[SHOULDER + 1], wrist[2] - st[SHOULDER + 2]
    norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    radial = (d0 / norm) * velocity[0] + (d1 / norm) * velocity[1] + (d2 / norm) * velocity[2]
    s4 = math.sin(_model_angle(q, p, 3, p[HAS_JOINT_MAP] != 0.0))
    threshold = st[THRESHOLD]
    ratio += radial * s4 / threshold**2 if abs(s4) < threshold else radial / s4
    for i in range(6):
        twist[i] = s_rate * tangent[i] + feedback[i]
    if solve_step(q, twist, 0.0, ratio, p, out) != OK:
        return PYTHON
    for i in range(7):
        rates[i] = out[QDOT + i]
    rates[7] = out[SCALE] * s_rate
    return FOLLOW_OK


@njit(cache=True, inline="always")
def _minus_cross(v: np.ndarray, w: np.ndarray, lever: np.ndarray, out: np.ndarray) -> None:
    """out = v - w x lever (3,): the velocity of the point at ``lever`` of a twist [v; w]."""
    out[0] = v[0] - (w[1] * lever[2] - w[2] * lever[1])
    out[1] = v[1] - (w[2] * lever[0] - w[0] * lever[2])
    out[2] = v[2] - (w[0] * lever[1] - w[1] * lever[0])


@njit(cache=True)
def _sc_rates(
    q: np.ndarray,
    s: float,
    command: tuple[float, np.ndarray, np.ndarray],
    st: np.ndarray,
    corner: tuple[bool, float, bool],
    p: np.ndarray,
    out: np.ndarray,
    rates: np.ndarray,
) -> int:
    """PathFollower._sc_rates: the path's tangent at the nominal speed plus the feedback of the
    pose error, s-dot = b times the speed; SOLVER where the arm is on the other side of the
    boundary from the followed branch (the solver's reversal report decides), PYTHON where the
    solve fails."""
    speed, tangent, error = command
    ends, clamp, waiting = corner
    start, end = st[PATH_START], st[PATH_END]
    q4 = _model_angle(q, p, 3, p[HAS_JOINT_MAP] != 0.0)
    b_z, _ = sc_factors(math.sin(q4), math.cos(q4), int(p[REGION_ORDER]), p[REGION_THRESHOLD])
    b = p[ELBOW_SIGN] * b_z
    if ends and ((s <= start and b < 0.0) or (s >= end and b > 0.0)):
        speed = 0.0  # at an end of the path, moving out of it: stop there
    gain = st[GAIN] * (1.0 if b >= 0.0 else -1.0)
    twist = np.empty(6)
    for i in range(6):
        twist[i] = speed * tangent[i] + gain * error[i]
    if solve_step(q, twist, 0.0, 0.0, p, out) != OK:
        return PYTHON
    waits = ends and waiting and s >= clamp
    if out[S4] * p[ELBOW_SIGN] < 0.0:  # the solver's reversal report decides
        rates[S_SPEED], rates[S_WAITS] = speed, 1.0 if waits else 0.0
        return SOLVER
    s_rate = out[SCALE] * speed
    if waits and s_rate > 0.0:
        s_rate = 0.0  # at the corner: wait there until the elbow has crossed
    for i in range(7):
        rates[i] = out[QDOT + i]
    rates[7] = s_rate
    return FOLLOW_OK


@njit(cache=True)
def follow_rates(
    q: np.ndarray,
    s: float,
    path: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    st: np.ndarray,
    mode: tuple[np.ndarray, bool, int, int, float, float],
    p: tuple[np.ndarray, np.ndarray],
    out: np.ndarray,
    rates: np.ndarray,
) -> int:
    """PathFollower.rates(q (7,), s, mode) into rates (8,): qdot (rad/s) and s-dot; out: the
    solve's results (``srsik._kernels.layout``).

    Args:
        path: (rows, data, offsets) of :func:`srsik._kernels.follow_layout.path_table` and the
            tangent windows' rows (``window_table``).
        st: the follower's settings (``follow_layout``).
        mode: (the turning contacts not yet resolved, sorted; ends; segment, -1 for none;
            window, -1 for none; sigma; direction).
        p: the solver parameters (``srsik._kernels.step_parameters``) of the followed
            branch's SC rule and of the path-factor rule.

    Returns:
        FOLLOW_OK; SOLVER where the followed branch's solver must solve the command itself
        (``follow_layout.SOLVER``); PYTHON where the Python follower must decide.
    """
    rows, data, offsets, windows = path
    turning, ends, segment, window, sigma, direction = mode
    start, end = st[PATH_START], st[PATH_END]
    if not abs(s) <= 1e100:
        return PYTHON
    s_eval = min(max(s, start), end)
    clamp = _clamp(turning, st[PASS], s)
    waiting = clamp == clamp  # a turning contact ahead: s waits at it
    if waiting and s_eval >= clamp and window < 0:
        s_eval = np.nextafter(clamp, -np.inf)  # the incoming tangent of the corner
    if segment >= 0:
        s_eval = s
    rotation, position, tangent = np.empty((3, 3)), np.empty(3), np.empty(6)
    composite = st[COMPOSITE] != 0.0
    path_point(rows, data, offsets, composite, segment, s_eval, rotation, position, tangent)
    pose, error = np.empty((4, 4)), np.empty(6)
    flange_pose(q, p[0], st, pose)
    pose_error(rotation, position, pose, error)
    command = (st[SPEED], tangent, error)
    if window < 0:
        return _sc_rates(q, s, command, st, (ends, clamp, waiting), p[0], out, rates)
    return _window_rates(
        q,
        s,
        s_eval,
        command,
        (rotation, position, pose),
        st,
        (windows[window], sigma, direction, ends),
        p[1],
        out,
        rates,
    )


@njit(cache=True)
def follow_rk4(
    x: np.ndarray,
    h: float,
    k1: np.ndarray,
    path: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    st: np.ndarray,
    mode: tuple[np.ndarray, bool, int, int, float, float],
    p: tuple[np.ndarray, np.ndarray],
    out: np.ndarray,
    x_next: np.ndarray,
) -> int:
    """srsik.motion.integrator.rk4_step of x = [q, s] (8,) over h (s) with k1 given, on the
    rates of :func:`follow_rates` (same arguments); the state at the step's end into x_next,
    the last stage's solve into out. FOLLOW_OK, or PYTHON if a stage did not return FOLLOW_OK
    (the follower then takes the step stage by stage)."""
    stage, k2, k3, k4 = np.empty(8), np.empty(8), np.empty(8), np.empty(8)
    half = 0.5 * h
    for i in range(8):
        stage[i] = x[i] + half * k1[i]
    if follow_rates(stage[:7], stage[7], path, st, mode, p, out, k2) != FOLLOW_OK:
        return PYTHON
    for i in range(8):
        stage[i] = x[i] + half * k2[i]
    if follow_rates(stage[:7], stage[7], path, st, mode, p, out, k3) != FOLLOW_OK:
        return PYTHON
    for i in range(8):
        stage[i] = x[i] + h * k3[i]
    if follow_rates(stage[:7], stage[7], path, st, mode, p, out, k4) != FOLLOW_OK:
        return PYTHON
    sixth = h / 6.0
    for i in range(8):
        x_next[i] = x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return FOLLOW_OK


@njit(cache=True)
def pose_errors(
    qs: np.ndarray,
    ss: np.ndarray,
    path: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    st: np.ndarray,
    p: np.ndarray,
    out: np.ndarray,
) -> None:
    """PathFollower's pose errors of samples: pose_error(path.pose(s), fk(q)) (6,) per row of
    qs (N, 7) and ss (N,) into out (N, 6), s clamped to the path."""
    rows, data, offsets, _ = path
    rotation, position, tangent = np.empty((3, 3)), np.empty(3), np.empty(6)
    pose = np.empty((4, 4))
    composite = st[COMPOSITE] != 0.0
    for k in range(qs.shape[0]):
        s = min(max(ss[k], st[PATH_START]), st[PATH_END])
        path_point(rows, data, offsets, composite, -1, s, rotation, position, tangent)
        flange_pose(qs[k], p, st, pose)
        pose_error(rotation, position, pose, out[k])


def source_stamp() -> bytes:
    """SHA-256 of this file and kernels.py together: the stamp of this module's caches."""
    return cache_stamp.source_stamp((__file__, kernels.__file__))


# An edit of the solve (kernels.py) recompiles the follower's kernels.
cache_stamp.stamp_caches(globals(), __name__, (__file__, kernels.__file__))
