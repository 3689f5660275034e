"""Compiled (numba) kernels of the solvers: the singularity-consistent step (eqs. 5-23) and its
batch form, the positioning step, the baselines' step and the flange Jacobians.

The numpy implementation is the reference. The steps are built from named stages, each the twin
of a reference function of the same name: :func:`arm_state` (``srsik.model.state.arm_state``),
the decomposition's :func:`wrist_velocities`, :func:`planar_jacobian`,
:func:`singular_kernel_numerator`, :func:`inverse_self_motion_gram`,
:func:`nonsingular_component`, :func:`singular_component`, :func:`positioning_solution`,
:func:`relative_wrist_angular_velocity`, :func:`wrist_jacobian_with_self_motion`,
:func:`wrist_and_self_motion_rates`, :func:`wrist_kernel`, :func:`swivel_round_off`,
:func:`null_vector_flipped` and :func:`complete_solution` (``srsik.method.decomposition``),
:func:`sc_factors` (``srsik.method.scaling``), :func:`filtered_reciprocal` and
:func:`filtered_pinv` (``srsik.method.linalg``), and the joint-limit stages
(``srsik.method.limits``). A change to the method is one edit in each file of a pair;
``tests/kernels/test_compiled.py`` compares every stage with its twin and the whole steps with
the reference solvers (to 1e-12 in general; docs/derivation.md section 16 has where round-off
allows more). The stages work on scalars (a stage's vector is a tuple; the arm's state a
:class:`KernelState`) and numba inlines them into the steps. The SC step allocates no heap
memory except where a joint limit binds (the limits' candidate search allocates two small
arrays) and near the sets where the decomposition has no exact answer (derivation section 9),
where a bounded inverse may act: there it calls the same SVD-based filter as the reference.

All stages live in this one file: numba caches each function's machine code against its own
file, so a callee in another file could change without its callers being recompiled.

Importing this module imports numba; ``srsik._kernels.load`` does so on first use only.
"""

from __future__ import annotations

import math
from typing import NamedTuple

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


# ------------------------------------------------------------------ the arm's state
class KernelState(NamedTuple):
    """:class:`srsik.model.state.ArmState` of the compiled steps: what the stages read.

    Model angles' sines and cosines s2..c6 (joints 5 and 6 NaN for a 4-joint q); the S-E-W
    triangle (r_s, alpha, beta); n_sm = (n0, n1, n2, 0) of eq. (8), its Gram D and norm; R123 =
    Rz(q1) Ry(q2) Rz(q3) row-major (r00..r22); the axes of {W} in the model base frame (x_w,
    y_w, z_w = e_z; eqs. 6-7).
    """

    s2: float
    c2: float
    s3: float
    c3: float
    s4: float
    c4: float
    s5: float
    c5: float
    s6: float
    c6: float
    r_s: float
    sin_alpha: float
    cos_alpha: float
    sin_beta: float
    cos_beta: float
    n0: float
    n1: float
    n2: float
    self_motion_gram: float
    self_motion_norm: float
    r00: float
    r01: float
    r02: float
    r10: float
    r11: float
    r12: float
    r20: float
    r21: float
    r22: float
    xw0: float
    xw1: float
    xw2: float
    yw0: float
    yw1: float
    yw2: float
    ez0: float
    ez1: float
    ez2: float


@njit(cache=True, inline="always")
def _model_angle(q: np.ndarray, p: np.ndarray, i: int, mapped: bool) -> float:
    """srsik.SRSArm.to_model for joint i: joint_signs * theta + joint_offsets."""
    return p[JOINT_SIGNS + i] * q[i] + p[JOINT_OFFSETS + i] if mapped else q[i]


@njit(cache=True, inline="always")
def arm_state(q: np.ndarray, p: np.ndarray) -> tuple[int, KernelState]:
    """srsik.model.state.arm_state for robot angles q, (4,) or (7,): (status, state); status
    WRIST_AT_SHOULDER or SELF_MOTION_UNDEFINED where the reference refuses q."""
    d3, d5 = p[D_SE], p[D_EW]
    mapped = p[HAS_JOINT_MAP] != 0.0
    m1, m2 = _model_angle(q, p, 0, mapped), _model_angle(q, p, 1, mapped)
    m3, m4 = _model_angle(q, p, 2, mapped), _model_angle(q, p, 3, mapped)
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
    gram = c_term * c_term + (d5 * s4) ** 2 * (c3 * c3 + (s2 * s3) ** 2)
    norm = math.sqrt(gram)
    if status == OK and norm <= SELF_MOTION_DEGENERACY_TOLERANCE * r_s:
        status = SELF_MOTION_UNDEFINED
    s5 = c5 = s6 = c6 = math.nan
    if q.shape[0] == 7:
        m5, m6 = _model_angle(q, p, 4, mapped), _model_angle(q, p, 5, mapped)
        s5, c5 = math.sin(m5), math.cos(m5)
        s6, c6 = math.sin(m6), math.cos(m6)
    # R123 = Rz(q1) Ry(q2) Rz(q3), rows r0, r1, r2.
    r00, r01, r02 = c1 * c2 * c3 - s1 * s3, -c1 * c2 * s3 - s1 * c3, c1 * s2
    r10, r11, r12 = s1 * c2 * c3 + c1 * s3, -s1 * c2 * s3 + c1 * c3, s1 * s2
    r20, r21, r22 = -s2 * c3, s2 * s3, c2
    state = KernelState(
        s2, c2, s3, c3, s4, c4, s5, c5, s6, c6, r_s, sa, ca, sb, cb,
        -d5 * c3 * s4, d5 * s2 * s3 * s4, c_term, gram, norm,
        r00, r01, r02, r10, r11, r12, r20, r21, r22,
        # {W} = R123 Ry(alpha), eq. (6): columns x_w, y_w (= R123 y), z_w = e_z (eq. 7).
        r00 * ca - r02 * sa, r10 * ca - r12 * sa, r20 * ca - r22 * sa,
        r01, r11, r21,
        r00 * sa + r02 * ca, r10 * sa + r12 * ca, r20 * sa + r22 * ca,
    )  # fmt: skip
    return status, state


