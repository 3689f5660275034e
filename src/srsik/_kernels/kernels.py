"""Compiled (numba) kernels of the solvers: the singularity-consistent step (eqs. 6-23) and its
batch form, the positioning step, the baselines' step and the flange Jacobians.

The numpy implementation (:mod:`srsik.model.state`, :mod:`srsik.method.decomposition`,
:mod:`srsik.method.limits`, :mod:`srsik.solvers`) is the reference; every function here names the
one it mirrors, and ``tests/kernels/test_compiled.py`` compares the two (to 1e-12 in general;
docs/derivation.md section 16 has where round-off allows more). The SC step works on scalars and
scratch slots of its result array (no heap allocation) except where a joint limit binds (the limits'
candidate search allocates two small arrays) and near the sets where the decomposition has no exact
answer (derivation section 9), where a bounded inverse may act: there it calls the same SVD-based
filter as the reference (:func:`srsik.method.linalg.filtered_pinv`).

Importing this module imports numba; ``srsik._kernels.load`` does so on first use only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange, types

from srsik._kernels.layout import (
    AVOIDANCE_RATE,
    BASE_ROTATION,
    BASELINE_MEASURES,
    BASELINE_QDOT,
    C3,
    C5,
    CLIPPED_MASK,
    COMMAND,
    D_BS,
    D_EW,
    D_SE,
    D_WF,
    DAMPED,
    DAMPED_FIXED,
    DIAGNOSTICS,
    ELBOW_SIGN,
    HAS_BASE,
    HAS_JOINT_MAP,
    HAS_POSITION_LIMITS,
    HAS_TOOL,
    HAS_VELOCITY_LIMITS,
    INEXACT,
    JOINT_OFFSETS,
    JOINT_SIGNS,
    LIMIT_LOWER,
    LIMIT_MIDDLES,
    LIMIT_NULL,
    LIMIT_TASK,
    LIMIT_UPPER,
    LIMIT_WEIGHTS,
    LIMITING_JOINTS,
    LIMITS_ON,
    LOWER_LIMITS,
    MAX_RATES,
    NON_FINITE_INPUT,
    OK,
    OUTPUT_SIZE,
    OUTSIDE_LIMIT_TOLERANCE,
    OUTSIDE_LIMITS,
    PLANAR_ACTIVE,
    PLANAR_THRESHOLD,
    POSITION_GAIN,
    PSEUDOINVERSE,
    Q_COPY,
    QDOT,
    R_S,
    REGION_ORDER,
    REGION_THRESHOLD,
    RULE,
    RULE_PATH_FACTOR,
    S2,
    S4,
    S6,
    SCALE,
    SELF_MOTION_GAIN,
    SELF_MOTION_SPEED,
    SELF_MOTION_UNDEFINED,
    SELF_MOTION_WEIGHT,
    SHOULDER_ACTIVE,
    SHOULDER_INDEX,
    SHOULDER_THRESHOLD,
    TOOL_OFFSET,
    UPPER_LIMITS,
    VELOCITY_SCALE,
    WRIST_ACTIVE,
    WRIST_AT_SHOULDER,
    WRIST_MATRIX,
    WRIST_SIGMA_MIN,
    WRIST_THRESHOLD,
    WRONG_SHAPE,
)

# A compile-time constant of the kernels: numba caches them per file, so a change of it
# needs this file touched (or __pycache__ cleared) to take effect.
from srsik._validation import MAX_MAGNITUDE

# Mirrors of the reference's constants (imported, so the two cannot drift apart).
from srsik.method.decomposition import SELF_MOTION_DEGENERACY_TOLERANCE
from srsik.method.decomposition import SWIVEL_ROUND_OFF as _SWIVEL_ROUND_OFF
from srsik.method.decomposition import WRIST_KERNEL_ROUND_OFF as _WRIST_KERNEL_ROUND_OFF
from srsik.method.limits import NULL_ROUND_OFF as _NULL_ROUND_OFF
from srsik.method.limits import ROUND_OFF as _ROUND_OFF
from srsik.method.limits import SHRINK_ROUND_OFF as _SHRINK_ROUND_OFF
from srsik.method.linalg import EXACTNESS_TOLERANCE as _EXACTNESS_TOLERANCE
from srsik.model.state import WRIST_AT_SHOULDER_TOLERANCE

#: Relative margin above a filter threshold within which the exact SVD decides whether the
#: filter acts (the closed-form smallest singular value is accurate to ~1e-15 absolute).
_FILTER_MARGIN = 1e-6


@njit(cache=True)
def _sc_factors(s4: float, c4: float, n: int, threshold: float) -> tuple[float, float]:
    """srsik.method.scaling.sc_factors: (b_z, b_z / S4), eq. (17) from the nearest zero of S4.

    Outside the region (|S4| > eps, ``threshold``) b_z = sgn(S4) and b_z / S4 = 1 / |S4|
    without an atan2 (at the edge both forms agree, b_z being C1 there).
    """
    if abs(s4) > threshold:
        return math.copysign(1.0, s4), 1.0 / abs(s4)
    if c4 >= 0.0:
        delta, parity = math.atan2(s4, c4), 1.0
    else:
        delta, parity = math.atan2(-s4, -c4), -1.0
    if abs(delta) <= math.pi / 2.0 ** (n + 1):
        ratio = 1.0
        for j in range(n):
            ratio *= 2.0 * math.cos(2.0**j * delta)
        return parity * math.sin(2.0**n * delta), ratio
    return parity * math.copysign(1.0, delta), 1.0 / abs(s4)


@njit(cache=True)
def _positioning_state(q: np.ndarray, p: np.ndarray) -> tuple:
    """srsik.model.state.arm_state for joints 1-4 as 35 floats: (status, S2, C2, S3, C3, S4, C4,
    r_s, sin/cos alpha, sin/cos beta, n_sm (3), its Gram D and norm, R123 row-major (9), the {W}
    axes x_w, y_w, z_w = e_z (3 each)); status WRIST_AT_SHOULDER or SELF_MOTION_UNDEFINED
    where the reference refuses q."""
    d3, d5 = p[D_SE], p[D_EW]
    mapped = p[HAS_JOINT_MAP] != 0.0
    # Model angles: joint_signs * theta + joint_offsets.
    m1, m2, m3 = (
        _model_angle(q, p, 0, mapped),
        _model_angle(q, p, 1, mapped),
        _model_angle(q, p, 2, mapped),
    )
    m4 = _model_angle(q, p, 3, mapped)
    s1, c1 = math.sin(m1), math.cos(m1)
    s2, c2 = math.sin(m2), math.cos(m2)
    s3, c3 = math.sin(m3), math.cos(m3)
    s4, c4 = math.sin(m4), math.cos(m4)
    # cos^2(q4/2), from C4 except near the folded arm, where (1 + C4) / 2 cancels.
    half2 = 0.5 * (1.0 + c4) if c4 > -0.5 else math.cos(0.5 * m4) ** 2
    radial = (d3 - d5) + 2.0 * d5 * half2  # srsik.model.arm.triangle_legs
    lateral = d5 * s4
    r_s = math.sqrt(radial * radial + lateral * lateral)
    status = OK
    if r_s <= WRIST_AT_SHOULDER_TOLERANCE * (d3 + d5):
        status, r_s = WRIST_AT_SHOULDER, 1.0  # r_s only keeps the rest finite
    sa, ca = lateral / r_s, radial / r_s
    sb, cb = d3 * s4 / r_s, ((d5 - d3) + 2.0 * d3 * half2) / r_s
    c_term = radial * s2 + d5 * c2 * c3 * s4  # eq. (8), srsik.model.state.self_motion_terms
    n0, n1, n2 = -d5 * c3 * s4, d5 * s2 * s3 * s4, c_term
    gram = c_term * c_term + (d5 * s4) ** 2 * (c3 * c3 + (s2 * s3) ** 2)
    norm = math.sqrt(gram)
    if status == OK and norm <= SELF_MOTION_DEGENERACY_TOLERANCE * r_s:
        status = SELF_MOTION_UNDEFINED
    # R123 = Rz(q1) Ry(q2) Rz(q3), rows r0, r1, r2.
    r00, r01, r02 = c1 * c2 * c3 - s1 * s3, -c1 * c2 * s3 - s1 * c3, c1 * s2
    r10, r11, r12 = s1 * c2 * c3 + c1 * s3, -s1 * c2 * s3 + c1 * c3, s1 * s2
    r20, r21, r22 = -s2 * c3, s2 * s3, c2
    # {W} = R123 Ry(alpha), eq. (6): columns x_w, y_w (= R123 y), z_w = e_z (eq. 7).
    xw0, xw1, xw2 = r00 * ca - r02 * sa, r10 * ca - r12 * sa, r20 * ca - r22 * sa
    yw0, yw1, yw2 = r01, r11, r21
    ez0, ez1, ez2 = r00 * sa + r02 * ca, r10 * sa + r12 * ca, r20 * sa + r22 * ca
    return (
        float(status), s2, c2, s3, c3, s4, c4, r_s, sa, ca, sb, cb, n0, n1, n2, gram, norm,
        r00, r01, r02, r10, r11, r12, r20, r21, r22,
        xw0, xw1, xw2, yw0, yw1, yw2, ez0, ez1, ez2,
    )  # fmt: skip


@njit(cache=True)
def _positioning_rates(
    p: np.ndarray,
    r_s: float,
    s2: float,
    c2: float,
    s3: float,
    c3: float,
    sa: float,
    ca: float,
    cb: float,
    gram: float,
    px: float,
    py: float,
    scale: float,
    radial_rate_over_s4: float,
) -> tuple[float, float, float, float, bool, bool]:
    """srsik.method.decomposition.positioning_rates (eqs. 12-15, 23) for the {W} wrist velocity
    (px, py, .): model rates of joints 1-4 and whether the planar / shoulder filters acted."""
    d3, d5 = p[D_SE], p[D_EW]
    a00, a01, a02, a03 = r_s * s2 * s3, r_s * c3, 0.0, d5 * cb  # W J-bar_v (eq. 12)
    a10, a11, a12, a13 = r_s * (ca * s2 * c3 + sa * c2), -r_s * ca * s3, r_s * sa, 0.0
    planar_threshold = p[PLANAR_THRESHOLD] * (d3 + d5)
    g00 = a00 * a00 + a01 * a01 + a02 * a02 + a03 * a03
    g01 = a00 * a10 + a01 * a11 + a02 * a12 + a03 * a13
    g11 = a10 * a10 + a11 * a11 + a12 * a12 + a13 * a13
    determinant = g00 * g11 - g01 * g01
    planar_active = False
    # sigma_min(A) > threshold (with a margin) iff A A^T - t^2 I is positive definite.
    shift = planar_threshold**2 * (1.0 + _FILTER_MARGIN)
    if g00 > shift and (g00 - shift) * (g11 - shift) - g01 * g01 > 0.0:
        # Exact pinv = A^T (A A^T)^-1.
        y0 = (g11 * px - g01 * py) / determinant
        y1 = (g00 * py - g01 * px) / determinant
        q00, q01 = a00 * y0 + a10 * y1, a01 * y0 + a11 * y1
        q02, q03 = a02 * y0 + a12 * y1, a03 * y0 + a13 * y1
    else:
        planar = np.array([[a00, a01, a02, a03], [a10, a11, a12, a13]])
        q0, _, planar_active, _ = _filtered_pinv_svd(planar, planar_threshold, np.array([px, py]))
        q00, q01, q02, q03 = q0[0], q0[1], q0[2], q0[3]
    k = r_s * r_s * cb  # the corrected bracket of eq. (14)
    e0 = k * s3 * (s2 + sa * ca * c2 * c3)
    e1 = k * (2.0 * sa * sa * c2 * c2 * c3 + s2 * s2 * c3 + sa * ca * s2 * c2 * (1.0 + c3 * c3))
    e2 = k * c2 * s3 * sa * (c2 * c3 * ca - s2 * sa)
    e3 = -r_s * gram / d5
    shoulder_threshold = (
        p[SHOULDER_THRESHOLD] * r_s
    ) ** 2  # srsik.method.linalg.filtered_reciprocal
    shoulder_active = abs(gram) < shoulder_threshold
    if shoulder_active:
        t2 = shoulder_threshold * shoulder_threshold
        inverse_gram = gram * (2.0 * t2 - gram * gram) / (t2 * t2)
    else:
        inverse_gram = 1.0 / gram
    leak = d5 * q03 * inverse_gram / r_s
    along = radial_rate_over_s4 * inverse_gram / d3
    qp0 = scale * (q00 + e0 * leak) + e0 * along
    qp1 = scale * (q01 + e1 * leak) + e1 * along
    qp2 = scale * (q02 + e2 * leak) + e2 * along
    qp3 = scale * (q03 + e3 * leak) + e3 * along
    return qp0, qp1, qp2, qp3, planar_active, shoulder_active


@njit(cache=True)
def _model_angle(q: np.ndarray, p: np.ndarray, i: int, mapped: bool) -> float:
    """srsik.SRSArm.to_model for joint i: joint_signs * theta + joint_offsets."""
    return p[JOINT_SIGNS + i] * q[i] + p[JOINT_OFFSETS + i] if mapped else q[i]


@njit(cache=True)
def _filtered_pinv_svd(
    matrix: np.ndarray, threshold: float, rhs: np.ndarray
) -> tuple[np.ndarray, float, bool, np.ndarray]:
    """srsik.method.linalg.filtered_pinv applied to ``rhs``: (x, sigma_min, active, kernel row)."""
    u, sigma, vt = np.linalg.svd(matrix, full_matrices=True)
    rank = sigma.shape[0]
    t2 = threshold * threshold
    inverse = np.empty(rank)
    active = False
    for i in range(rank):
        if sigma[i] < threshold:
            inverse[i] = sigma[i] * (2.0 * t2 - sigma[i] * sigma[i]) / (t2 * t2)
            active = True
        else:
            inverse[i] = 1.0 / sigma[i]
    # pinv @ rhs = sum_r vt[r] inverse[r] (u[:, r] . rhs)
    x = np.zeros(vt.shape[0])
    for r in range(rank):
        weight = 0.0
        for i in range(u.shape[0]):
            weight += u[i, r] * rhs[i]
        x += vt[r] * (inverse[r] * weight)
    return x, sigma[rank - 1], active, _wrist_kernel(vt, sigma[rank - 1])


@njit(cache=True)
def _wrist_kernel(vt: np.ndarray, sigma_min: float) -> np.ndarray:
    """srsik.method.decomposition.wrist_kernel."""
    last = vt.shape[0] - 1
    if sigma_min > _WRIST_KERNEL_ROUND_OFF:
        return vt[last].copy()
    for axis in (3, 0):
        a, b = vt[last - 1, axis], vt[last, axis]
        projection = a * vt[last - 1] + b * vt[last]
        norm = math.sqrt(np.sum(projection * projection))
        if norm > 1e-6:
            return projection / norm
    return vt[last].copy()


@njit(cache=True)
def _det3(
    a0: float,
    a1: float,
    a2: float,
    b0: float,
    b1: float,
    b2: float,
    c0: float,
    c1: float,
    c2: float,
) -> float:
    """Determinant of the 3x3 matrix with columns a, b, c."""
    return a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1)


@njit(cache=True)
def _positive_definite_above(
    g00: float, g01: float, g02: float, g11: float, g12: float, g22: float, shift: float
) -> bool:
    """Whether G - shift I is positive definite (G symmetric 3x3): Sylvester's criterion.

    Equivalent to: the smallest eigenvalue of G exceeds ``shift``.
    """
    a, b, c = g00 - shift, g11 - shift, g22 - shift
    if a <= 0.0 or a * b - g01 * g01 <= 0.0:
        return False
    return _det3(a, g01, g02, g01, b, g12, g02, g12, c) > 0.0


@njit(cache=True)
def _rate_bounds(q: np.ndarray, p: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """srsik.method.limits.rate_bounds for robot angles q (7,), into lower and upper (7,)."""
    for i in range(7):
        lower[i], upper[i] = -np.inf, np.inf
    if p[HAS_VELOCITY_LIMITS] != 0.0:
        for i in range(7):
            lower[i] = -p[MAX_RATES + i]
            upper[i] = p[MAX_RATES + i]
    if p[HAS_POSITION_LIMITS] != 0.0:
        gain = p[POSITION_GAIN]
        for i in range(7):
            high, low = p[UPPER_LIMITS + i], p[LOWER_LIMITS + i]
            upper[i] = min(upper[i], max(gain * (high - q[i]), 0.0))
            lower[i] = max(lower[i], min(-gain * (q[i] - low), 0.0))


@njit(cache=True)
def _constraints(
    task: np.ndarray,
    null: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rows: np.ndarray,
    numbers: np.ndarray,
) -> int:
    """srsik.method.limits._constraints into rows (3, 16): a, b, c of a kappa + b mu <= c in the
    reference's order, and their row numbers; returns their count."""
    count = 0
    for r in range(16):
        if r < 14:
            j = r % 7
            b = 0.0 if abs(null[j]) <= _NULL_ROUND_OFF else null[j]
            a, c = task[j], upper[j]
            if r >= 7:
                a, b, c = -a, -b, -lower[j]
        elif r == 14:
            a, b, c = 1.0, 0.0, 1.0
        else:
            a, b, c = -1.0, 0.0, 0.0
        if math.isfinite(c) and (a != 0.0 or b != 0.0):
            rows[0, count], rows[1, count], rows[2, count] = a, b, c
            numbers[count] = r
            count += 1
    return count


