"""Compiled (numba) kernel of a workspace map's per-pose records (``srsik.maps.records``,
``docs/maps.md`` section 2): per pose, on all eight branches, the exact feasible arm-angle set's
summary, the best arm angle, the joints there and sigma_min of the world Jacobian there; poses
in parallel (``map_rows``).

Built from the stages of :mod:`srsik._kernels.ik_kernels`, so the feasible sets, their summary,
the best arm angles and the joints are the same arithmetic as the batch position IK and the
NumPy summary of :func:`srsik.maps.records.pose_records` (the same bits). What depends on the
elbow sign only is computed once for the four branches of that sign: the pose's geometry, the
terms R_03(psi) and R_47(psi), the candidate interval ends, and at each candidate middle the two
rotations; joints 1-3 depend on the shoulder sign and joints 5-7 on the wrist sign only, so each
half is wrapped and checked against its limits once per sign. The Jacobian is built in the
model frame like ``SRSArm.jacobian_batch`` and sigma_min is the square root of the smallest
eigenvalue of J J^T (6, 6) by the cyclic Jacobi method (a sixth of the time of LAPACK's
symmetric solver on a 6 x 6 matrix): both agree with NumPy to round-off, not bit for bit
(``tests/maps/test_map_kernels.py``).

All numba functions of the maps live in this one file (numba caches machine code per file).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from srsik._kernels import cache_stamp, ik_kernels
from srsik._kernels.ik_kernels import (
    D_BS,
    D_EW,
    D_SE,
    D_WF,
    DEGENERACY,
    HAS_POSITION_LIMITS,
    INVALID_INPUT,
    JOINT_OFFSETS,
    JOINT_SIGNS,
    LOWER_LIMITS,
    MAX_EDGES,
    OK,
    POSE_TOLERANCE,
    ROWS_PER_TASK,
    SHOULDER_SINGULAR,
    UPPER_LIMITS,
    WRIST_SINGULAR,
    at_angle,
    candidate_ends,
    euler_zyz,
    model_flange,
    pose_geometry,
    pose_is_valid,
    robot_joints,
    shoulder_terms,
    wrap_into_limits,
    wrist_terms,
)

# ------------------------------------------------------------------ the Jacobian parameters
#: 1 if the joints map to the model's (signs or offsets not the identity), else 0.
HAS_JOINT_MAP = 0
#: 1 with a base pose, then its rotation (3 x 3, row-major) at BASE_ROTATION.
HAS_BASE = 1
BASE_ROTATION = 2
#: 1 with a tool, then the TCP's offset from the flange, model flange frame, at TOOL_OFFSET.
HAS_TOOL = 11
TOOL_OFFSET = 12
JACOBIAN_SIZE = 15

_TWO_PI = 2.0 * math.pi


def pack_jacobian(
    joint_map: bool, base_rotation: np.ndarray | None, tool_offset: np.ndarray | None
) -> np.ndarray:
    """The read-only parameter array of :func:`jacobian_at` (the layout above)."""
    j = np.zeros(JACOBIAN_SIZE)
    j[HAS_JOINT_MAP] = 1.0 if joint_map else 0.0
    if base_rotation is not None:
        j[HAS_BASE] = 1.0
        j[BASE_ROTATION : BASE_ROTATION + 9] = np.asarray(base_rotation, dtype=float).ravel()
    if tool_offset is not None:
        j[HAS_TOOL] = 1.0
        j[TOOL_OFFSET : TOOL_OFFSET + 3] = tool_offset
    j.flags.writeable = False
    return j


# ------------------------------------------------------------------ the stages
@njit(cache=True, inline="always")
def _half_inside(p: np.ndarray, model: np.ndarray, start: int, theta: np.ndarray) -> bool:
    """Whether the robot joints start .. start + 2 of the model angles are inside their limits
    (each joint as ``robot_joints`` and ``inside_limits`` treat it)."""
    inside = True
    for j in range(start, start + 3):
        value = p[JOINT_SIGNS + j] * (model[j] - p[JOINT_OFFSETS + j])
        theta[0, j] = wrap_into_limits(p, j, value)
        if p[HAS_POSITION_LIMITS] != 0.0:
            inside = inside and (p[LOWER_LIMITS + j] <= theta[0, j] <= p[UPPER_LIMITS + j])
    return inside


@njit(cache=True, inline="always")
def _elbow_intervals(
    p: np.ndarray,
    elbow: int,
    shoulder: np.ndarray,
    after: np.ndarray,
    edges: np.ndarray,
    singular: np.ndarray,
    turned: np.ndarray,
    model: np.ndarray,
    theta: np.ndarray,
    out: np.ndarray,
    counts: np.ndarray,
):
    """The feasible intervals of the four branches of elbow number ``elbow`` (0: the branches
    0, 1, 4, 5; 1: 2, 3, 6, 7) into out[branch] (MAX_EDGES, 2) and counts[branch]."""
    ordered, count = candidate_ends(p, shoulder, after, edges, singular)
    shoulders = (p[JOINT_SIGNS + 1], -p[JOINT_SIGNS + 1])
    wrists = (p[JOINT_SIGNS + 5], -p[JOINT_SIGNS + 5])
    first = 2 * elbow
    for index in (first, first + 1, first + 4, first + 5):
        counts[index] = 0
    half_ok = np.empty(4, dtype=np.bool_)
    for i in range(len(ordered) - 1):
        low, high = ordered[i], ordered[i + 1]
        middle = 0.5 * (low + high)
        sin, cos = math.sin(middle), math.cos(middle)
        at_angle(shoulder, sin, cos, turned)
        for s in range(2):
            defined = euler_zyz(turned, shoulders[s], model, 0) > 0.0
            half_ok[s] = _half_inside(p, model, 0, theta) and defined
        at_angle(after, sin, cos, turned)
        for w in range(2):
            defined = euler_zyz(turned, wrists[w], model, 4) > 0.0
            half_ok[2 + w] = _half_inside(p, model, 4, theta) and defined
        for s in range(2):
            for w in range(2):
                if not (half_ok[s] and half_ok[2 + w]):
                    continue
                index = 4 * s + first + w
                intervals = counts[index]
                joined = intervals > 0 and out[index, intervals - 1, 1] == low
                for k in range(count):
                    joined = joined and singular[k] != low
                if joined:
                    out[index, intervals - 1, 1] = high
                else:
                    out[index, intervals, 0], out[index, intervals, 1] = low, high
                    counts[index] = intervals + 1


@njit(cache=True, inline="always")
def summary(intervals: np.ndarray, count: int) -> tuple[float, float, float, int]:
    """(total width, widest width, widest start, interval count) of ``count`` sorted intervals
    (``srsik.maps.records.interval_summary`` for one row: the pieces (low, pi) and (-pi, high)
    joined into (low, high + 2 pi), the first widest on a tie). No interval: 0, 0, NaN, 0."""
    if count == 0:
        return 0.0, 0.0, np.nan, 0
    total = 0.0
    for i in range(count):
        total += intervals[i, 1] - intervals[i, 0]
    wraps = count >= 2 and intervals[0, 0] == -math.pi and intervals[count - 1, 1] == math.pi
    widest, begin = -math.inf, np.nan
    for i in range(count):
        width = intervals[i, 1] - intervals[i, 0]
        if wraps and i == 0:
            width = -1.0  # part of the last piece
        elif wraps and i == count - 1:
            width = width + (intervals[0, 1] - intervals[0, 0])
        if width > widest:
            widest, begin = width, intervals[i, 0]
    return total, widest, begin, count - 1 if wraps else count


@njit(cache=True, inline="always")
def _rotation_product(first: np.ndarray, second: np.ndarray, out: np.ndarray):
    for i in range(3):
        for k in range(3):
            out[i, k] = first[i, 0] * second[0, k] + first[i, 1] * second[1, k]
            out[i, k] += first[i, 2] * second[2, k]


@njit(cache=True, inline="always")
def jacobian_at(p: np.ndarray, jp: np.ndarray, q: np.ndarray, chain: np.ndarray, jac: np.ndarray):
    """``SRSArm.jacobian`` (6, 7) of robot joints q (7,) into ``jac``: world frame, the TCP
    with a tool, rows [v; omega], columns scaled by the joint signs."""
    joint = np.zeros((3, 3))
    previous = np.eye(3)
    for i in range(7):
        angle = q[i]
        if jp[HAS_JOINT_MAP] != 0.0:
            angle = p[JOINT_SIGNS + i] * q[i] + p[JOINT_OFFSETS + i]
        c, s = math.cos(angle), math.sin(angle)
        joint[:, :] = 0.0
        if i % 2 == 0:  # about z
            joint[0, 0], joint[0, 1], joint[1, 0], joint[1, 1], joint[2, 2] = c, -s, s, c, 1.0
        else:  # about y
            joint[0, 0], joint[0, 2], joint[2, 0], joint[2, 2], joint[1, 1] = c, s, -s, c, 1.0
        _rotation_product(previous, joint, chain[i])
        previous = chain[i]
    points = np.empty((4, 3))  # shoulder, elbow, wrist centre, TCP
    for k in range(3):
        points[0, k] = p[D_BS] if k == 2 else 0.0
        points[1, k] = points[0, k] + p[D_SE] * chain[2, k, 2]
        points[2, k] = points[1, k] + p[D_EW] * chain[3, k, 2]
        points[3, k] = points[2, k] + p[D_WF] * chain[6, k, 2]
    if jp[HAS_TOOL] != 0.0:
        for k in range(3):
            offset = chain[6, k, 0] * jp[TOOL_OFFSET] + chain[6, k, 1] * jp[TOOL_OFFSET + 1]
            points[3, k] += offset + chain[6, k, 2] * jp[TOOL_OFFSET + 2]
    axis, arm = np.empty(3), np.empty(3)
    for i in range(7):
        origin = 0 if i < 3 else (1 if i == 3 else 2)
        for k in range(3):
            if i == 0:
                axis[k] = 1.0 if k == 2 else 0.0
            else:
                axis[k] = chain[i - 1, k, 2] if i % 2 == 0 else chain[i - 1, k, 1]
            arm[k] = points[3, k] - points[origin, k]
        scale = p[JOINT_SIGNS + i] if jp[HAS_JOINT_MAP] != 0.0 else 1.0
        jac[0, i] = scale * (axis[1] * arm[2] - axis[2] * arm[1])
        jac[1, i] = scale * (axis[2] * arm[0] - axis[0] * arm[2])
        jac[2, i] = scale * (axis[0] * arm[1] - axis[1] * arm[0])
        for k in range(3):
            jac[3 + k, i] = scale * axis[k]
    if jp[HAS_BASE] != 0.0:
        turned = np.empty(3)
        for half in range(2):
            for i in range(7):
                for k in range(3):
                    turned[k] = 0.0
                    for m in range(3):
                        turned[k] += jp[BASE_ROTATION + 3 * k + m] * jac[3 * half + m, i]
                for k in range(3):
                    jac[3 * half + k, i] = turned[k]


#: Sweeps of the cyclic Jacobi method before it stops anyway (6 x 6 converges in about 6).
MAX_SWEEPS = 30


@njit(cache=True, inline="always")
def smallest_eigenvalue(a: np.ndarray) -> float:
    """The smallest eigenvalue of a symmetric matrix a (n, n) (overwritten) by the cyclic Jacobi
    method (Golub and Van Loan, "Matrix Computations", section 8.5): a rotation in the plane
    (i, k) zeroes a[i, k]; an entry below 1e-17 sqrt(|a_ii a_kk|) (or exactly 0) is left, and
    the method stops after a sweep without a rotation, or after :data:`MAX_SWEEPS`. Backward
    stable (each eigenvalue within a few ulp of ||a|| of LAPACK's)."""
    n = a.shape[0]
    for _ in range(MAX_SWEEPS):
        rotated = False
        for i in range(n - 1):
            for k in range(i + 1, n):
                off = a[i, k]
                if off == 0.0 or abs(off) <= 1e-17 * math.sqrt(abs(a[i, i] * a[k, k])):
                    continue
                rotated = True
                tau = (a[k, k] - a[i, i]) / (2.0 * off)
                if abs(tau) > 1e150:
                    t = 0.5 / tau
                else:
                    t = 1.0 / (abs(tau) + math.sqrt(1.0 + tau * tau))
                    t = t if tau >= 0.0 else -t
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = t * c
                a[i, i] -= t * off
                a[k, k] += t * off
                a[i, k] = a[k, i] = 0.0
                for r in range(n):
                    if r != i and r != k:
                        first, second = a[r, i], a[r, k]
                        a[r, i] = a[i, r] = c * first - s * second
                        a[r, k] = a[k, r] = s * first + c * second
        if not rotated:
            break
    smallest = a[0, 0]
    for i in range(1, n):
        smallest = min(smallest, a[i, i])
    return smallest


@njit(cache=True, inline="always")
def smallest_singular_value(jac: np.ndarray, gram: np.ndarray) -> float:
    """sigma_min of a (6, 7) Jacobian: the square root of the smallest eigenvalue of J J^T
    (:func:`smallest_eigenvalue`), clipped at 0."""
    for i in range(6):
        for k in range(i, 6):
            total = 0.0
            for m in range(7):
                total += jac[i, m] * jac[k, m]
            gram[i, k] = gram[k, i] = total
    return math.sqrt(max(smallest_eigenvalue(gram), 0.0))


@njit(cache=True, inline="always")
def _best_joints(
    p: np.ndarray,
    rotation_terms: np.ndarray,
    index: int,
    psi: float,
    q4: float,
    turned: np.ndarray,
    model: np.ndarray,
    q: np.ndarray,
) -> int:
    """``ik_kernels._solve_row`` at ``psi`` on branch ``index`` from its elbow's terms
    (rotation_terms[0]: R_03, [1]: R_47): the robot joints into q[index]; the status."""
    sine = (1.0 if index < 4 else -1.0) * p[JOINT_SIGNS + 1]
    wrist = (1.0 if index % 2 == 0 else -1.0) * p[JOINT_SIGNS + 5]
    sin, cos = math.sin(psi), math.cos(psi)
    at_angle(rotation_terms[0], sin, cos, turned)
    if euler_zyz(turned, sine, model, 0) <= DEGENERACY:
        return SHOULDER_SINGULAR
    at_angle(rotation_terms[1], sin, cos, turned)
    if euler_zyz(turned, wrist, model, 4) <= DEGENERACY:
        return WRIST_SINGULAR
    model[3] = q4
    robot_joints(p, model, q, index)
    return OK


@njit(cache=True, inline="always")
def _elbow_terms(
    p: np.ndarray,
    elbow: int,
    geometry: tuple[float, float, float, float],
    frame: np.ndarray,
    rotation: np.ndarray,
    terms: np.ndarray,
    model: np.ndarray,
    theta: np.ndarray,
) -> tuple[float, bool]:
    """q4 of elbow number ``elbow`` and whether joint 4 is inside its limits; R_03 and R_47's
    terms into terms[0], terms[1] (``ik_kernels._feasible_row``'s order)."""
    c4, s4, cos_a, sin_a = geometry
    sign = (1.0 if elbow == 0 else -1.0) * p[JOINT_SIGNS + 3]
    q4 = sign * math.atan2(s4, c4)
    model[3] = q4
    theta[0, 3] = wrap_into_limits(p, 3, p[JOINT_SIGNS + 3] * (q4 - p[JOINT_OFFSETS + 3]))
    inside = p[HAS_POSITION_LIMITS] == 0.0 or (
        p[LOWER_LIMITS + 3] <= theta[0, 3] <= p[UPPER_LIMITS + 3]
    )
    shoulder_terms(frame, sign, cos_a, sin_a, terms[0])
    wrist_terms(terms[0], rotation, q4, terms[1])
    return q4, inside


@njit(cache=True, inline="always")
def _record_row(
    pose: np.ndarray,
    p: np.ndarray,
    jp: np.ndarray,
    fields: np.ndarray,
    q: np.ndarray,
    counts: np.ndarray,
    work: np.ndarray,
    terms: np.ndarray,
    out: np.ndarray,
    chain: np.ndarray,
    jac: np.ndarray,
    gram: np.ndarray,
) -> int:
    """The records of one pose: fields (5, 8) (width, widest, widest start, arm angle,
    sigma_min), counts (8,) (interval counts, a wrapping one once), q (8, 7) at the arm
    angles; the pose's status (``srsik.position_ik.batch.STATUS``)."""
    for index in range(8):
        fields[0, index] = fields[1, index] = 0.0
        fields[2, index] = fields[3, index] = fields[4, index] = np.nan
        q[index, :] = np.nan
        counts[index] = 0
    if not pose_is_valid(pose, p[POSE_TOLERANCE]):
        return INVALID_INPUT
    model, theta = np.empty(7), np.empty((1, 7))
    edges, singular = np.empty(MAX_EDGES), np.empty(4)
    rotation, frame, turned = work[0], work[1], work[2]
    model_flange(pose, p, rotation, model)
    status, c4, s4, cos_a, sin_a = pose_geometry(rotation, model, p, frame)
    if status != OK:
        return status
    for elbow in range(2):
        geometry = (c4, s4, cos_a, sin_a)
        q4, inside = _elbow_terms(p, elbow, geometry, frame, rotation, terms, model, theta)
        if not inside:
            continue
        _elbow_intervals(
            p, elbow, terms[0], terms[1], edges, singular, turned, model, theta, out, counts
        )
        for index in (2 * elbow, 2 * elbow + 1, 2 * elbow + 4, 2 * elbow + 5):
            total, widest, begin, number = summary(out[index], counts[index])
            fields[0, index], fields[1, index], fields[2, index] = total, widest, begin
            counts[index] = number
            if number == 0:
                continue
            best = math.pi - (math.pi - (begin + 0.5 * widest)) % _TWO_PI
            fields[3, index] = best
            if _best_joints(p, terms, index, best, q4, turned, model, q) == OK:
                jacobian_at(p, jp, q[index], chain, jac)
                fields[4, index] = smallest_singular_value(jac, gram)
            else:
                q[index, :] = np.nan
    return OK


@njit(cache=True, inline="always")
def _map_rows(
    start: int,
    stop: int,
    poses: np.ndarray,
    p: np.ndarray,
    jp: np.ndarray,
    fields: np.ndarray,
    q: np.ndarray,
    counts: np.ndarray,
    status: np.ndarray,
):
    work, terms = np.empty((3, 3, 3)), np.empty((2, 3, 3, 3))
    out = np.empty((8, MAX_EDGES, 2))
    chain, jac, gram = np.empty((7, 3, 3)), np.empty((6, 7)), np.empty((6, 6))
    for row in range(start, stop):
        status[row] = _record_row(
            poses[row], p, jp, fields[row], q[row], counts[row], work, terms, out, chain, jac, gram
        )


@njit(cache=True, parallel=True)
def map_rows(
    poses: np.ndarray,
    p: np.ndarray,
    jp: np.ndarray,
    fields: np.ndarray,
    q: np.ndarray,
    counts: np.ndarray,
    status: np.ndarray,
):
    """The records of poses (N, 4, 4) (world TCP poses; ``p`` the arm's
    ``ik_kernels.pack_parameters``, ``jp`` its :func:`pack_jacobian`): fields (N, 5, 8) (width,
    widest, widest start, arm angle, sigma_min), q (N, 8, 7), counts (N, 8) (int8) and status
    (N,) (int8; :data:`ik_kernels.INVALID_INPUT` for a pose the kernels do not take: the caller
    asks the reference), in tasks of ``ROWS_PER_TASK`` rows on numba's threads."""
    rows = poses.shape[0]
    tasks = (rows + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in prange(tasks):
        start = task * ROWS_PER_TASK
        _map_rows(start, min(rows, start + ROWS_PER_TASK), poses, p, jp, fields, q, counts, status)


@njit(cache=True)
def map_rows_serial(
    poses: np.ndarray,
    p: np.ndarray,
    jp: np.ndarray,
    fields: np.ndarray,
    q: np.ndarray,
    counts: np.ndarray,
    status: np.ndarray,
):
    """:func:`map_rows` on the calling thread only."""
    _map_rows(0, poses.shape[0], poses, p, jp, fields, q, counts, status)


@njit(cache=True)
def sigma_rows(q: np.ndarray, p: np.ndarray, jp: np.ndarray, out: np.ndarray):
    """sigma_min (M,) of the world Jacobians at robot joints q (M, 7) on the calling thread
    (the kernel's last stage alone, for measuring it)."""
    chain, jac, gram = np.empty((7, 3, 3)), np.empty((6, 7)), np.empty((6, 6))
    for row in range(q.shape[0]):
        jacobian_at(p, jp, q[row], chain, jac)
        out[row] = smallest_singular_value(jac, gram)


@njit(cache=True)
def smallest_eigenvalues(matrices: np.ndarray, out: np.ndarray):
    """:func:`smallest_eigenvalue` of symmetric matrices (M, n, n) (kept) into out (M,)."""
    for row in range(matrices.shape[0]):
        out[row] = smallest_eigenvalue(matrices[row].copy())


@njit(cache=True)
def jacobian_rows(q: np.ndarray, p: np.ndarray, jp: np.ndarray, out: np.ndarray):
    """The world Jacobians (M, 6, 7) at robot joints q (M, 7) on the calling thread."""
    chain = np.empty((7, 3, 3))
    for row in range(q.shape[0]):
        jacobian_at(p, jp, q[row], chain, out[row])


# These kernels inline the position IK's stages: an edit of ik_kernels.py recompiles them.
cache_stamp.stamp_caches(globals(), __name__, (__file__, ik_kernels.__file__))