@njit(cache=True, inline="always")
def flange_lever(state: KernelState, q: np.ndarray, p: np.ndarray) -> tuple[float, float, float]:
    """state.flange_position - state.wrist_center (plus SRSArm.tool_lever with a tool), model
    base frame, m: the lever from the wrist centre to the point the twist is given at."""
    d_wf, s4, c4 = p[D_WF], state.s4, state.c4
    s5, c5, s6, c6 = state.s5, state.c5, state.s6, state.c6
    # Flange axis R123 Ry(q4) Rz(q5) Ry(q6) e_z.
    u0, u1, u2 = c4 * c5 * s6 + s4 * c6, s5 * s6, -s4 * c5 * s6 + c4 * c6
    lever0 = d_wf * (state.r00 * u0 + state.r01 * u1 + state.r02 * u2)
    lever1 = d_wf * (state.r10 * u0 + state.r11 * u1 + state.r12 * u2)
    lever2 = d_wf * (state.r20 * u0 + state.r21 * u1 + state.r22 * u2)
    if p[HAS_TOOL] != 0.0:  # the lever to the TCP: + R123 Ry(q4) Rz(q5) Ry(q6) Rz(q7) offset
        m7 = _model_angle(q, p, 6, p[HAS_JOINT_MAP] != 0.0)
        s7, c7 = math.sin(m7), math.cos(m7)
        a0, a1, a2 = p[TOOL_OFFSET], p[TOOL_OFFSET + 1], p[TOOL_OFFSET + 2]
        a0, a1 = c7 * a0 - s7 * a1, s7 * a0 + c7 * a1  # Rz(q7)
        a0, a2 = c6 * a0 + s6 * a2, c6 * a2 - s6 * a0  # Ry(q6)
        a0, a1 = c5 * a0 - s5 * a1, s5 * a0 + c5 * a1  # Rz(q5)
        a0, a2 = c4 * a0 + s4 * a2, c4 * a2 - s4 * a0  # Ry(q4)
        lever0 += state.r00 * a0 + state.r01 * a1 + state.r02 * a2
        lever1 += state.r10 * a0 + state.r11 * a1 + state.r12 * a2
        lever2 += state.r20 * a0 + state.r21 * a1 + state.r22 * a2
    return lever0, lever1, lever2


@njit(cache=True, inline="always")
def vector_to_model(p: np.ndarray, x: float, y: float, z: float) -> tuple[float, float, float]:
    """SRSArm.vector_to_model: a world-frame vector in the model base frame."""
    if p[HAS_BASE] == 0.0:
        return x, y, z
    b = p[BASE_ROTATION : BASE_ROTATION + 9]
    return (
        x * b[0] + y * b[3] + z * b[6],
        x * b[1] + y * b[4] + z * b[7],
        x * b[2] + y * b[5] + z * b[8],
    )


@njit(cache=True, inline="always")
def vector_from_model(p: np.ndarray, x: float, y: float, z: float) -> tuple[float, float, float]:
    """SRSArm.vector_from_model: a model-base-frame vector in the world frame."""
    if p[HAS_BASE] == 0.0:
        return x, y, z
    b = p[BASE_ROTATION : BASE_ROTATION + 9]
    return (
        b[0] * x + b[1] * y + b[2] * z,
        b[3] * x + b[4] * y + b[5] * z,
        b[6] * x + b[7] * y + b[8] * z,
    )


@njit(cache=True, inline="always")
def to_wrist_frame(state: KernelState, x: float, y: float, z: float) -> tuple[float, float, float]:
    """0_W R^T v: a model-base-frame vector in {W} (state.wrist_frame.T @ v)."""
    return (
        state.xw0 * x + state.xw1 * y + state.xw2 * z,
        state.yw0 * x + state.yw1 * y + state.yw2 * z,
        state.ez0 * x + state.ez1 * y + state.ez2 * z,
    )