@njit(cache=True)
def _feasible(rows: np.ndarray, count: int, kappa: float, mu: float) -> bool:
    """srsik.method.limits._feasible for one (kappa, mu)."""
    if not (math.isfinite(kappa) and math.isfinite(mu)):
        return False
    for r in range(count):
        task_part, null_part, c = rows[0, r] * kappa, rows[1, r] * mu, rows[2, r]
        if task_part + null_part - c > _ROUND_OFF * (abs(task_part) + abs(null_part) + abs(c)):
            return False
    return True


@njit(cache=True)
def _feasible_at_one(
    task: np.ndarray, null: np.ndarray, lower: np.ndarray, upper: np.ndarray, mu: float
) -> bool:
    """_feasible(rows, count, 1.0, mu) without building the rows (the same arithmetic)."""
    if not math.isfinite(mu):
        return False
    for j in range(7):
        b = 0.0 if abs(null[j]) <= _NULL_ROUND_OFF else null[j]
        task_part, null_part = task[j], b * mu
        size = abs(task_part) + abs(null_part)
        high, low = upper[j], lower[j]
        if math.isfinite(high) and task_part + null_part - high > _ROUND_OFF * (size + abs(high)):
            return False
        if math.isfinite(low) and -task_part - null_part + low > _ROUND_OFF * (size + abs(low)):
            return False
    return True


