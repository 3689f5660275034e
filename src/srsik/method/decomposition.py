"""The paper's joint-velocity decomposition (sections III and IV), one function per equation.

The paper: "A Novel Singularity-Consistent Inverse Kinematics Decomposition for S-R-S Type
Manipulators". These functions are the ones the numpy solvers run
(:mod:`srsik.solvers.singularity_consistent`: :func:`complete_solution` and
:func:`positioning_solution`); the compiled kernels (``srsik._kernels.kernels``) mirror them stage
by stage under the same names, and ``tests/kernels/test_compiled.py`` compares each pair.

All functions read an :class:`~srsik.model.state.ArmState`. Vectors with a leading ``W`` in the
paper are expressed in the wrist frame {W} of eq. (6) (z axis along the shoulder-wrist line e_z);
joint-space vectors hold q1..q4 rates (positioning) or q5..q7 rates (wrist). Units: metres,
radians, seconds. ``docs/derivation.md`` derives every formula and names the test that checks it.

Only one pole is left in the exact formulas: n_z ~ 1/S4 (eq. 14). The solvers never form n_z;
they use :func:`singular_component` (S4 n_z, finite everywhere, times a radial rate already
divided by S4: b_z/S4 from :mod:`srsik.method.scaling`, or a path's own factor, eqs. 24-25), so
the pole cancels analytically."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidInputError, UnsupportedConfigurationError
from srsik.method.linalg import filtered_pinv, filtered_reciprocal
from srsik.model.rotations import cross
from srsik.model.state import ArmState

#: Below this relative self-motion norm |n_sm| / r_s the self-motion direction is undefined
#: (north pole S2 = S4 = 0, or internal shoulder singularity S2 = C3 = 0): refused.
SELF_MOTION_DEGENERACY_TOLERANCE = 1e-9


# --------------------------------------------------------------------------- geometry (6-8)
def wrist_frame(state: ArmState) -> np.ndarray:
    """0_W R = Rz(q1) Ry(q2) Rz(q3) Ry(alpha) of eq. (6), (3, 3), columns in the base frame."""
    return state.wrist_frame


def elbow_angles(state: ArmState) -> tuple[float, float]:
    """(alpha, beta) in radians: shoulder and wrist angles of the S-E-W triangle (eqs. 6, 11).

    alpha = atan2(d5 S4, d3 + d5 C4), beta = atan2(d3 S4, d3 C4 + d5), alpha + beta = q4
    (mod 2 pi). Equal to the paper's sgn(S4) acos(.) forms, but defined at S4 = 0 too.
    """
    return state.alpha, state.beta


def singular_direction(state: ArmState) -> np.ndarray:
    """e_z of eq. (7): unit shoulder-to-wrist direction, base frame, (3,)."""
    return state.singular_direction


def self_motion_vector(state: ArmState) -> np.ndarray:
    """n_sm of eq. (8), (4,), metres: spans Ker J_v (rotation of the arm about e_z)."""
    return state.self_motion


def self_motion_gram(state: ArmState) -> float:
    """D = n_sm . n_sm = c^2 + d5^2 S4^2 (C3^2 + S2^2 S3^2), m^2 (eq. 15, corrected).

    The paper calls this det(W J_v W J_v^T); that determinant is d3^2 d5^2 S4^2 D.
    """
    return state.self_motion_gram


def self_motion_angular_rate(state: ArmState) -> float:
    """lambda = r_s S2 (eq. 21, column 4): the arm turns about e_z at lambda * q_sm rad/s.

    lambda is in metres because q_sm, which multiplies n_sm (metres), is in rad/(s m).
    """
    return state.r_s * state.sin[1]


def check_self_motion_defined(state: ArmState) -> None:
    """Refuse the sets where n_sm = 0 and the decomposition is undefined
    (``docs/derivation.md`` section 9).

    Raises:
        UnsupportedConfigurationError: |n_sm| / r_s <= 1e-9 (north pole S2 = S4 = 0, or
            internal shoulder singularity S2 = C3 = 0).
    """
    if state.self_motion_norm <= SELF_MOTION_DEGENERACY_TOLERANCE * state.r_s:
        s2, c3, s4 = state.sin[1], state.cos[2], state.sin[3]
        kind = "north_pole" if abs(s4) <= abs(c3) else "internal"
        where = (
            "the arm is stretched along the first joint axis (S2 = S4 = 0)"
            if kind == "north_pole"
            else "internal shoulder singularity (S2 = C3 = 0)"
        )
        raise UnsupportedConfigurationError(
            kind,
            state.q,
            f"{where}: S2 = {s2:.3g}, C3 = {c3:.3g}, S4 = {s4:.3g}; the self-motion vector n_sm "
            "vanishes and the decomposition is undefined. Move the arm off this set (e.g. "
            "rotate joint 2 or bend the elbow) before using the singularity-consistent solver.",
        )


# ---------------------------------------------------------------- Jacobians in {W} (9-10)
def wrist_frame_jacobian(state: ArmState) -> np.ndarray:
    """W J_v = 0_W R^T J_v of eqs. (9)-(10), (3, 4), metres per radian.

    Eq. (10) is missing from the paper's text; derived in ``docs/derivation.md`` section 4.
    The third row (motion along e_z) only involves q4: it is d r_s / d q4 = -d5 S_beta.
    """
    s2, s3 = state.sin[1], state.sin[2]
    c2, c3 = state.cos[1], state.cos[2]
    r_s, d5 = state.r_s, state.arm.d_ew
    sa, ca, sb, cb = state.sin_alpha, state.cos_alpha, state.sin_beta, state.cos_beta
    return np.array(
        [
            [r_s * s2 * s3, r_s * c3, 0.0, d5 * cb],
            [r_s * (ca * s2 * c3 + sa * c2), -r_s * ca * s3, r_s * sa, 0.0],
            [0.0, 0.0, 0.0, -d5 * sb],
        ]
    )


def planar_jacobian(state: ArmState) -> np.ndarray:
    """W J-bar_v: the first two rows of W J_v (tangential wrist motion), (2, 4) (eq. 12)."""
    s2, s3 = state.sin[1], state.sin[2]
    c2, c3 = state.cos[1], state.cos[2]
    r_s, sa, ca = state.r_s, state.sin_alpha, state.cos_alpha
    return np.array(
        [
            [r_s * s2 * s3, r_s * c3, 0.0, state.arm.d_ew * state.cos_beta],
            [r_s * (ca * s2 * c3 + sa * c2), -r_s * ca * s3, r_s * sa, 0.0],
        ]
    )


def forearm_angular_jacobian(state: ArmState) -> np.ndarray:
    """Angular velocity of the forearm frame {4} per q1..q4 rate, in {W}, (3, 4).

    Columns are the joint axes z0, y1, z2 (through the shoulder) and y3 (the elbow axis, which is
    also the y axis of {W}). Needed for the relative wrist velocity W omega_7 - W omega_4 that
    eq. (21) inverts (its footnote and eq. 5).
    """
    s2, s3 = state.sin[1], state.sin[2]
    c2, c3 = state.cos[1], state.cos[2]
    sa, ca = state.sin_alpha, state.cos_alpha
    return np.array(
        [
            [-s2 * c3 * ca - sa * c2, ca * s3, -sa, 0.0],
            [s2 * s3, c3, 0.0, 1.0],
            [-s2 * c3 * sa + ca * c2, sa * s3, ca, 0.0],
        ]
    )


# ------------------------------------------------------------------- n_z (eqs. 13-15)
def singular_kernel_numerator(state: ArmState) -> np.ndarray:
    """The bracketed vector of eq. (14), corrected, (4,), m^2.

    Components 1-3 are as printed; the fourth is -r_s D / d5 (``docs/derivation.md``
    section 5: the printed -d3 S4 D / d5 is not in the kernel of the first row). Finite
    everywhere; at S4 = 0 it is a null vector of W J_v.
    """
    s2, s3 = state.sin[1], state.sin[2]
    c2, c3 = state.cos[1], state.cos[2]
    r_s, d5 = state.r_s, state.arm.d_ew
    sa, ca, cb = state.sin_alpha, state.cos_alpha, state.cos_beta
    k = r_s * r_s * cb
    return np.array(
        [
            k * s3 * (s2 + sa * ca * c2 * c3),
            k * (2.0 * sa * sa * c2 * c2 * c3 + s2 * s2 * c3 + sa * ca * s2 * c2 * (1.0 + c3 * c3)),
            k * c2 * s3 * sa * (c2 * c3 * ca - s2 * sa),
            -r_s * state.self_motion_gram / d5,
        ]
    )


def scaled_singular_kernel_vector(state: ArmState) -> np.ndarray:
    """S4 * n_z = bracket / (d3 D), (4,), 1/m: n_z of eq. (14) with its 1/S4 pole removed.

    Raises:
        UnsupportedConfigurationError: D = 0 (north pole or internal shoulder singularity).
    """
    check_self_motion_defined(state)
    return singular_kernel_numerator(state) / (state.arm.d_se * state.self_motion_gram)


def singular_kernel_vector(state: ArmState) -> np.ndarray:
    """n_z of eqs. (13)-(14): the unit-radial-speed vector in Ker W J-bar_v orthogonal to n_sm.

    Equal to the third column of pinv(W J_v). It has a genuine pole at S4 = 0, so this
    function refuses S4 = 0 exactly (UnsupportedConfigurationError); the solvers use
    :func:`scaled_singular_kernel_vector` instead.
    """
    s4 = state.sin[3]
    if s4 == 0.0:
        raise UnsupportedConfigurationError(
            "elbow_pole",
            state.q,
            "n_z has a 1/S4 pole at S4 = 0; use scaled_singular_kernel_vector (S4 n_z)",
        )
    return scaled_singular_kernel_vector(state) / s4


# ------------------------------------------------------------ regularisation thresholds
@dataclass(frozen=True)
class Regularization:
    """Thresholds below which a bounded inverse replaces an exact one (``srsik.method.linalg``).

    Away from the sets of ``docs/derivation.md`` section 9 none of them acts and the solution
    is exact. All are dimensionless, in [1e-12, 1] (smaller ones underflow in the filtered
    inverse, whose denominator is the threshold to the fourth power).

    Attributes:
        shoulder: on |n_sm| / r_s (north pole, internal shoulder singularity).
        planar: on the smallest singular value of W J-bar_v divided by the outer reach d3 + d5
            (acts near the folded arm and where W J-bar_v itself loses rank).
        wrist: on the smallest singular value of the normalised J-bar_omega (eq. 21).
    """

    shoulder: float = 0.01
    planar: float = 0.01
    wrist: float = 0.01

    def __post_init__(self) -> None:
        for name in ("shoulder", "planar", "wrist"):
            value = check_real(
                getattr(self, name), name, minimum=1e-12, allow_minimum=True, maximum=1.0
            )
            object.__setattr__(self, name, value)


DEFAULT_REGULARIZATION = Regularization()


# ------------------------------------------------------ positioning subchain (12, 15, 19)
def inverse_self_motion_gram(
    state: ArmState, regularization: Regularization = DEFAULT_REGULARIZATION
) -> tuple[float, bool]:
    """1/D of eqs. (14)-(15), 1/m^2, bounded where D < (shoulder r_s)^2 (``docs/derivation.md``
    section 9); and whether that filter acted."""
    return filtered_reciprocal(state.self_motion_gram, (regularization.shoulder * state.r_s) ** 2)


def nonsingular_component_as_printed(state: ArmState, tangential_velocity: ArrayLike) -> np.ndarray:
    """Eq. (12) as printed: pinv(W J-bar_v) [p_x, p_y], (4,) rad/s.

    Not used by the solvers: its q4 component changes r_s, so it leaks radial motion
    (``docs/derivation.md`` section 6); :func:`nonsingular_component` is the corrected form.
    """
    velocity = as_vector(tangential_velocity, "tangential_velocity", (2,))
    return np.linalg.pinv(planar_jacobian(state)) @ velocity


class NonsingularComponent(NamedTuple):
    """Result of :func:`nonsingular_component`.

    Attributes:
        qdot: q_xy, q1..q4 rates, (4,), rad/s.
        planar_sigma_min: smallest singular value of W J-bar_v, metres.
        planar_active: whether the bounded inverse of W J-bar_v acted.
        shoulder_active: whether the bounded 1/D acted.
    """

    qdot: np.ndarray
    planar_sigma_min: float
    planar_active: bool
    shoulder_active: bool


def nonsingular_component(
    state: ArmState,
    tangential_velocity: ArrayLike,
    regularization: Regularization = DEFAULT_REGULARIZATION,
) -> NonsingularComponent:
    """Eq. (12), corrected: q_xy = pinv(W J_v) [p_x, p_y, 0]^T, finite at S4 = 0.

    Moves the wrist centre tangentially to the sphere of radius r_s only (``docs/derivation.md``
    section 6). Written as q0 - n_z (W J_vz q0) with q0 = pinv(W J-bar_v) [p_x, p_y]: since
    W J_vz = -d5 d3 S4 / r_s in its q4 entry, the correction is bracket * d5 q0_4 / (r_s D)
    (bracket: :func:`singular_kernel_numerator`) and has no pole.

    Args:
        tangential_velocity: [p_x, p_y] in {W}, m/s.

    Raises:
        UnsupportedConfigurationError: D = 0 (north pole or internal shoulder singularity).
    """
    velocity = as_vector(tangential_velocity, "tangential_velocity", (2,))
    check_self_motion_defined(state)
    arm, r_s = state.arm, state.r_s
    planar = filtered_pinv(planar_jacobian(state), regularization.planar * arm.outer_reach)
    q0 = planar.pinv @ velocity
    inverse_gram, shoulder_active = inverse_self_motion_gram(state, regularization)
    qdot = q0 + singular_kernel_numerator(state) * (arm.d_ew * q0[3] * inverse_gram / r_s)
    return NonsingularComponent(qdot, planar.sigma_min, planar.active, shoulder_active)


def singular_component(
    state: ArmState,
    radial_rate_over_s4: float,
    regularization: Regularization = DEFAULT_REGULARIZATION,
) -> np.ndarray:
    """The radial term b p_z n_z of eqs. (19) and (23), (4,) rad/s, written without its pole.

    ``radial_rate_over_s4`` is the radial wrist speed times its scale divided by S4 (b_z p_z /
    S4 in eq. 19, b p_z / S4 in eq. 23, the path's own ratio in eqs. 24-25), supplied already
    divided so that the 1/S4 of n_z cancels analytically: the term is radial_rate_over_s4 *
    (S4 n_z) = bracket * radial_rate_over_s4 / (d3 D).

    Raises:
        UnsupportedConfigurationError: D = 0 (north pole or internal shoulder singularity).
    """
    check_self_motion_defined(state)
    inverse_gram, _ = inverse_self_motion_gram(state, regularization)
    return singular_kernel_numerator(state) * (radial_rate_over_s4 * inverse_gram / state.arm.d_se)


class PositioningRates(NamedTuple):
    """Result of :func:`positioning_solution`.

    Attributes:
        qdot: q1..q4 rates, (4,), rad/s.
        planar_sigma_min: smallest singular value of W J-bar_v, metres.
        regularized: names of the filters that acted ("planar", "shoulder").
    """

    qdot: np.ndarray
    planar_sigma_min: float
    regularized: tuple[str, ...]


def positioning_solution(
    state: ArmState,
    wrist_velocity_w: ArrayLike,
    *,
    radial_rate_over_s4: float,
    scale: float = 1.0,
    self_motion_coefficient: float = 0.0,
    regularization: Regularization = DEFAULT_REGULARIZATION,
) -> PositioningRates:
    """Eqs. (19) and (23) for joints 1-4: q_p-dot = scale q_xy + b p_z n_z + b_sm n_sm.

    q_xy is :func:`nonsingular_component` of the tangential wrist velocity and b p_z n_z is
    :func:`singular_component` of ``radial_rate_over_s4``. Eq. (19) scales the radial part
    only: scale = 1, radial_rate_over_s4 = (b_z / S4) p_z. Eq. (23) (the SC rule) scales the
    whole motion: scale = b, radial_rate_over_s4 = (b / S4) p_z. The path-factor rule: scale =
    1 and the path's ratio (eqs. 24-25). b_sm (``self_motion_coefficient``, 1/m) multiplies
    n_sm, a pure self-motion.

    Args:
        wrist_velocity_w: wrist-centre velocity in {W}, (3,), m/s; its radial component p_z
            enters only through ``radial_rate_over_s4``.

    Raises:
        UnsupportedConfigurationError: D = 0 (north pole or internal shoulder singularity).
    """
    velocity = as_vector(wrist_velocity_w, "wrist_velocity_w", (3,))
    tangential = nonsingular_component(state, velocity[:2], regularization)
    qdot = scale * tangential.qdot + singular_component(state, radial_rate_over_s4, regularization)
    qdot = qdot + self_motion_coefficient * state.self_motion
    regularized = tuple(
        name
        for name, acted in (
            ("planar", tangential.planar_active),
            ("shoulder", tangential.shoulder_active),
        )
        if acted
    )
    return PositioningRates(qdot, tangential.planar_sigma_min, regularized)


# ----------------------------------------------------------- wrist velocities (5, 6)
def wrist_velocities(state: ArmState, twist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The wrist-centre velocity W p-dot and the flange angular velocity W omega_7, both in {W}.

    The rigid body wrist-flange (eq. 5): p-dot = v - omega x (p_f - p_w), then rotated into
    the wrist frame of eq. (6).

    Args:
        twist: flange [v; omega] in the model base frame, (6,), m/s and rad/s.

    Returns:
        ([p_x, p_y, p_z], W omega_7), (3,) each.
    """
    assert state.flange_position is not None  # a 7-joint state: checked by the callers
    velocity, angular_velocity = twist[:3], twist[3:]
    frame = state.wrist_frame
    wrist_velocity = velocity - cross(angular_velocity, state.flange_position - state.wrist_center)
    return frame.T @ wrist_velocity, frame.T @ angular_velocity


# --------------------------------------------------------------- orientation (21-22)
def relative_wrist_angular_velocity(
    state: ArmState, angular_velocity_w: np.ndarray, positioning_rates: np.ndarray, scale: float
) -> np.ndarray:
    """The right side of eq. (21): scale W omega_7 - W omega_4, (3,) rad/s, in {W}.

    W omega_4 is the forearm's angular velocity under the positioning rates q_p-dot (4,)
    (:func:`forearm_angular_jacobian`); the wrist joints and the self-motion supply the rest.
    """
    return scale * angular_velocity_w - forearm_angular_jacobian(state) @ positioning_rates


def wrist_jacobian_with_self_motion(state: ArmState, *, normalized: bool = False) -> np.ndarray:
    """J-bar_omega of eq. (21), (3, 4): wrist axes in {W} plus the self-motion column.

    Columns 1-3 are R^y(beta) J_omega (joints 5-7); column 4 is [0, 0, r_s S2] per unit
    q_sm along n_sm (``docs/derivation.md`` section 8). With ``normalized=True`` column 4 is
    divided by |n_sm|, i.e. the fourth unknown is the joint-space speed of the self-motion in
    rad/s; the pseudoinverse then minimises the true joint-rate norm and does not depend on the
    unit of length (the library's choice).
    """
    if state.q.shape[0] != 7:
        raise InvalidInputError("state", "J-bar_omega needs a 7-joint configuration")
    s5, s6 = state.sin[4], state.sin[5]
    c5, c6 = state.cos[4], state.cos[5]
    sb, cb = state.sin_beta, state.cos_beta
    self_motion_column = state.r_s * state.sin[1]
    if normalized:
        check_self_motion_defined(state)
        self_motion_column /= state.self_motion_norm
    return np.array(
        [
            [sb, -cb * s5, sb * c6 + cb * c5 * s6, 0.0],
            [0.0, c5, s5 * s6, 0.0],
            [cb, sb * s5, cb * c6 - sb * c5 * s6, self_motion_column],
        ]
    )


#: Below this |q_sm component| the unit null vector of J-bar_omega has no swivel to orient it
#: (S6 = 0: it turns the wrist axes 5 and 7 against each other).
SWIVEL_ROUND_OFF = 1e-12


#: At or below this smallest singular value of the (column-normalised) J-bar_omega its kernel is
#: two-dimensional (S6 = 0 with S2 = 0, C5 = 0 or S4 = 0) and the SVD's last row is arbitrary.
WRIST_KERNEL_ROUND_OFF = 1e-12


def swivel_round_off(sigma_min: float, threshold: float) -> float:
    """The |q_sm component| of the unit null vector below which its sign is round-off.

    Round-off turns the null vector of J-bar_omega (entries ~1) by ~eps / sigma_min, so near
    the sets where its kernel becomes a plane a small swivel component is noise. The floor is
    1e-14 / min(sigma_min, threshold), at least SWIVEL_ROUND_OFF: above the wrist filter's
    threshold it does not depend on sigma_min, which the compiled step does not compute there.
    Where the kernel is a plane (sigma_min <= WRIST_KERNEL_ROUND_OFF) :func:`wrist_kernel`
    picks a vector that does not depend on round-off, and the floor is SWIVEL_ROUND_OFF.
    """
    if sigma_min <= WRIST_KERNEL_ROUND_OFF:
        return SWIVEL_ROUND_OFF
    return max(SWIVEL_ROUND_OFF, 1e-14 / min(sigma_min, threshold))


def wrist_kernel(right_singular_vectors: np.ndarray, sigma_min: float) -> np.ndarray:
    """Unit null vector of J-bar_omega (4,) from its SVD, before the sign rule.

    Where the kernel is one-dimensional it is the last right-singular vector. Where it is two-
    dimensional (sigma_min at round-off) the SVD picks an arbitrary vector of the plane; this
    takes the one that swivels most, the unit projection of e_3 (q_sm) onto the plane, or of
    e_0 (joint 5) if the plane has no swivel, so that the self-motion does not depend on the
    LAPACK build or the backend.
    """
    if sigma_min > WRIST_KERNEL_ROUND_OFF:
        return right_singular_vectors[-1]
    plane = right_singular_vectors[-2:]
    for axis in (3, 0):
        projection = plane[:, axis] @ plane
        norm = float(np.sqrt(projection @ projection))
        if norm > 1e-6:
            return projection / norm
    return right_singular_vectors[-1]


def null_vector_flipped(kernel: np.ndarray, s2: float, round_off: float = SWIVEL_ROUND_OFF) -> bool:
    """Whether the unit null vector ``kernel`` of J-bar_omega (4,) must change sign.

    The sign is fixed so that the elbow swivels positively about e_z (lambda = r_s S2 per unit
    q_sm); without a swivel (|kernel[3]| <= round_off, see :func:`swivel_round_off`; at S6 = 0)
    the kernel turns the aligned axes
    5 and 7 against each other, (1, 0, -+1, 0)/sqrt(2), and joint 5's component is made positive
    (not the largest one: |kernel[0]| = |kernel[2]| there, a tie rounding would break), so that
    the result depends neither on the SVD's arbitrary sign nor on the backend.
    """
    if abs(kernel[3]) <= round_off:
        return bool(kernel[0] < 0.0)
    swivel = kernel[3] * s2
    return bool(swivel < 0.0 or (swivel == 0.0 and kernel[3] < 0.0))


class WristRates(NamedTuple):
    """Result of :func:`wrist_and_self_motion_rates`.

    Attributes:
        rates: [q5-dot, q6-dot, q7-dot, q_sm], (4,): wrist rates in rad/s and the joint-space
            speed of the self-motion along n_sm / |n_sm|, rad/s.
        null_vector: the unit null vector of the normalised J-bar_omega with its sign fixed
            (:func:`null_vector_flipped`), (4,).
        sigma_min: smallest singular value of the normalised J-bar_omega.
        active: whether the bounded inverse acted.
    """

    rates: np.ndarray
    null_vector: np.ndarray
    sigma_min: float
    active: bool


def wrist_and_self_motion_rates(
    state: ArmState,
    relative_angular_velocity: np.ndarray,
    regularization: Regularization = DEFAULT_REGULARIZATION,
) -> WristRates:
    """Eq. (22): [q5..q7, q_sm] = pinv(J-bar_omega) (scale W omega_7 - W omega_4).

    J-bar_omega is normalised (:func:`wrist_jacobian_with_self_motion`), its inverse bounded
    below ``regularization.wrist`` (``docs/derivation.md`` section 9); its unit null vector,
    from the same SVD (:func:`wrist_kernel`), gets the sign of :func:`null_vector_flipped`.
    """
    wrist = filtered_pinv(
        wrist_jacobian_with_self_motion(state, normalized=True), regularization.wrist
    )
    rates = wrist.pinv @ relative_angular_velocity
    kernel = wrist_kernel(wrist.right_singular_vectors, wrist.sigma_min)
    round_off = swivel_round_off(wrist.sigma_min, regularization.wrist)
    if null_vector_flipped(kernel, state.sin[1], round_off):
        kernel = -kernel
    return WristRates(rates, kernel, wrist.sigma_min, wrist.active)


# ------------------------------------------------------------ the complete solution (23)
class CompleteRates(NamedTuple):
    """Joint rates of eq. (23) with the diagnostics of the bounded inverses.

    Attributes:
        qdot: q1..q7 rates, (7,), rad/s.
        planar_sigma_min: smallest singular value of W J-bar_v, metres.
        wrist_sigma_min: smallest singular value of the normalised J-bar_omega.
        regularized: names of the filters that acted ("planar", "shoulder", "wrist").
        null_vector: unit joint-space self-motion of the whole arm (model joints), (7,).
    """

    qdot: np.ndarray
    planar_sigma_min: float
    wrist_sigma_min: float
    regularized: tuple[str, ...]
    null_vector: np.ndarray


def complete_solution(
    state: ArmState,
    twist: ArrayLike,
    *,
    scale: float,
    scale_over_s4: float,
    self_motion_rate: float = 0.0,
    regularization: Regularization = DEFAULT_REGULARIZATION,
    radial_velocity_over_s4: float | None = None,
) -> CompleteRates:
    """Eqs. (21)-(23): joint rates for the flange twist ``scale * twist``.

    The positioning subchain follows eq. (23): q_p-dot = b (q_xy + n_z p_z) + q_sm n_sm, with b =
    ``scale`` and b/S4 = ``scale_over_s4`` (finite at S4 = 0). The wrist rates and q_sm solve
    eq. (22) for the relative angular velocity b W omega_7 - W omega_4(b (q_xy + n_z p_z)).
    With ``radial_velocity_over_s4`` (the path-factor rule, eqs. 24-25) the radial wrist speed
    divided by S4 is the path's, instead of scale_over_s4 times the twist's radial component.

    Args:
        twist: flange [v; omega] in the model base frame, (6,), m/s and rad/s.
        self_motion_rate: joint-space speed (rad/s) along the unit null vector of the whole
            arm (elbow swivel, positive about e_z); it moves no part of the flange.

    Raises:
        InvalidInputError: a 4-joint state, or a bad twist.
        UnsupportedConfigurationError: D = 0 (north pole, internal shoulder singularity).
    """
    if state.flange_position is None:
        raise InvalidInputError("state", "complete_solution needs a 7-joint configuration")
    twist = as_vector(twist, "twist", (6,))
    wrist_velocity_w, angular_velocity_w = wrist_velocities(state, twist)
    radial = (
        scale_over_s4 * wrist_velocity_w[2]
        if radial_velocity_over_s4 is None
        else radial_velocity_over_s4
    )
    positioning = positioning_solution(
        state,
        wrist_velocity_w,
        radial_rate_over_s4=radial,
        scale=scale,
        regularization=regularization,
    )
    relative = relative_wrist_angular_velocity(state, angular_velocity_w, positioning.qdot, scale)
    wrist = wrist_and_self_motion_rates(state, relative, regularization)
    rates, kernel = wrist.rates, wrist.null_vector
    if self_motion_rate != 0.0:
        rates = rates + self_motion_rate * kernel
    # Eq. (23): q_sm multiplies the unit self-motion n_sm / |n_sm| of joints 1-4.
    qdot = np.empty(7)
    qdot[:4] = positioning.qdot + rates[3] / state.self_motion_norm * state.self_motion
    qdot[4:] = rates[:3]
    null = np.empty(7)
    null[:4] = kernel[3] / state.self_motion_norm * state.self_motion
    null[4:] = kernel[:3]
    regularized = positioning.regularized + (("wrist",) if wrist.active else ())
    return CompleteRates(qdot, positioning.planar_sigma_min, wrist.sigma_min, regularized, null)