@njit(cache=True, inline="always")
def from_wrist_frame(
    state: KernelState, x: float, y: float, z: float
) -> tuple[float, float, float]:
    """0_W R v: a {W} vector in the model base frame (state.wrist_frame @ v)."""
    return (
        state.xw0 * x + state.yw0 * y + state.ez0 * z,
        state.xw1 * x + state.yw1 * y + state.ez1 * z,
        state.xw2 * x + state.yw2 * y + state.ez2 * z,
    )


# --------------------------------------------------------------- the SC factor (17)
@njit(cache=True, inline="always")
def sc_factors(s4: float, c4: float, n: int, threshold: float) -> tuple[float, float]:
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


# ------------------------------------------------------------- bounded inverses (linalg)
@njit(cache=True, inline="always")
def filtered_reciprocal(x: float, threshold: float) -> tuple[float, bool]:
    """srsik.method.linalg.filtered_reciprocal: (1/x or its bounded C1 replacement, acted)."""
    if abs(x) >= threshold:
        return 1.0 / x, False
    t2 = threshold * threshold
    return x * (2.0 * t2 - x * x) / (t2 * t2), True


@njit(cache=True)
def filtered_pinv(
    matrix: np.ndarray, threshold: float, rhs: np.ndarray
) -> tuple[np.ndarray, float, bool, np.ndarray]:
    """srsik.method.linalg.filtered_pinv applied to ``rhs``: (pinv @ rhs, sigma_min, active,
    the right singular vectors as rows)."""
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
    return x, sigma[rank - 1], active, vt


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


# ------------------------------------------------ the wrist velocities (eqs. 5, 6)
@njit(cache=True, inline="always")
def _wrist_point_velocity(
    lever: tuple[float, float, float],
    v0: float,
    v1: float,
    v2: float,
    w0: float,
    w1: float,
    w2: float,
) -> tuple[float, float, float]:
    """The velocity v - omega x lever of the wrist centre (rigid body), model base frame."""
    return (
        v0 - (w1 * lever[2] - w2 * lever[1]),
        v1 - (w2 * lever[0] - w0 * lever[2]),
        v2 - (w0 * lever[1] - w1 * lever[0]),
    )


@njit(cache=True, inline="always")
def wrist_velocities(
    state: KernelState,
    lever: tuple[float, float, float],
    v0: float,
    v1: float,
    v2: float,
    w0: float,
    w1: float,
    w2: float,
) -> tuple[float, float, float, float, float, float]:
    """srsik.method.decomposition.wrist_velocities for the twist (v, omega), model base frame,
    given at ``lever`` from the wrist centre: (p_x, p_y, p_z, W omega) in {W}."""
    pv0, pv1, pv2 = _wrist_point_velocity(lever, v0, v1, v2, w0, w1, w2)
    px, py, pz = to_wrist_frame(state, pv0, pv1, pv2)
    ox, oy, oz = to_wrist_frame(state, w0, w1, w2)
    return px, py, pz, ox, oy, oz


# -------------------------------------------- the positioning subchain (12, 14, 15, 19)
@njit(cache=True, inline="always")
def planar_jacobian(
    state: KernelState, p: np.ndarray
) -> tuple[float, float, float, float, float, float, float, float]:
    """srsik.method.decomposition.planar_jacobian: W J-bar_v (eq. 12), (2, 4) row-major."""
    r_s, s2, c2, s3, c3 = state.r_s, state.s2, state.c2, state.s3, state.c3
    sa, ca = state.sin_alpha, state.cos_alpha
    return (
        r_s * s2 * s3, r_s * c3, 0.0, p[D_EW] * state.cos_beta,
        r_s * (ca * s2 * c3 + sa * c2), -r_s * ca * s3, r_s * sa, 0.0,
    )  # fmt: skip


@njit(cache=True, inline="always")
def singular_kernel_numerator(
    state: KernelState, p: np.ndarray
) -> tuple[float, float, float, float]:
    """srsik.method.decomposition.singular_kernel_numerator: the corrected bracket of eq. (14)."""
    r_s, s2, c2, s3, c3 = state.r_s, state.s2, state.c2, state.s3, state.c3
    sa, ca = state.sin_alpha, state.cos_alpha
    k = r_s * r_s * state.cos_beta
    return (
        k * s3 * (s2 + sa * ca * c2 * c3),
        k * (2.0 * sa * sa * c2 * c2 * c3 + s2 * s2 * c3 + sa * ca * s2 * c2 * (1.0 + c3 * c3)),
        k * c2 * s3 * sa * (c2 * c3 * ca - s2 * sa),
        -r_s * state.self_motion_gram / p[D_EW],
    )


@njit(cache=True, inline="always")
def inverse_self_motion_gram(state: KernelState, p: np.ndarray) -> tuple[float, bool]:
    """srsik.method.decomposition.inverse_self_motion_gram: (bounded 1/D, whether it acted)."""
    threshold = (p[SHOULDER_THRESHOLD] * state.r_s) ** 2
    return filtered_reciprocal(state.self_motion_gram, threshold)