@njit(cache=True)
def _best_motion(
    task: np.ndarray,
    null: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    desired: float,
    weight: float,
) -> tuple[float, float, int, int]:
    """srsik.method.limits._best_motion: (kappa, mu, binding joint, second binding joint), -1 for no
    joint; the candidates in the reference's order (single rows, then pairs row-major)."""
    if _feasible_at_one(task, null, lower, upper, desired):  # the usual case, no allocation
        return 1.0, desired, -1, -1
    rows = np.empty((3, 16))
    numbers = np.empty(16, dtype=np.int64)
    count = _constraints(task, null, lower, upper, rows, numbers)
    best, best_kappa, best_mu, best_r, best_s = -np.inf, 0.0, 0.0, -1, -1
    for r in range(count):
        a, b, c = rows[0, r], rows[1, r], rows[2, r]
        if a <= 0.0:
            continue
        mu = desired - b / (a * weight)
        kappa = (c - b * mu) / a
        value = kappa - 0.5 * weight * (mu - desired) ** 2
        if value > best and _feasible(rows, count, kappa, mu):
            best, best_kappa, best_mu, best_r, best_s = value, kappa, mu, r, r
    for r in range(count):
        ar, br, cr = rows[0, r], rows[1, r], rows[2, r]
        for s in range(r + 1, count):
            a_s, b_s, c_s = rows[0, s], rows[1, s], rows[2, s]
            det = ar * b_s - a_s * br
            if det == 0.0:
                continue
            kappa = (cr * b_s - c_s * br) / det
            mu = (ar * c_s - a_s * cr) / det
            value = kappa - 0.5 * weight * (mu - desired) ** 2
            if value > best and _feasible(rows, count, kappa, mu):
                best, best_kappa, best_mu, best_r, best_s = value, kappa, mu, r, s
    if best_r < 0:
        return 0.0, 0.0, -1, -1
    if best_kappa >= 1.0:
        return 1.0, best_mu, -1, -1
    row_a, row_b = numbers[best_r], numbers[best_s]
    joint_a = row_a % 7 if row_a < 14 else -1
    joint_b = row_b % 7 if row_b < 14 else -1
    if joint_a < 0 or joint_a == joint_b:
        joint_a, joint_b = joint_b, -1
    elif joint_b >= 0 and joint_b < joint_a:
        joint_a, joint_b = joint_b, joint_a
    return max(best_kappa, 0.0), best_mu, joint_a, joint_b


@njit(cache=True)
def _outside(q: np.ndarray, p: np.ndarray) -> bool:
    """Whether a joint of q (7,) is more than LimitPolicy.outside_tolerance past a limit."""
    if p[HAS_POSITION_LIMITS] == 0.0:
        return False
    tolerance = p[OUTSIDE_LIMIT_TOLERANCE]
    for i in range(7):
        if q[i] > p[UPPER_LIMITS + i] + tolerance:
            return True
        if q[i] < p[LOWER_LIMITS + i] - tolerance:
            return True
    return False


@njit(cache=True)
def _apply_limits(q: np.ndarray, p: np.ndarray, out: np.ndarray) -> int:
    """srsik.method.limits.apply_limits on the task rates in out[QDOT:QDOT+7] with the unit null
    vector in out[LIMIT_NULL:LIMIT_NULL+7] (robot convention).

    Returns OK, or OUTSIDE_LIMITS (the reference then raises or recovers).
    """
    if _outside(q, p):
        return OUTSIDE_LIMITS
    task, null = out[LIMIT_TASK : LIMIT_TASK + 7], out[LIMIT_NULL : LIMIT_NULL + 7]
    lower, upper = out[LIMIT_LOWER : LIMIT_LOWER + 7], out[LIMIT_UPPER : LIMIT_UPPER + 7]
    velocity_limits, position_limits = p[HAS_VELOCITY_LIMITS] != 0.0, p[HAS_POSITION_LIMITS] != 0.0
    gain = p[POSITION_GAIN]
    dot = 0.0
    for i in range(7):
        task[i] = out[QDOT + i]
        low, high = -np.inf, np.inf  # srsik.method.limits.rate_bounds
        if velocity_limits:
            low, high = -p[MAX_RATES + i], p[MAX_RATES + i]
        if position_limits:
            high = min(high, max(gain * (p[UPPER_LIMITS + i] - q[i]), 0.0))
            low = max(low, min(-gain * (q[i] - p[LOWER_LIMITS + i]), 0.0))
            # srsik.method.limits.avoidance_rate's gradient, 2 (q - middle) / half^2 precomputed
            dot += p[LIMIT_WEIGHTS + i] * (q[i] - p[LIMIT_MIDDLES + i]) * null[i]
        lower[i], upper[i] = low, high
    desired = 0.0
    self_motion_gain = p[SELF_MOTION_GAIN]
    if position_limits and self_motion_gain != 0.0:
        speed = p[SELF_MOTION_SPEED]
        desired = max(-speed, min(speed, -self_motion_gain * dot))
    speed = 0.0  # srsik.method.limits._weight: self_motion_weight / |task|
    for i in range(7):
        speed += task[i] * task[i]
    speed = math.sqrt(speed)
    weight = p[SELF_MOTION_WEIGHT] / speed if speed > 0.0 else p[SELF_MOTION_WEIGHT]
    kappa, rate, joint_a, joint_b = _best_motion(task, null, lower, upper, desired, weight)
    if kappa == 1.0 and rate == 0.0:
        return OK
    # srsik.method.limits._shrink_into_bounds: an exact motion rather than a clip of one joint.
    shrink = 1.0
    for i in range(7):
        task_part, null_part = kappa * task[i], rate * null[i]
        value = task_part + null_part
        margin = _SHRINK_ROUND_OFF * (abs(task_part) + abs(null_part))
        if value > upper[i] + margin and upper[i] > 0.0:
            shrink = min(shrink, upper[i] / value)
        elif value < lower[i] - margin and lower[i] < 0.0:
            shrink = min(shrink, lower[i] / value)
    kappa, rate = kappa * shrink, rate * shrink
    for i in range(7):  # clipped as in srsik.method.limits.apply_limits (round-off only)
        out[QDOT + i] = min(max(kappa * task[i] + rate * null[i], lower[i]), upper[i])
    out[VELOCITY_SCALE] = kappa
    out[AVOIDANCE_RATE] = rate
    out[LIMITING_JOINTS] = joint_a
    out[LIMITING_JOINTS + 1] = joint_b
    return OK


# Inputs of any layout (a strided q or twist is solved without a copy), writable or not.
_VECTOR = types.Array(types.float64, 1, "A", readonly=True)
_PARAMETERS = types.Array(types.float64, 1, "C", readonly=True)
_STEP_SIGNATURE = types.int64(
    _VECTOR, _VECTOR, types.float64, types.float64, _PARAMETERS, types.float64[::1]
)