@njit(cache=True, inline="always")
def nonsingular_component(
    state: KernelState, p: np.ndarray, px: float, py: float
) -> tuple[float, float, float, float, bool, bool]:
    """srsik.method.decomposition.nonsingular_component (eq. 12, corrected) of [px, py]:
    (q_xy (4 floats), planar filter acted, shoulder filter acted).

    Where sigma_min(W J-bar_v) is clearly above the planar threshold the exact pinv is the
    closed form A^T (A A^T)^-1; else the reference's SVD-based filter.
    """
    a00, a01, a02, a03, a10, a11, a12, a13 = planar_jacobian(state, p)
    planar_threshold = p[PLANAR_THRESHOLD] * (p[D_SE] + p[D_EW])
    g00 = a00 * a00 + a01 * a01 + a02 * a02 + a03 * a03
    g01 = a00 * a10 + a01 * a11 + a02 * a12 + a03 * a13
    g11 = a10 * a10 + a11 * a11 + a12 * a12 + a13 * a13
    determinant = g00 * g11 - g01 * g01
    planar_active = False
    # sigma_min(A) > threshold (with a margin) iff A A^T - t^2 I is positive definite.
    shift = planar_threshold**2 * (1.0 + _FILTER_MARGIN)
    if g00 > shift and (g00 - shift) * (g11 - shift) - g01 * g01 > 0.0:
        y0 = (g11 * px - g01 * py) / determinant
        y1 = (g00 * py - g01 * px) / determinant
        q00, q01 = a00 * y0 + a10 * y1, a01 * y0 + a11 * y1
        q02, q03 = a02 * y0 + a12 * y1, a03 * y0 + a13 * y1
    else:
        planar = np.array([[a00, a01, a02, a03], [a10, a11, a12, a13]])
        q0, _, planar_active, _ = filtered_pinv(planar, planar_threshold, np.array([px, py]))
        q00, q01, q02, q03 = q0[0], q0[1], q0[2], q0[3]
    e0, e1, e2, e3 = singular_kernel_numerator(state, p)
    inverse_gram, shoulder_active = inverse_self_motion_gram(state, p)
    leak = p[D_EW] * q03 * inverse_gram / state.r_s
    return (
        q00 + e0 * leak,
        q01 + e1 * leak,
        q02 + e2 * leak,
        q03 + e3 * leak,
        planar_active,
        shoulder_active,
    )


@njit(cache=True, inline="always")
def singular_component(
    state: KernelState, p: np.ndarray, radial_rate_over_s4: float
) -> tuple[float, float, float, float]:
    """srsik.method.decomposition.singular_component: b p_z n_z = bracket * rate / (d3 D)."""
    e0, e1, e2, e3 = singular_kernel_numerator(state, p)
    inverse_gram, _ = inverse_self_motion_gram(state, p)
    along = radial_rate_over_s4 * inverse_gram / p[D_SE]
    return e0 * along, e1 * along, e2 * along, e3 * along


@njit(cache=True, inline="always")
def positioning_solution(
    state: KernelState,
    p: np.ndarray,
    px: float,
    py: float,
    radial_rate_over_s4: float,
    scale: float,
    self_motion_coefficient: float,
) -> tuple[float, float, float, float, bool, bool]:
    """srsik.method.decomposition.positioning_solution (eqs. 19, 23): (q_p-dot (4 floats),
    planar filter acted, shoulder filter acted)."""
    t0, t1, t2, t3, planar_active, shoulder_active = nonsingular_component(state, p, px, py)
    r0, r1, r2, r3 = singular_component(state, p, radial_rate_over_s4)
    b_sm = self_motion_coefficient
    return (
        scale * t0 + r0 + b_sm * state.n0,
        scale * t1 + r1 + b_sm * state.n1,
        scale * t2 + r2 + b_sm * state.n2,
        scale * t3 + r3 + b_sm * 0.0,
        planar_active,
        shoulder_active,
    )


# ---------------------------------------------------------- orientation (21, 22)
@njit(cache=True, inline="always")
def relative_wrist_angular_velocity(
    state: KernelState,
    ox: float,
    oy: float,
    oz: float,
    qp: tuple[float, float, float, float],
    scale: float,
) -> tuple[float, float, float]:
    """srsik.method.decomposition.relative_wrist_angular_velocity: scale W omega_7 - W omega_4,
    the forearm's angular velocity W omega_4 from the positioning rates ``qp``."""
    s2, c2, s3, c3 = state.s2, state.c2, state.s3, state.c3
    sa, ca = state.sin_alpha, state.cos_alpha
    return (
        scale * ox - ((-s2 * c3 * ca - sa * c2) * qp[0] + ca * s3 * qp[1] - sa * qp[2]),
        scale * oy - (s2 * s3 * qp[0] + c3 * qp[1] + qp[3]),
        scale * oz - ((-s2 * c3 * sa + ca * c2) * qp[0] + sa * s3 * qp[1] + ca * qp[2]),
    )