@njit(_STEP_SIGNATURE, cache=True)
def solve_step(
    q: np.ndarray,
    twist: np.ndarray,
    self_motion_rate: float,
    radial_velocity_over_s4: float,
    p: np.ndarray,
    out: np.ndarray,
) -> int:
    """One SingularityConsistentSolver.solve (eqs. 6-23 and the limits) into ``out``.

    Args:
        q: robot joint angles (7,), rad; twist: flange [v; omega] (6,), world frame (the
            TCP's, v about the TCP point, when the arm has a tool).
        self_motion_rate: rad/s along the unit null vector; radial_velocity_over_s4: the
            path-factor rule's ratio (ignored by the SC rule).
        p: parameters (``srsik._kernels.layout``); out: results (OUTPUT_SIZE,).

    Returns:
        A status code of ``srsik._kernels.layout`` (OK, or why the reference must decide).
    """
    if q.shape[0] != 7 or twist.shape[0] != 6:
        return WRONG_SHAPE
    for i in range(7):
        if not abs(q[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    for i in range(6):
        if not abs(twist[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    if not (
        abs(self_motion_rate) <= MAX_MAGNITUDE and abs(radial_velocity_over_s4) <= MAX_MAGNITUDE
    ):
        return NON_FINITE_INPUT
    d_wf = p[D_WF]

    # --- ArmState (srsik.model.state.arm_state) -------------------------------------------
    state = _positioning_state(q, p)
    if state[0] != OK:
        return int(state[0])
    _, s2, c2, s3, c3, s4, c4, r_s, sa, ca, sb, cb, n0, n1, n2, gram, norm = state[:17]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = state[17:26]
    xw0, xw1, xw2, yw0, yw1, yw2, ez0, ez1, ez2 = state[26:35]
    mapped = p[HAS_JOINT_MAP] != 0.0
    m5, m6 = _model_angle(q, p, 4, mapped), _model_angle(q, p, 5, mapped)
    s5, c5 = math.sin(m5), math.cos(m5)
    s6, c6 = math.sin(m6), math.cos(m6)
    # Flange axis R123 Ry(q4) Rz(q5) Ry(q6) e_z; the lever from the wrist centre to the flange.
    u0, u1, u2 = c4 * c5 * s6 + s4 * c6, s5 * s6, -s4 * c5 * s6 + c4 * c6
    lever0 = d_wf * (r00 * u0 + r01 * u1 + r02 * u2)
    lever1 = d_wf * (r10 * u0 + r11 * u1 + r12 * u2)
    lever2 = d_wf * (r20 * u0 + r21 * u1 + r22 * u2)
    if p[HAS_TOOL] != 0.0:  # the lever to the TCP: + R123 Ry(q4) Rz(q5) Ry(q6) Rz(q7) offset
        m7 = _model_angle(q, p, 6, mapped)
        s7, c7 = math.sin(m7), math.cos(m7)
        a0, a1, a2 = p[TOOL_OFFSET], p[TOOL_OFFSET + 1], p[TOOL_OFFSET + 2]
        a0, a1 = c7 * a0 - s7 * a1, s7 * a0 + c7 * a1  # Rz(q7)
        a0, a2 = c6 * a0 + s6 * a2, c6 * a2 - s6 * a0  # Ry(q6)
        a0, a1 = c5 * a0 - s5 * a1, s5 * a0 + c5 * a1  # Rz(q5)
        a0, a2 = c4 * a0 + s4 * a2, c4 * a2 - s4 * a0  # Ry(q4)
        lever0 += r00 * a0 + r01 * a1 + r02 * a2
        lever1 += r10 * a0 + r11 * a1 + r12 * a2
        lever2 += r20 * a0 + r21 * a1 + r22 * a2

    # --- the twist in the model base frame (SRSArm.vector_to_model) -------------------
    v0, v1, v2, w0, w1, w2 = twist[0], twist[1], twist[2], twist[3], twist[4], twist[5]
    has_base = p[HAS_BASE] != 0.0
    if has_base:
        b = p[BASE_ROTATION : BASE_ROTATION + 9]
        v0, v1, v2 = (
            v0 * b[0] + v1 * b[3] + v2 * b[6],
            v0 * b[1] + v1 * b[4] + v2 * b[7],
            v0 * b[2] + v1 * b[5] + v2 * b[8],
        )
        w0, w1, w2 = (
            w0 * b[0] + w1 * b[3] + w2 * b[6],
            w0 * b[1] + w1 * b[4] + w2 * b[7],
            w0 * b[2] + w1 * b[5] + w2 * b[8],
        )
    # Wrist-centre velocity of the flange twist (rigid body W-F): v - omega x lever.
    pv0 = v0 - (w1 * lever2 - w2 * lever1)
    pv1 = v1 - (w2 * lever0 - w0 * lever2)
    pv2 = v2 - (w0 * lever1 - w1 * lever0)

    path_factor = p[RULE] == RULE_PATH_FACTOR
    for i in range(6):
        out[COMMAND + i] = twist[i]
    if path_factor:  # SingularityConsistentSolver._followed_twist: radial speed S4 * ratio
        scale, scale_over_s4 = 1.0, 0.0
        correction = s4 * radial_velocity_over_s4 - (pv0 * ez0 + pv1 * ez1 + pv2 * ez2)
        v0, v1, v2 = v0 + correction * ez0, v1 + correction * ez1, v2 + correction * ez2
        if has_base:  # SRSArm.vector_from_model
            b = p[BASE_ROTATION : BASE_ROTATION + 9]
            out[COMMAND + 0] = b[0] * v0 + b[1] * v1 + b[2] * v2
            out[COMMAND + 1] = b[3] * v0 + b[4] * v1 + b[5] * v2
            out[COMMAND + 2] = b[6] * v0 + b[7] * v1 + b[8] * v2
            out[COMMAND + 3] = b[0] * w0 + b[1] * w1 + b[2] * w2
            out[COMMAND + 4] = b[3] * w0 + b[4] * w1 + b[5] * w2
            out[COMMAND + 5] = b[6] * w0 + b[7] * w1 + b[8] * w2
        else:
            out[COMMAND + 0], out[COMMAND + 1], out[COMMAND + 2] = v0, v1, v2
        pv0 = v0 - (w1 * lever2 - w2 * lever1)
        pv1 = v1 - (w2 * lever0 - w0 * lever2)
        pv2 = v2 - (w0 * lever1 - w1 * lever0)
    else:
        b_z, b_z_over_s4 = _sc_factors(s4, c4, int(p[REGION_ORDER]), p[REGION_THRESHOLD])
        scale, scale_over_s4 = p[ELBOW_SIGN] * b_z, p[ELBOW_SIGN] * b_z_over_s4
    # In {W}: the wrist velocity and the flange angular velocity.
    px, py, pz = (
        xw0 * pv0 + xw1 * pv1 + xw2 * pv2,
        yw0 * pv0 + yw1 * pv1 + yw2 * pv2,
        ez0 * pv0 + ez1 * pv1 + ez2 * pv2,
    )
    ox, oy, oz = (
        xw0 * w0 + xw1 * w1 + xw2 * w2,
        yw0 * w0 + yw1 * w1 + yw2 * w2,
        ez0 * w0 + ez1 * w1 + ez2 * w2,
    )
    radial_rate_over_s4 = radial_velocity_over_s4 if path_factor else scale_over_s4 * pz

    # --- positioning subchain (srsik.method.decomposition.positioning_rates, eqs. 12-15, 23) --
    qp0, qp1, qp2, qp3, planar_active, shoulder_active = _positioning_rates(
        p, r_s, s2, c2, s3, c3, sa, ca, cb, gram, px, py, scale, radial_rate_over_s4
    )

    # --- orientation (srsik.method.decomposition._complete_rates, eqs. 21-22) ----------------
    # Relative wrist angular velocity: scale W omega_7 - W omega_4 (forearm Jacobian).
    rel0 = scale * ox - ((-s2 * c3 * ca - sa * c2) * qp0 + ca * s3 * qp1 - sa * qp2)
    rel1 = scale * oy - (s2 * s3 * qp0 + c3 * qp1 + qp3)
    rel2 = scale * oz - ((-s2 * c3 * sa + ca * c2) * qp0 + sa * s3 * qp1 + ca * qp2)
    # Normalised J-bar_omega, columns m0..m3 (the fourth is the self-motion, ERRATA item 4).
    m00, m10, m20 = sb, 0.0, cb
    m01, m11, m21 = -cb * s5, c5, sb * s5
    m02, m12, m22 = sb * c6 + cb * c5 * s6, s5 * s6, cb * c6 - sb * c5 * s6
    m03, m13, m23 = 0.0, 0.0, r_s * s2 / norm
    h00 = m00 * m00 + m01 * m01 + m02 * m02 + m03 * m03
    h01 = m00 * m10 + m01 * m11 + m02 * m12 + m03 * m13
    h02 = m00 * m20 + m01 * m21 + m02 * m22 + m03 * m23
    h11 = m10 * m10 + m11 * m11 + m12 * m12 + m13 * m13
    h12 = m10 * m20 + m11 * m21 + m12 * m22 + m13 * m23
    h22 = m20 * m20 + m21 * m21 + m22 * m22 + m23 * m23
    wrist_threshold = p[WRIST_THRESHOLD]
    wrist_active = False
    if _positive_definite_above(
        h00, h01, h02, h11, h12, h22, wrist_threshold**2 * (1.0 + _FILTER_MARGIN)
    ):
        # Exact pinv = M^T (M M^T)^-1 (adjugate), kernel = the 4D cross product of the rows.
        i00, i01, i02 = h11 * h22 - h12 * h12, h02 * h12 - h01 * h22, h01 * h12 - h02 * h11
        i11, i12, i22 = h00 * h22 - h02 * h02, h01 * h02 - h00 * h12, h00 * h11 - h01 * h01
        det = h00 * i00 + h01 * i01 + h02 * i02
        y0 = (i00 * rel0 + i01 * rel1 + i02 * rel2) / det
        y1 = (i01 * rel0 + i11 * rel1 + i12 * rel2) / det
        y2 = (i02 * rel0 + i12 * rel1 + i22 * rel2) / det
        x0 = m00 * y0 + m10 * y1 + m20 * y2
        x1 = m01 * y0 + m11 * y1 + m21 * y2
        x2 = m02 * y0 + m12 * y1 + m22 * y2
        x3 = m03 * y0 + m13 * y1 + m23 * y2
        k0 = _det3(m01, m11, m21, m02, m12, m22, m03, m13, m23)
        k1 = -_det3(m00, m10, m20, m02, m12, m22, m03, m13, m23)
        k2 = _det3(m00, m10, m20, m01, m11, m21, m03, m13, m23)
        k3 = -_det3(m00, m10, m20, m01, m11, m21, m02, m12, m22)
        length = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2 + k3 * k3)
        k0, k1, k2, k3 = k0 / length, k1 / length, k2 / length, k3 / length
        wrist_sigma_min = math.nan  # computed on demand from the matrix kept here
        if p[DIAGNOSTICS] != 0.0:
            w = WRIST_MATRIX
            out[w], out[w + 1], out[w + 2], out[w + 3] = m00, m01, m02, m03
            out[w + 4], out[w + 5], out[w + 6], out[w + 7] = m10, m11, m12, m13
            out[w + 8], out[w + 9], out[w + 10], out[w + 11] = m20, m21, m22, m23
    else:
        wrist = np.array([[m00, m01, m02, m03], [m10, m11, m12, m13], [m20, m21, m22, m23]])
        x, wrist_sigma_min, wrist_active, kernel = _filtered_pinv_svd(
            wrist, wrist_threshold, np.array([rel0, rel1, rel2])
        )
        x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
        k0, k1, k2, k3 = kernel[0], kernel[1], kernel[2], kernel[3]
    # Sign of the null vector (srsik.method.decomposition.null_vector_flipped): positive swivel
    # about e_z; without a swivel (S6 = 0), joint 5's component positive.
    # Its floor (srsik.method.decomposition.swivel_round_off): above the threshold, wrist_sigma_min
    # is NaN here unless diagnosed, and the floor does not depend on it.
    below = wrist_active or wrist_sigma_min < wrist_threshold
    if below and wrist_sigma_min <= _WRIST_KERNEL_ROUND_OFF:
        floor = _SWIVEL_ROUND_OFF  # a planar kernel: _wrist_kernel's choice is exact
    else:
        floor = max(_SWIVEL_ROUND_OFF, 1e-14 / (wrist_sigma_min if below else wrist_threshold))
    if abs(k3) <= floor:
        flip = k0 < 0.0
    else:
        swivel = k3 * s2
        flip = swivel < 0.0 or (swivel == 0.0 and k3 < 0.0)
    if flip:
        k0, k1, k2, k3 = -k0, -k1, -k2, -k3
    if self_motion_rate != 0.0:
        x0 += self_motion_rate * k0
        x1 += self_motion_rate * k1
        x2 += self_motion_rate * k2
        x3 += self_motion_rate * k3

    # --- joint rates of eq. (23), robot convention (SRSArm.rates_from_model) -----------
    sm, sk = x3 / norm, k3 / norm
    model_rates = (qp0 + sm * n0, qp1 + sm * n1, qp2 + sm * n2, qp3, x0, x1, x2)
    null_model = (sk * n0, sk * n1, sk * n2, 0.0, k0, k1, k2)
    for i in range(7):
        out[QDOT + i] = p[JOINT_SIGNS + i] * model_rates[i] if mapped else model_rates[i]
        out[Q_COPY + i] = q[i]
    out[VELOCITY_SCALE] = 1.0
    out[AVOIDANCE_RATE] = 0.0
    out[LIMITING_JOINTS] = -1.0
    out[LIMITING_JOINTS + 1] = -1.0
    if p[LIMITS_ON] != 0.0 and (p[HAS_POSITION_LIMITS] != 0.0 or p[HAS_VELOCITY_LIMITS] != 0.0):
        for i in range(7):
            out[LIMIT_NULL + i] = p[JOINT_SIGNS + i] * null_model[i] if mapped else null_model[i]
        status = _apply_limits(q, p, out)
        if status != OK:
            return status
    out[SCALE] = scale * out[VELOCITY_SCALE]
    out[S4], out[R_S], out[S2], out[C3] = s4, r_s, s2, c3
    out[SHOULDER_INDEX], out[S6], out[C5] = norm / r_s, s6, c5
    out[WRIST_SIGMA_MIN] = wrist_sigma_min
    out[PLANAR_ACTIVE] = 1.0 if planar_active else 0.0
    out[SHOULDER_ACTIVE] = 1.0 if shoulder_active else 0.0
    out[WRIST_ACTIVE] = 1.0 if wrist_active else 0.0
    return OK


_BATCH_SIGNATURE = types.void(
    types.Array(types.float64, 2, "A", readonly=True),
    types.Array(types.float64, 2, "A", readonly=True),
    types.Array(types.float64, 1, "C", readonly=True),
    types.Array(types.float64, 1, "C", readonly=True),
    _PARAMETERS,
    types.float64[:, ::1],
    types.float64[::1],
    types.int64[::1],
)
_ROWS_PER_TASK = 256


@njit(cache=True)
def _solve_rows(
    start: int,
    stop: int,
    q: np.ndarray,
    twists: np.ndarray,
    self_motion_rates: np.ndarray,
    radial_velocities_over_s4: np.ndarray,
    p: np.ndarray,
    qdot: np.ndarray,
    scale: np.ndarray,
    status: np.ndarray,
    results: np.ndarray,
) -> None:
    """Rows start..stop-1 of a batch (``results``: the scratch array of one :func:`solve_step`).

    The one row loop of :func:`solve_batch` and :func:`solve_batch_serial`, so both give the
    same bits."""
    for i in range(start, stop):
        status[i] = solve_step(
            q[i], twists[i], self_motion_rates[i], radial_velocities_over_s4[i], p, results
        )
        solved = status[i] == OK
        for j in range(7):
            qdot[i, j] = results[QDOT + j] if solved else np.nan
        scale[i] = results[SCALE] if solved else np.nan


@njit(_BATCH_SIGNATURE, cache=True, parallel=True)
def solve_batch(
    q: np.ndarray,
    twists: np.ndarray,
    self_motion_rates: np.ndarray,
    radial_velocities_over_s4: np.ndarray,
    p: np.ndarray,
    qdot: np.ndarray,
    scale: np.ndarray,
    status: np.ndarray,
) -> None:
    """:func:`solve_step` for every row of q (N, 7) and twists (N, 6), in parallel (tasks of
    :data:`_ROWS_PER_TASK` rows on numba's threads, as many as ``numba.get_num_threads()``).

    Writes qdot (N, 7), scale (N,) and the status of each row; a row whose status is not OK
    gets NaN (the caller asks the reference about it).
    """
    rows = q.shape[0]
    tasks = (rows + _ROWS_PER_TASK - 1) // _ROWS_PER_TASK
    for task in prange(tasks):
        results = np.empty(OUTPUT_SIZE)
        start = task * _ROWS_PER_TASK
        stop = min(rows, start + _ROWS_PER_TASK)
        _solve_rows(
            start,
            stop,
            q,
            twists,
            self_motion_rates,
            radial_velocities_over_s4,
            p,
            qdot,
            scale,
            status,
            results,
        )


@njit(_BATCH_SIGNATURE, cache=True)
def solve_batch_serial(
    q: np.ndarray,
    twists: np.ndarray,
    self_motion_rates: np.ndarray,
    radial_velocities_over_s4: np.ndarray,
    p: np.ndarray,
    qdot: np.ndarray,
    scale: np.ndarray,
    status: np.ndarray,
) -> None:
    """:func:`solve_batch` on the calling thread only (no thread pool, no wake-up, no join)."""
    results = np.empty(OUTPUT_SIZE)
    _solve_rows(
        0,
        q.shape[0],
        q,
        twists,
        self_motion_rates,
        radial_velocities_over_s4,
        p,
        qdot,
        scale,
        status,
        results,
    )


@njit(cache=True)
def flange_jacobians(
    q: np.ndarray, p: np.ndarray, jacobian: np.ndarray, wrist_jacobian: np.ndarray
) -> np.ndarray:
    """SRSArm.jacobian, SRSArm.position_jacobian and srsik.singularity_measures at once.

    Args:
        q: robot joint angles, (7,) or (4,) (joints 1-4), rad; p: the arm's parameters.
        jacobian: out, (6, 7) flange (TCP) Jacobian [linear; angular], world frame (untouched
            for a (4,) q); wrist_jacobian: out, (3, 4) wrist-centre Jacobian J_v, world frame.

    Returns:
        The measures (s4, r_s, s2, c3, shoulder_index, s6, c5), (7,); s6, c5 NaN for a (4,) q.
    """
    width = q.shape[0]
    d3, d5 = p[D_SE], p[D_EW]
    mapped = p[HAS_JOINT_MAP] != 0.0
    model = np.empty(width)
    for i in range(width):
        model[i] = _model_angle(q, p, i, mapped)
    # Joint axes (model base frame): z of frame i-1 for odd joints, y for even ones.
    rotation = np.eye(3)
    axes = np.empty((width, 3))
    points = np.empty((4, 3))  # shoulder, elbow, wrist centre, flange
    points[0, 0], points[0, 1], points[0, 2] = 0.0, 0.0, p[D_BS]
    for i in range(width):
        about_z = i % 2 == 0
        for k in range(3):
            axes[i, k] = rotation[k, 2] if about_z else rotation[k, 1]
        c, s = math.cos(model[i]), math.sin(model[i])
        for k in range(3):  # rotation @ Rz(angle) or rotation @ Ry(angle), column updates
            x = rotation[k, 0]
            if about_z:
                y = rotation[k, 1]
                rotation[k, 0], rotation[k, 1] = c * x + s * y, c * y - s * x
            else:
                z = rotation[k, 2]
                rotation[k, 0], rotation[k, 2] = c * x - s * z, s * x + c * z
        if i == 2 or i == 3 or i == 6:  # z after joints 3, 4, 7: upper arm, forearm, hand
            row = 1 if i == 2 else (2 if i == 3 else 3)
            length = d3 if i == 2 else (d5 if i == 3 else p[D_WF])
            for k in range(3):
                points[row, k] = points[row - 1, k] + length * rotation[k, 2]
            if i == 6 and p[HAS_TOOL] != 0.0:  # the TCP: + R_7 offset
                for k in range(3):
                    points[3, k] += (
                        rotation[k, 0] * p[TOOL_OFFSET]
                        + rotation[k, 1] * p[TOOL_OFFSET + 1]
                        + rotation[k, 2] * p[TOOL_OFFSET + 2]
                    )
    has_base = p[HAS_BASE] != 0.0
    b = p[BASE_ROTATION : BASE_ROTATION + 9]
    for i in range(4):
        origin = 0 if i < 3 else 1
        _axis_column(axes[i], points[2], points[origin], p, i, mapped, has_base, b, wrist_jacobian)
    if width == 7:
        for i in range(7):
            origin = 0 if i < 3 else (1 if i == 3 else 2)
            _axis_column(axes[i], points[3], points[origin], p, i, mapped, has_base, b, jacobian)
    # srsik.method.singularity.singularity_measures
    s2, c2 = math.sin(model[1]), math.cos(model[1])
    s3, c3 = math.sin(model[2]), math.cos(model[2])
    s4 = math.sin(model[3])
    half = math.cos(0.5 * model[3])
    radial = (d3 - d5) + 2.0 * d5 * half * half  # srsik.model.arm.triangle_legs
    r_s = math.hypot(radial, d5 * s4)
    c_term = radial * s2 + d5 * c2 * c3 * s4  # eq. (8), srsik.model.state.self_motion_terms
    gram = c_term * c_term + (d5 * s4) ** 2 * (c3 * c3 + (s2 * s3) ** 2)
    measures = np.empty(7)
    measures[0], measures[1], measures[2], measures[3] = s4, r_s, s2, c3
    measures[4] = math.sqrt(gram) / r_s if r_s > 0.0 else 0.0
    measures[5] = math.sin(model[5]) if width == 7 else math.nan
    measures[6] = math.cos(model[4]) if width == 7 else math.nan
    return measures


@njit(cache=True)
def _axis_column(
    axis: np.ndarray,
    point: np.ndarray,
    origin: np.ndarray,
    p: np.ndarray,
    i: int,
    mapped: bool,
    has_base: bool,
    b: np.ndarray,
    out: np.ndarray,
) -> None:
    """Column i of a geometric Jacobian: [axis x (point - origin); axis] (rows as out has),
    per robot joint rate (sign) and in the world frame (base rotation)."""
    lever0, lever1, lever2 = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    column = np.empty(6)
    column[0] = axis[1] * lever2 - axis[2] * lever1
    column[1] = axis[2] * lever0 - axis[0] * lever2
    column[2] = axis[0] * lever1 - axis[1] * lever0
    column[3], column[4], column[5] = axis[0], axis[1], axis[2]
    if mapped:
        sign = p[JOINT_SIGNS + i]
        for k in range(6):
            column[k] *= sign
    rows = out.shape[0]
    for block in range(rows // 3):
        x, y, z = column[3 * block], column[3 * block + 1], column[3 * block + 2]
        if has_base:
            x, y, z = (
                b[0] * x + b[1] * y + b[2] * z,
                b[3] * x + b[4] * y + b[5] * z,
                b[6] * x + b[7] * y + b[8] * z,
            )
        out[3 * block, i], out[3 * block + 1, i], out[3 * block + 2, i] = x, y, z


@njit(cache=True)
def positioning_step(
    q: np.ndarray,
    wrist_velocity: np.ndarray,
    radial_velocity_over_s4: float,
    self_motion_coefficient: float,
    p: np.ndarray,
    out: np.ndarray,
) -> int:
    """One PositioningSolver.solve (eqs. 6-19 for joints 1-4 and the limits) into ``out``.

    Args:
        q: robot joint angles, (4,) or (7,), rad; wrist_velocity: wrist-centre velocity (3,),
            world frame, m/s. radial_velocity_over_s4: the path-factor rule's ratio (ignored by
            the SC rule); self_motion_coefficient: b_sm of eq. (19), 1/m.
        p: parameters (``srsik._kernels.layout``); out: results (OUTPUT_SIZE,): QDOT (zeros
            beyond joint 4), SCALE, the limit fields, the measures (S6, C5 NaN for a (4,) q),
            PLANAR_ACTIVE, SHOULDER_ACTIVE and COMMAND[0:3], the wrist velocity followed.

    Returns:
        A status code of ``srsik._kernels.layout``.
    """
    width = q.shape[0]
    if (width != 4 and width != 7) or wrist_velocity.shape[0] != 3:
        return WRONG_SHAPE
    for i in range(width):
        if not abs(q[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    for i in range(3):
        if not abs(wrist_velocity[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    if not (
        abs(self_motion_coefficient) <= MAX_MAGNITUDE
        and abs(radial_velocity_over_s4) <= MAX_MAGNITUDE
    ):
        return NON_FINITE_INPUT
    state = _positioning_state(q, p)
    if state[0] != OK:
        return int(state[0])
    _, s2, c2, s3, c3, s4, c4, r_s, sa, ca, sb, cb, n0, n1, n2, gram, norm = state[:17]
    xw0, xw1, xw2, yw0, yw1, yw2, ez0, ez1, ez2 = state[26:35]
    v0, v1, v2 = wrist_velocity[0], wrist_velocity[1], wrist_velocity[2]
    has_base = p[HAS_BASE] != 0.0
    b = p[BASE_ROTATION : BASE_ROTATION + 9]
    if has_base:  # SRSArm.vector_to_model
        v0, v1, v2 = (
            v0 * b[0] + v1 * b[3] + v2 * b[6],
            v0 * b[1] + v1 * b[4] + v2 * b[7],
            v0 * b[2] + v1 * b[5] + v2 * b[8],
        )
    px = xw0 * v0 + xw1 * v1 + xw2 * v2
    py = yw0 * v0 + yw1 * v1 + yw2 * v2
    pz = ez0 * v0 + ez1 * v1 + ez2 * v2
    for i in range(3):
        out[COMMAND + i] = wrist_velocity[i]
    out[COMMAND + 3], out[COMMAND + 4], out[COMMAND + 5] = 0.0, 0.0, 0.0
    if p[RULE] == RULE_PATH_FACTOR:
        scale, radial_rate_over_s4 = 1.0, radial_velocity_over_s4
        pz = s4 * radial_velocity_over_s4  # the radial part followed: S4 times the ratio
        f0 = xw0 * px + yw0 * py + ez0 * pz  # {W} -> model base frame
        f1 = xw1 * px + yw1 * py + ez1 * pz
        f2 = xw2 * px + yw2 * py + ez2 * pz
        if has_base:  # SRSArm.vector_from_model
            f0, f1, f2 = (
                b[0] * f0 + b[1] * f1 + b[2] * f2,
                b[3] * f0 + b[4] * f1 + b[5] * f2,
                b[6] * f0 + b[7] * f1 + b[8] * f2,
            )
        out[COMMAND], out[COMMAND + 1], out[COMMAND + 2] = f0, f1, f2
    else:
        b_z, b_z_over_s4 = _sc_factors(s4, c4, int(p[REGION_ORDER]), p[REGION_THRESHOLD])
        scale = p[ELBOW_SIGN] * b_z
        radial_rate_over_s4 = p[ELBOW_SIGN] * b_z_over_s4 * pz
    qp0, qp1, qp2, qp3, planar_active, shoulder_active = _positioning_rates(
        p, r_s, s2, c2, s3, c3, sa, ca, cb, gram, px, py, scale, radial_rate_over_s4
    )
    # Eq. (19): the task plus b_sm n_sm, robot convention; the null vector n_sm / |n_sm|.
    mapped = p[HAS_JOINT_MAP] != 0.0
    bsm = self_motion_coefficient
    model_rates = (qp0 + bsm * n0, qp1 + bsm * n1, qp2 + bsm * n2, qp3)
    null_model = (n0 / norm, n1 / norm, n2 / norm, 0.0)
    for i in range(7):
        out[QDOT + i] = 0.0
        out[LIMIT_NULL + i] = 0.0
        out[Q_COPY + i] = q[i] if i < width else 0.0  # q padded to 7 joints
    for i in range(4):
        sign = p[JOINT_SIGNS + i] if mapped else 1.0
        out[QDOT + i] = sign * model_rates[i] if mapped else model_rates[i]
        out[LIMIT_NULL + i] = sign * null_model[i] if mapped else null_model[i]
    out[VELOCITY_SCALE] = 1.0
    out[AVOIDANCE_RATE] = 0.0
    out[LIMITING_JOINTS] = -1.0
    out[LIMITING_JOINTS + 1] = -1.0
    if p[LIMITS_ON] != 0.0 and (p[HAS_POSITION_LIMITS] != 0.0 or p[HAS_VELOCITY_LIMITS] != 0.0):
        # Joints beyond 4 neither move nor bind (task and null components are zero there).
        status = _apply_limits(out[Q_COPY : Q_COPY + 7], p, out)
        if status != OK:
            return status
    out[SCALE] = scale * out[VELOCITY_SCALE]
    out[S4], out[R_S], out[S2], out[C3] = s4, r_s, s2, c3
    out[SHOULDER_INDEX], out[S6], out[C5] = norm / r_s, math.nan, math.nan
    if width == 7:  # the wrist's measures too, as srsik.method.singularity.SingularityMeasures
        out[S6] = math.sin(_model_angle(q, p, 5, mapped))
        out[C5] = math.cos(_model_angle(q, p, 4, mapped))
    out[WRIST_SIGMA_MIN] = math.nan
    out[PLANAR_ACTIVE] = 1.0 if planar_active else 0.0
    out[SHOULDER_ACTIVE] = 1.0 if shoulder_active else 0.0
    out[WRIST_ACTIVE] = 0.0
    return OK


@njit(cache=True)
def baseline_step(
    q: np.ndarray,
    command: np.ndarray,
    p: np.ndarray,
    kind: int,
    damping: float,
    threshold: float,
    out: np.ndarray,
) -> int:
    """One PseudoinverseSolver / DampedLeastSquaresSolver solve (srsik.solvers.baselines).

    Args:
        q: robot joint angles, (7,) for the flange twist command (6,), or (4,)/(7,) for the
            wrist-centre velocity command (3,) of the positioning subchain, rad.
        kind: PSEUDOINVERSE (cut-off 1e-15 sigma_max, numpy's default), DAMPED_FIXED or
            DAMPED_ADAPTIVE (lambda^2 = damping^2 (1 - (sigma_min / threshold)^2) below it).
        p: the arm's parameters, LIMITS_ON when the rates are clipped to the rate bounds.
        out: (BASELINE_OUTPUT_SIZE,), see ``srsik._kernels.layout``.

    Returns:
        OK, WRONG_SHAPE or NON_FINITE_INPUT.
    """
    width, size = q.shape[0], command.shape[0]
    full = size == 6
    if (full and width != 7) or (not full and (size != 3 or (width != 4 and width != 7))):
        return WRONG_SHAPE
    for i in range(width):
        if not abs(q[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    for i in range(size):
        if not abs(command[i]) <= MAX_MAGNITUDE:
            return NON_FINITE_INPUT
    jacobian, wrist_jacobian = np.empty((6, 7)), np.empty((3, 4))
    measures = flange_jacobians(q, p, jacobian, wrist_jacobian)
    matrix = jacobian if full else wrist_jacobian
    u, sigma, vt = np.linalg.svd(matrix, full_matrices=False)
    count = sigma.shape[0]
    gains = np.zeros(count)
    lam2 = 0.0
    if kind == PSEUDOINVERSE:
        cutoff = 1e-15 * sigma[0]
        for r in range(count):
            if sigma[r] > cutoff:
                gains[r] = 1.0 / sigma[r]
    else:
        if kind == DAMPED_FIXED:
            lam2 = damping * damping
        elif sigma[count - 1] < threshold:
            lam2 = damping * damping * (1.0 - (sigma[count - 1] / threshold) ** 2)
        for r in range(count):
            denominator = sigma[r] * sigma[r] + lam2
            if denominator > 0.0:
                gains[r] = sigma[r] / denominator
    columns = matrix.shape[1]
    rates = np.zeros(columns)
    for r in range(count):  # V diag(gains) U^T command
        weight = 0.0
        for i in range(size):
            weight += u[i, r] * command[i]
        weight *= gains[r]
        for j in range(columns):
            rates[j] += vt[r, j] * weight
    clipped = 0
    if p[LIMITS_ON] != 0.0 and (p[HAS_POSITION_LIMITS] != 0.0 or p[HAS_VELOCITY_LIMITS] != 0.0):
        padded, lower, upper = np.zeros(7), np.empty(7), np.empty(7)
        for i in range(width):
            padded[i] = q[i]
        if _outside(padded, p):
            return OUTSIDE_LIMITS
        _rate_bounds(padded, p, lower, upper)
        for j in range(columns):
            limited = min(max(rates[j], lower[j]), upper[j])
            if limited != rates[j]:
                clipped |= 1 << j
                rates[j] = limited
    residual, norm = 0.0, 0.0
    for i in range(size):
        achieved = 0.0
        for j in range(columns):
            achieved += matrix[i, j] * rates[j]
        residual += (achieved - command[i]) ** 2
        norm += command[i] * command[i]
    for i in range(7):
        out[BASELINE_QDOT + i] = rates[i] if i < columns else 0.0
        out[BASELINE_MEASURES + i] = measures[i]
    out[DAMPED] = 1.0 if lam2 > 0.0 else 0.0
    out[INEXACT] = 1.0 if math.sqrt(residual) > _EXACTNESS_TOLERANCE * math.sqrt(norm) else 0.0
    out[CLIPPED_MASK] = clipped
    return OK


@njit(cache=True)
def model_flange_pose(q: np.ndarray, p: np.ndarray, pose: np.ndarray) -> None:
    """SRSArm.fk before the tip and base maps: the flange pose in the model base frame.

    Args:
        q: robot joint angles (7,), rad; p: the arm's parameters; pose: out, (4, 4).
    """
    mapped = p[HAS_JOINT_MAP] != 0.0
    rotation = np.eye(3)
    position = np.zeros(3)
    position[2] = p[D_BS]
    for i in range(7):
        c, s = math.cos(_model_angle(q, p, i, mapped)), math.sin(_model_angle(q, p, i, mapped))
        for k in range(3):  # rotation @ Rz(angle) (odd joints) or rotation @ Ry(angle)
            x = rotation[k, 0]
            if i % 2 == 0:
                y = rotation[k, 1]
                rotation[k, 0], rotation[k, 1] = c * x + s * y, c * y - s * x
            else:
                z = rotation[k, 2]
                rotation[k, 0], rotation[k, 2] = c * x - s * z, s * x + c * z
        if i == 2 or i == 3 or i == 6:  # along z after joints 3, 4, 7
            length = p[D_SE] if i == 2 else (p[D_EW] if i == 3 else p[D_WF])
            for k in range(3):
                position[k] += length * rotation[k, 2]
    for k in range(3):
        for j in range(3):
            pose[k, j] = rotation[k, j]
        pose[k, 3] = position[k]
        pose[3, k] = 0.0
    pose[3, 3] = 1.0