@njit(cache=True, inline="always")
def wrist_jacobian_with_self_motion(
    state: KernelState,
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """srsik.method.decomposition.wrist_jacobian_with_self_motion, normalised: J-bar_omega of
    eq. (21) with its self-motion column divided by |n_sm|, (3, 4) row-major."""
    s5, c5, s6, c6 = state.s5, state.c5, state.s6, state.c6
    sb, cb = state.sin_beta, state.cos_beta
    return (
        sb, -cb * s5, sb * c6 + cb * c5 * s6, 0.0,
        0.0, c5, s5 * s6, 0.0,
        cb, sb * s5, cb * c6 - sb * c5 * s6, state.r_s * state.s2 / state.self_motion_norm,
    )  # fmt: skip


@njit(cache=True)
def wrist_kernel(vt: np.ndarray, sigma_min: float) -> np.ndarray:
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


@njit(cache=True, inline="always")
def swivel_round_off(sigma_min: float, threshold: float) -> float:
    """srsik.method.decomposition.swivel_round_off; a NaN sigma_min (not computed: the closed
    form solved the wrist, above the threshold) counts as above the threshold."""
    if sigma_min <= _WRIST_KERNEL_ROUND_OFF:
        return _SWIVEL_ROUND_OFF
    return max(_SWIVEL_ROUND_OFF, 1e-14 / (sigma_min if sigma_min < threshold else threshold))


@njit(cache=True, inline="always")
def null_vector_flipped(k0: float, k3: float, s2: float, round_off: float) -> bool:
    """srsik.method.decomposition.null_vector_flipped for a null vector (k0, ., ., k3)."""
    if abs(k3) <= round_off:
        return k0 < 0.0
    swivel = k3 * s2
    return swivel < 0.0 or (swivel == 0.0 and k3 < 0.0)


@njit(cache=True, inline="always")
def wrist_and_self_motion_rates(
    state: KernelState, p: np.ndarray, rel0: float, rel1: float, rel2: float
) -> tuple[float, float, float, float, float, float, float, float, float, bool]:
    """srsik.method.decomposition.wrist_and_self_motion_rates (eq. 22): (q5, q6, q7, q_sm rates,
    the signed unit null vector (4 floats), sigma_min, filter acted).

    Where sigma_min is clearly above the wrist threshold: the exact pinv M^T (M M^T)^-1 (by
    the adjugate) and the kernel as the 4D cross product of the rows; sigma_min is then NaN
    (not computed). Else the reference's SVD-based filter and :func:`wrist_kernel`.
    """
    m00, m01, m02, m03, m10, m11, m12, m13, m20, m21, m22, m23 = wrist_jacobian_with_self_motion(
        state
    )
    h00 = m00 * m00 + m01 * m01 + m02 * m02 + m03 * m03
    h01 = m00 * m10 + m01 * m11 + m02 * m12 + m03 * m13
    h02 = m00 * m20 + m01 * m21 + m02 * m22 + m03 * m23
    h11 = m10 * m10 + m11 * m11 + m12 * m12 + m13 * m13
    h12 = m10 * m20 + m11 * m21 + m12 * m22 + m13 * m23
    h22 = m20 * m20 + m21 * m21 + m22 * m22 + m23 * m23
    threshold = p[WRIST_THRESHOLD]
    active = False
    if _positive_definite_above(
        h00, h01, h02, h11, h12, h22, threshold**2 * (1.0 + _FILTER_MARGIN)
    ):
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
        sigma_min = math.nan
    else:
        wrist = np.array([[m00, m01, m02, m03], [m10, m11, m12, m13], [m20, m21, m22, m23]])
        x, sigma_min, active, vt = filtered_pinv(wrist, threshold, np.array([rel0, rel1, rel2]))
        kernel = wrist_kernel(vt, sigma_min)
        x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
        k0, k1, k2, k3 = kernel[0], kernel[1], kernel[2], kernel[3]
    if null_vector_flipped(k0, k3, state.s2, swivel_round_off(sigma_min, threshold)):
        k0, k1, k2, k3 = -k0, -k1, -k2, -k3
    return x0, x1, x2, x3, k0, k1, k2, k3, sigma_min, active


# ------------------------------------------------------- the complete solution (23)
@njit(cache=True, inline="always")
def complete_solution(
    state: KernelState,
    p: np.ndarray,
    lever: tuple[float, float, float],
    twist: tuple[float, float, float, float, float, float],
    scale: float,
    scale_over_s4: float,
    self_motion_rate: float,
    path_factor: bool,
    radial_velocity_over_s4: float,
) -> tuple[
    tuple[float, float, float, float, float, float, float],
    tuple[float, float, float, float, float, float, float],
    float,
    bool,
    bool,
    bool,
]:
    """srsik.method.decomposition.complete_solution (eqs. 21-23) for the model-frame twist
    given at ``lever`` from the wrist centre (``path_factor``: the radial rate over S4 is
    ``radial_velocity_over_s4``): (model joint rates (7), unit null vector (7), wrist
    sigma_min (NaN: not computed), planar, shoulder and wrist filters acted)."""
    v0, v1, v2, w0, w1, w2 = twist
    px, py, pz, ox, oy, oz = wrist_velocities(state, lever, v0, v1, v2, w0, w1, w2)
    radial = radial_velocity_over_s4 if path_factor else scale_over_s4 * pz
    qp0, qp1, qp2, qp3, planar_active, shoulder_active = positioning_solution(
        state, p, px, py, radial, scale, 0.0
    )
    rel0, rel1, rel2 = relative_wrist_angular_velocity(
        state, ox, oy, oz, (qp0, qp1, qp2, qp3), scale
    )
    x0, x1, x2, x3, k0, k1, k2, k3, sigma_min, wrist_active = wrist_and_self_motion_rates(
        state, p, rel0, rel1, rel2
    )
    if self_motion_rate != 0.0:
        x0 += self_motion_rate * k0
        x1 += self_motion_rate * k1
        x2 += self_motion_rate * k2
        x3 += self_motion_rate * k3
    # Eq. (23): q_sm multiplies the unit self-motion n_sm / |n_sm| of joints 1-4.
    sm, sk = x3 / state.self_motion_norm, k3 / state.self_motion_norm
    n0, n1, n2 = state.n0, state.n1, state.n2
    rates = (qp0 + sm * n0, qp1 + sm * n1, qp2 + sm * n2, qp3, x0, x1, x2)
    null = (sk * n0, sk * n1, sk * n2, 0.0, k0, k1, k2)
    return rates, null, sigma_min, planar_active, shoulder_active, wrist_active


# ------------------------------------------------------------------ joint limits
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


# ------------------------------------------------------------ the solvers' plumbing
@njit(cache=True, inline="always")
def _finite(x: np.ndarray) -> bool:
    """Whether every entry is finite and within srsik._validation.MAX_MAGNITUDE."""
    for i in range(x.shape[0]):
        if not abs(x[i]) <= MAX_MAGNITUDE:
            return False
    return True


@njit(cache=True, inline="always")
def _inputs_status(q: np.ndarray, command: np.ndarray, a: float, b: float) -> int:
    """NON_FINITE_INPUT where q, the command or one of the scalars a, b is not a finite
    number of at most MAX_MAGNITUDE (the reference's input checks then raise), else OK."""
    if not (_finite(q) and _finite(command) and abs(a) <= MAX_MAGNITUDE):
        return NON_FINITE_INPUT
    return OK if abs(b) <= MAX_MAGNITUDE else NON_FINITE_INPUT


@njit(cache=True, inline="always")
def followed_twist(
    state: KernelState,
    lever: tuple[float, float, float],
    twist: tuple[float, float, float, float, float, float],
    ratio: float,
) -> tuple[float, float, float, float, float, float]:
    """SingularityConsistentSolver._followed_twist: the model-frame twist whose wrist radial
    speed is S4 * ``ratio`` (the path-factor rule)."""
    v0, v1, v2, w0, w1, w2 = twist
    pv0, pv1, pv2 = _wrist_point_velocity(lever, v0, v1, v2, w0, w1, w2)
    correction = state.s4 * ratio - (pv0 * state.ez0 + pv1 * state.ez1 + pv2 * state.ez2)
    return (
        v0 + correction * state.ez0,
        v1 + correction * state.ez1,
        v2 + correction * state.ez2,
        w0,
        w1,
        w2,
    )


@njit(cache=True, inline="always")
def _write_followed_command(
    p: np.ndarray, out: np.ndarray, twist: tuple[float, float, float, float, float, float]
) -> None:
    """COMMAND: the followed model-frame twist in the world frame (the angular part rotated
    only with a base pose: else it is the command's own)."""
    v0, v1, v2, w0, w1, w2 = twist
    out[COMMAND], out[COMMAND + 1], out[COMMAND + 2] = vector_from_model(p, v0, v1, v2)
    if p[HAS_BASE] != 0.0:
        out[COMMAND + 3], out[COMMAND + 4], out[COMMAND + 5] = vector_from_model(p, w0, w1, w2)


@njit(cache=True, inline="always")
def _sc_scale(state: KernelState, p: np.ndarray) -> tuple[float, float]:
    """_PaperSolver._scale: (b, b / S4) = elbow_sign (b_z, b_z / S4)."""
    b_z, b_z_over_s4 = sc_factors(state.s4, state.c4, int(p[REGION_ORDER]), p[REGION_THRESHOLD])
    return p[ELBOW_SIGN] * b_z, p[ELBOW_SIGN] * b_z_over_s4


@njit(cache=True, inline="always")
def limited_rates(
    q: np.ndarray,
    p: np.ndarray,
    out: np.ndarray,
    rates: tuple[float, float, float, float, float, float, float],
    null: tuple[float, float, float, float, float, float, float],
) -> int:
    """_PaperSolver._limited: the model rates and null vector (7 each, zeros beyond a 4-joint
    q) in the robot convention (SRSArm.rates_from_model) into QDOT, q padded to 7 joints into
    Q_COPY, and srsik.method.limits.apply_limits on them. Returns OK or OUTSIDE_LIMITS."""
    mapped = p[HAS_JOINT_MAP] != 0.0
    width = q.shape[0]
    for i in range(7):
        out[QDOT + i] = p[JOINT_SIGNS + i] * rates[i] if mapped else rates[i]
        out[Q_COPY + i] = q[i] if i < width else 0.0
    out[VELOCITY_SCALE] = 1.0
    out[AVOIDANCE_RATE] = 0.0
    out[LIMITING_JOINTS] = -1.0
    out[LIMITING_JOINTS + 1] = -1.0
    if p[LIMITS_ON] == 0.0 or (p[HAS_POSITION_LIMITS] == 0.0 and p[HAS_VELOCITY_LIMITS] == 0.0):
        return OK
    for i in range(7):
        out[LIMIT_NULL + i] = p[JOINT_SIGNS + i] * null[i] if mapped else null[i]
    return _apply_limits(out[Q_COPY : Q_COPY + 7], p, out)


@njit(cache=True, inline="always")
def _write_measures(out: np.ndarray, state: KernelState) -> None:
    """SingularityMeasures.from_state into S4..C5 (S6, C5 NaN for a 4-joint state)."""
    out[S4], out[R_S], out[S2], out[C3] = state.s4, state.r_s, state.s2, state.c3
    out[SHOULDER_INDEX] = state.self_motion_norm / state.r_s
    out[S6], out[C5] = state.s6, state.c5


@njit(cache=True)
def _write_wrist_matrix(out: np.ndarray, state: KernelState) -> None:
    """The normalised J-bar_omega (3, 4) row-major into WRIST_MATRIX (for its sigma_min)."""
    matrix = wrist_jacobian_with_self_motion(state)
    for i in range(12):
        out[WRIST_MATRIX + i] = matrix[i]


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
    """One SingularityConsistentSolver.solve (eqs. 5-23 and the limits) into ``out``.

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
    status = _inputs_status(q, twist, self_motion_rate, radial_velocity_over_s4)
    if status != OK:
        return status
    status, state = arm_state(q, p)
    if status != OK:
        return status
    lever = flange_lever(state, q, p)
    v0, v1, v2 = vector_to_model(p, twist[0], twist[1], twist[2])
    w0, w1, w2 = vector_to_model(p, twist[3], twist[4], twist[5])
    model_twist = (v0, v1, v2, w0, w1, w2)
    for i in range(6):
        out[COMMAND + i] = twist[i]
    path_factor = p[RULE] == RULE_PATH_FACTOR
    if path_factor:
        scale, scale_over_s4 = 1.0, 0.0
        model_twist = followed_twist(state, lever, model_twist, radial_velocity_over_s4)
        _write_followed_command(p, out, model_twist)
    else:
        scale, scale_over_s4 = _sc_scale(state, p)
    rates, null, sigma_min, planar, shoulder, wrist = complete_solution(
        state,
        p,
        lever,
        model_twist,
        scale,
        scale_over_s4,
        self_motion_rate,
        path_factor,
        radial_velocity_over_s4,
    )
    if math.isnan(sigma_min) and p[DIAGNOSTICS] != 0.0:
        _write_wrist_matrix(out, state)  # sigma_min computed on demand from the matrix
    status = limited_rates(q, p, out, rates, null)
    if status != OK:
        return status
    out[SCALE] = scale * out[VELOCITY_SCALE]
    _write_measures(out, state)
    out[WRIST_SIGMA_MIN] = sigma_min
    out[PLANAR_ACTIVE] = 1.0 if planar else 0.0
    out[SHOULDER_ACTIVE] = 1.0 if shoulder else 0.0
    out[WRIST_ACTIVE] = 1.0 if wrist else 0.0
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
    status = _inputs_status(q, wrist_velocity, self_motion_coefficient, radial_velocity_over_s4)
    if status != OK:
        return status
    status, state = arm_state(q, p)
    if status != OK:
        return status
    v0, v1, v2 = vector_to_model(p, wrist_velocity[0], wrist_velocity[1], wrist_velocity[2])
    px, py, pz = to_wrist_frame(state, v0, v1, v2)
    for i in range(3):
        out[COMMAND + i] = wrist_velocity[i]
    out[COMMAND + 3], out[COMMAND + 4], out[COMMAND + 5] = 0.0, 0.0, 0.0
    if p[RULE] == RULE_PATH_FACTOR:
        scale, radial_rate_over_s4 = 1.0, radial_velocity_over_s4
        # The command followed: its radial part is S4 times the path's ratio.
        f0, f1, f2 = from_wrist_frame(state, px, py, state.s4 * radial_velocity_over_s4)
        out[COMMAND], out[COMMAND + 1], out[COMMAND + 2] = vector_from_model(p, f0, f1, f2)
    else:
        scale, scale_over_s4 = _sc_scale(state, p)
        radial_rate_over_s4 = scale_over_s4 * pz
    qp0, qp1, qp2, qp3, planar, shoulder = positioning_solution(
        state, p, px, py, radial_rate_over_s4, scale, self_motion_coefficient
    )
    norm = state.self_motion_norm
    rates = (qp0, qp1, qp2, qp3, 0.0, 0.0, 0.0)
    null = (state.n0 / norm, state.n1 / norm, state.n2 / norm, 0.0, 0.0, 0.0, 0.0)
    # Joints beyond 4 neither move nor bind (task and null components are zero there).
    status = limited_rates(q, p, out, rates, null)
    if status != OK:
        return status
    out[SCALE] = scale * out[VELOCITY_SCALE]
    _write_measures(out, state)
    out[WRIST_SIGMA_MIN] = math.nan
    out[PLANAR_ACTIVE] = 1.0 if planar else 0.0
    out[SHOULDER_ACTIVE] = 1.0 if shoulder else 0.0
    out[WRIST_ACTIVE] = 0.0
    return OK


# ------------------------------------------------------------------ the baselines
@njit(cache=True)
def baseline_rates(
    matrix: np.ndarray, command: np.ndarray, kind: int, damping: float, threshold: float
) -> tuple[np.ndarray, float]:
    """PseudoinverseSolver.solve / DampedLeastSquaresSolver.solve: (V diag(gains) U^T command,
    lambda^2): gains 1/sigma above 1e-15 sigma_max (PSEUDOINVERSE), else sigma / (sigma^2 +
    lambda^2) with lambda^2 = damping^2 (DAMPED_FIXED) or damping^2 (1 - (sigma_min /
    threshold)^2) below the threshold (DAMPED_ADAPTIVE)."""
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
    for r in range(count):
        weight = 0.0
        for i in range(command.shape[0]):
            weight += u[i, r] * command[i]
        weight *= gains[r]
        for j in range(columns):
            rates[j] += vt[r, j] * weight
    return rates, lam2


@njit(cache=True)
def clipped_rates(q: np.ndarray, p: np.ndarray, rates: np.ndarray) -> tuple[int, int]:
    """The baselines' rate bounds (srsik.method.limits.rate_bounds) applied joint by joint to
    ``rates`` in place: (OK or OUTSIDE_LIMITS, mask of the clipped joints, bit i = joint i)."""
    padded, lower, upper = np.zeros(7), np.empty(7), np.empty(7)
    for i in range(q.shape[0]):
        padded[i] = q[i]
    if _outside(padded, p):
        return OUTSIDE_LIMITS, 0
    _rate_bounds(padded, p, lower, upper)
    clipped = 0
    for j in range(rates.shape[0]):
        limited = min(max(rates[j], lower[j]), upper[j])
        if limited != rates[j]:
            clipped |= 1 << j
            rates[j] = limited
    return OK, clipped


@njit(cache=True)
def inexact(matrix: np.ndarray, rates: np.ndarray, command: np.ndarray) -> bool:
    """The baselines' exactness test: |matrix rates - command| > EXACTNESS_TOLERANCE |command|."""
    residual, norm = 0.0, 0.0
    for i in range(command.shape[0]):
        achieved = 0.0
        for j in range(rates.shape[0]):
            achieved += matrix[i, j] * rates[j]
        residual += (achieved - command[i]) ** 2
        norm += command[i] * command[i]
    return math.sqrt(residual) > _EXACTNESS_TOLERANCE * math.sqrt(norm)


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
        OK, WRONG_SHAPE, NON_FINITE_INPUT or OUTSIDE_LIMITS.
    """
    width, size = q.shape[0], command.shape[0]
    full = size == 6
    if (full and width != 7) or (not full and (size != 3 or (width != 4 and width != 7))):
        return WRONG_SHAPE
    if _inputs_status(q, command, 0.0, 0.0) != OK:
        return NON_FINITE_INPUT
    jacobian, wrist_jacobian = np.empty((6, 7)), np.empty((3, 4))
    measures = flange_jacobians(q, p, jacobian, wrist_jacobian)
    matrix = jacobian if full else wrist_jacobian
    rates, lam2 = baseline_rates(matrix, command, kind, damping, threshold)
    clipped = 0
    if p[LIMITS_ON] != 0.0 and (p[HAS_POSITION_LIMITS] != 0.0 or p[HAS_VELOCITY_LIMITS] != 0.0):
        status, clipped = clipped_rates(q, p, rates)
        if status != OK:
            return status
    columns = rates.shape[0]
    for i in range(7):
        out[BASELINE_QDOT + i] = rates[i] if i < columns else 0.0
        out[BASELINE_MEASURES + i] = measures[i]
    out[DAMPED] = 1.0 if lam2 > 0.0 else 0.0
    out[INEXACT] = 1.0 if inexact(matrix, rates, command) else 0.0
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
