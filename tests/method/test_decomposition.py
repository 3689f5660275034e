"""The paper's decomposition (section III-IV), each formula against independent evidence.

The functions checked are the ones the numpy solvers run (``srsik.method.decomposition``).
Independent evidence means: the arm's own Jacobians (checked against finite differences and
Pinocchio elsewhere), numpy's SVD pseudoinverse, and finite differences of rotations. Where the
paper's printed form is wrong (``docs/derivation.md`` sections 4-9), a test shows it failing
next to the corrected one passing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import angular_velocity_fd, random_configurations
from srsik.method import decomposition as dec
from srsik.model.rotations import rot_y, rot_z
from srsik.model.state import arm_state

CONFIGS = random_configurations(40, seed=10)


def near_s4(q: np.ndarray, s4: float) -> np.ndarray:
    q = q.copy()
    q[3] = math.asin(s4)
    return q


# --------------------------------------------------------------------- frame {W} (6, 7, 11)
@pytest.mark.parametrize("q", CONFIGS)
def test_wrist_frame_and_singular_direction(arm, q):
    state = arm_state(arm, q)
    frame = dec.wrist_frame(state)
    assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-14)
    assert np.isclose(np.linalg.det(frame), 1.0)
    to_wrist = arm.wrist_center(q) - arm.shoulder
    assert np.allclose(dec.singular_direction(state), to_wrist / np.linalg.norm(to_wrist))
    alpha, beta = dec.elbow_angles(state)
    # eq. (6): Rz(q1) Ry(q2) Rz(q3) Ry(alpha), built here from the angle itself.
    assert np.allclose(frame, rot_z(q[0]) @ rot_y(q[1]) @ rot_z(q[2]) @ rot_y(alpha))
    # {4} = {W} Ry(beta): the forearm frame of the arm's own chain.
    forearm = rot_z(q[0]) @ rot_y(q[1]) @ rot_z(q[2]) @ rot_y(q[3])
    assert np.allclose(state.forearm_rotation, forearm)


@pytest.mark.parametrize("q", CONFIGS)
def test_alpha_beta_triangle(arm, q):
    state = arm_state(arm, q)
    alpha, beta = dec.elbow_angles(state)
    d3, d5, s4, c4 = arm.d_se, arm.d_ew, math.sin(q[3]), math.cos(q[3])
    r_s = arm.shoulder_wrist_distance(q[3])
    assert np.isclose(math.remainder(alpha + beta - q[3], 2 * math.pi), 0.0, atol=1e-12)
    assert np.isclose(d3 * math.sin(alpha), d5 * math.sin(beta))
    # The paper's forms, eqs. (6) and (11): sgn(S4) acos(...).
    assert np.isclose(alpha, np.sign(s4) * math.acos((d3 + d5 * c4) / r_s))
    assert np.isclose(beta, np.sign(s4) * math.acos((d3 * c4 + d5) / r_s))


# ------------------------------------------------------------------------- n_sm (8), D (15)
@pytest.mark.parametrize("q", CONFIGS)
def test_self_motion_is_in_kernel_of_position_jacobian(arm, q):
    state = arm_state(arm, q)
    n_sm = dec.self_motion_vector(state)
    assert np.allclose(arm.position_jacobian(q) @ n_sm, 0.0, atol=1e-14)
    assert n_sm[3] == 0.0
    assert np.isclose(dec.self_motion_gram(state), n_sm @ n_sm)


@pytest.mark.parametrize("q", CONFIGS)
def test_eq15_determinant_is_not_D(arm, q):
    """Eq. (15): det(W J_v W J_v^T) = d3^2 d5^2 S4^2 D, not D (derivation section 3)."""
    state = arm_state(arm, q)
    jw = dec.wrist_frame_jacobian(state)
    det = np.linalg.det(jw @ jw.T)
    d = dec.self_motion_gram(state)
    assert np.isclose(det, (arm.d_se * arm.d_ew * math.sin(q[3])) ** 2 * d, rtol=1e-9)
    assert not np.isclose(det, d, rtol=1e-3)


# ---------------------------------------------------------------------------- W J_v (9-10)
@pytest.mark.parametrize("q", CONFIGS)
def test_wrist_frame_jacobian_equals_rotated_jacobian(arm, q):
    """Eq. (10), missing from the paper's text: W J_v = 0_W R^T J_v (derivation section 4)."""
    state = arm_state(arm, q)
    expected = dec.wrist_frame(state).T @ arm.position_jacobian(q)
    assert np.allclose(dec.wrist_frame_jacobian(state), expected, atol=1e-14)
    # The third row is d r_s / d q4 (central difference of r_s).
    h = 1e-6
    dr = (arm.shoulder_wrist_distance(q[3] + h) - arm.shoulder_wrist_distance(q[3] - h)) / (2 * h)
    assert np.isclose(dec.wrist_frame_jacobian(state)[2, 3], dr, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS)
def test_forearm_angular_jacobian(arm, q):
    state = arm_state(arm, q)
    expected = dec.wrist_frame(state).T @ arm.jacobian(q)[3:, :4]
    assert np.allclose(dec.forearm_angular_jacobian(state), expected, atol=1e-14)


# ------------------------------------------------------------------------- n_z (13-15)
@pytest.mark.parametrize("q", CONFIGS)
def test_n_z_properties(arm, q):
    """n_z in Ker W J-bar_v, orthogonal to n_sm, unit speed along e_z, = pinv column 3."""
    state = arm_state(arm, q)
    n_z = dec.singular_kernel_vector(state)
    jw = dec.wrist_frame_jacobian(state)
    assert np.allclose(jw @ n_z, [0.0, 0.0, 1.0], atol=1e-9 * np.linalg.norm(n_z))
    assert abs(n_z @ dec.self_motion_vector(state)) <= 1e-12 * np.linalg.norm(n_z)
    assert np.allclose(n_z, np.linalg.pinv(jw)[:, 2], rtol=1e-8, atol=1e-10)
    # The wrist moves along e_z in the base frame at unit speed.
    assert np.allclose(arm.position_jacobian(q) @ n_z, dec.singular_direction(state), atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS[:10])
def test_eq14_fourth_component_as_printed_fails(arm, q):
    """The printed n_z4 = -d3 S4 D / d5 breaks the first kernel row (derivation section 5)."""
    state = arm_state(arm, q)
    bracket = dec.singular_kernel_numerator(state)
    printed = bracket.copy()
    printed[3] = -arm.d_se * math.sin(q[3]) * dec.self_motion_gram(state) / arm.d_ew
    jbar = dec.planar_jacobian(state)
    assert np.allclose(jbar @ bracket, 0.0, atol=1e-12)
    relative = abs(jbar[0] @ printed) / (np.linalg.norm(jbar[0]) * np.linalg.norm(printed))
    assert relative > 1e-2


@pytest.mark.parametrize("s4", [0.0, 1e-12, -1e-9, 1e-5])
def test_scaled_n_z_is_finite_at_the_elbow_singularity(arm, s4):
    q = near_s4(CONFIGS[0], s4)
    state = arm_state(arm, q)
    scaled = dec.scaled_singular_kernel_vector(state)
    assert np.all(np.isfinite(scaled)) and np.linalg.norm(scaled) > 0.1
    if s4 == 0.0:
        # At S4 = 0 the radial row vanishes too: S4 n_z is a null vector of the whole W J_v.
        assert np.allclose(dec.wrist_frame_jacobian(state) @ scaled, 0.0, atol=1e-12)
    else:
        assert np.allclose(scaled, s4 * dec.singular_kernel_vector(state), rtol=1e-9)
        # W J_v (S4 n_z) = [0, 0, S4]: unit radial speed per unit of n_z.
        assert np.allclose(dec.wrist_frame_jacobian(state) @ scaled, [0, 0, s4], atol=1e-12)


def test_n_z_refuses_the_pole(paper_arm):
    state = arm_state(paper_arm, near_s4(CONFIGS[0], 0.0))
    with pytest.raises(srsik.exceptions.UnsupportedConfigurationError, match="pole"):
        dec.singular_kernel_vector(state)


# --------------------------------------------------------- non-singular component (12)
@pytest.mark.parametrize("q", CONFIGS)
def test_nonsingular_component_moves_wrist_on_sphere_only(arm, q):
    """Leak-free eq. (12) = pinv(W J_v) [px, py, 0]: wrist velocity tangential and exact."""
    state = arm_state(arm, q)
    p_xy = np.array([0.3, -0.2])
    qdot = dec.nonsingular_component(state, p_xy).qdot
    wrist_velocity_w = dec.wrist_frame(state).T @ arm.position_jacobian(q) @ qdot
    assert np.allclose(wrist_velocity_w, [0.3, -0.2, 0.0], atol=1e-9)
    jw = dec.wrist_frame_jacobian(state)
    assert np.allclose(qdot, np.linalg.pinv(jw) @ [0.3, -0.2, 0.0], atol=1e-8)


def test_eq12_as_printed_leaks_radially(paper_arm):
    """Eq. (12) as printed: pinv(W J-bar_v) [px, py] changes r_s (derivation section 6)."""
    leaks = []
    for q in CONFIGS:
        state = arm_state(paper_arm, q)
        qdot = dec.nonsingular_component_as_printed(state, np.array([0.3, -0.2]))
        radial = dec.singular_direction(state) @ paper_arm.position_jacobian(q) @ qdot
        leaks.append(abs(radial))
    assert max(leaks) > 0.05  # of the order of |p_xy| = 0.36 m/s


@pytest.mark.parametrize("q", CONFIGS[:10])
def test_nonsingular_component_is_continuous_through_s4_zero(arm, q):
    """The leak-free component has no pole: its value at S4 = 0 is the limit S4 -> 0."""
    p_xy = np.array([0.3, -0.2])
    at_zero = dec.nonsingular_component(arm_state(arm, near_s4(q, 0.0)), p_xy).qdot
    near = dec.nonsingular_component(arm_state(arm, near_s4(q, 1e-7)), p_xy).qdot
    assert np.all(np.isfinite(at_zero))
    assert np.allclose(at_zero, near, atol=1e-5)


# ---------------------------------------------------------------------- eq. (19)
@pytest.mark.parametrize("q", CONFIGS[:20])
def test_positioning_solution_eq19(arm, q):
    """Eq. (19): tangential part exact, radial part scaled by b_z, n_sm term pure self-motion."""
    state = arm_state(arm, q)
    velocity_w = np.array([0.1, -0.3, 0.25])
    b_over_s4 = srsik.method.scaling.sc_factor_over_s4(q[3], 2)
    b_z = srsik.method.scaling.sc_factor(q[3], 2)
    rates = dec.positioning_solution(
        state, velocity_w, radial_rate_over_s4=b_over_s4 * 0.25, self_motion_coefficient=0.7
    )
    achieved_w = dec.wrist_frame(state).T @ arm.position_jacobian(q) @ rates.qdot
    assert np.allclose(achieved_w, [0.1, -0.3, b_z * 0.25], atol=1e-9)
    assert rates.regularized == ()
    # The b_sm term is 0.7 n_sm exactly: pure self-motion on top of eq. (19) without it.
    without = dec.positioning_solution(state, velocity_w, radial_rate_over_s4=b_over_s4 * 0.25)
    assert np.allclose(rates.qdot - without.qdot, 0.7 * dec.self_motion_vector(state), atol=1e-12)


@pytest.mark.parametrize("q", CONFIGS[:20])
def test_positioning_solution_eq23_scales_the_whole_wrist_velocity(arm, q):
    """Eq. (23) restricted to joints 1-4: scale b on q_xy and b/S4 on the radial term give
    W J_v q_p-dot = b p_W; the radial term is singular_component, = (b p_z / S4) S4 n_z."""
    state = arm_state(arm, q)
    velocity_w = np.array([-0.2, 0.15, 0.3])
    b, b_over_s4 = 0.6, 0.6 / math.sin(q[3])
    rates = dec.positioning_solution(
        state, velocity_w, radial_rate_over_s4=b_over_s4 * velocity_w[2], scale=b
    )
    achieved_w = dec.wrist_frame(state).T @ arm.position_jacobian(q) @ rates.qdot
    assert np.allclose(achieved_w, b * velocity_w, atol=1e-9)
    radial = dec.singular_component(state, b_over_s4 * velocity_w[2])
    scaled_n_z = dec.scaled_singular_kernel_vector(state)
    assert np.allclose(radial, b_over_s4 * velocity_w[2] * scaled_n_z, rtol=1e-12, atol=1e-14)


def test_the_shoulder_filter_bounds_the_inverse_gram_and_says_so(paper_arm):
    """Near the internal shoulder singularity (S2 = C3 = 0) 1/D is bounded by 1.089 / t and
    the components report it; far from it 1/D is exact."""
    near = arm_state(paper_arm, np.array([0.3, 1e-4, math.pi / 2 + 1e-4, 0.8, 0.1, 0.5, 0.0]))
    threshold = (dec.DEFAULT_REGULARIZATION.shoulder * near.r_s) ** 2
    inverse, active = dec.inverse_self_motion_gram(near)
    assert active and 0.0 < inverse <= 1.09 / threshold < 1.0 / near.self_motion_gram
    assert dec.nonsingular_component(near, [0.3, -0.2]).shoulder_active
    far = arm_state(paper_arm, CONFIGS[0])
    inverse, active = dec.inverse_self_motion_gram(far)
    assert not active and inverse == 1.0 / dec.self_motion_gram(far)


# ---------------------------------------------------- self-motion rate and J-bar_omega (21)
@pytest.mark.parametrize("q", CONFIGS)
def test_self_motion_rotates_arm_about_singular_direction(arm, q):
    """Eq. (21), column 4: n_sm rotates the upper arm about e_z at lambda = r_s S2."""
    state = arm_state(arm, q)
    n_sm = np.concatenate([dec.self_motion_vector(state), np.zeros(3)])

    def upper_arm(x):
        return rot_z(x[0]) @ rot_y(x[1]) @ rot_z(x[2]) @ rot_y(x[3])

    omega = angular_velocity_fd(upper_arm, q, n_sm)
    expected = dec.self_motion_angular_rate(state) * dec.singular_direction(state)
    assert np.allclose(omega, expected, atol=1e-8)


@pytest.mark.parametrize("q", CONFIGS)
def test_wrist_jacobian_with_self_motion_columns(arm, q):
    """Eq. (21): every column is the angular velocity it produces, from the arm's Jacobian."""
    state = arm_state(arm, q)
    jbar = dec.wrist_jacobian_with_self_motion(state)
    frame = dec.wrist_frame(state)
    angular = frame.T @ arm.jacobian(q)[3:]  # angular Jacobian in {W}
    assert np.allclose(jbar[:, :3], angular[:, 4:], atol=1e-14)
    n_sm = dec.self_motion_vector(state)
    assert np.allclose(jbar[:, 3], angular[:, :4] @ n_sm, atol=1e-14)
    normalized = dec.wrist_jacobian_with_self_motion(state, normalized=True)
    unit = n_sm / np.linalg.norm(n_sm)
    assert np.allclose(normalized[:, 3], angular[:, :4] @ unit, atol=1e-14)


def _rank_loss_configuration(**fixed: float) -> np.ndarray:
    q = np.array([0.4, 0.9, -0.6, 1.1, 0.7, 0.0, 0.3])
    names = {"q2": 1, "q4": 3, "q5": 4, "q6": 5}
    for name, value in fixed.items():
        q[names[name]] = value
    return q


@pytest.mark.parametrize(
    "fixed, rank_lost",
    [
        ({}, False),  # S6 = 0 alone: the self-motion column restores full rank (the paper)
        ({"q2": 1e-1}, False),
        ({"q5": math.pi / 2}, True),  # S6 = 0, C5 = 0 (derivation section 9)
        ({"q4": 0.0}, True),  # S6 = 0, S4 = 0 (derivation section 9)
        ({"q2": 0.0}, True),  # S6 = 0, S2 = 0 (the paper's statement)
    ],
)
def test_wrist_jacobian_rank_loss_sets(paper_arm, fixed, rank_lost):
    """J-bar_omega at S6 = 0 loses rank with S2 = 0, C5 = 0 or S4 = 0 (derivation section 9)."""
    q = _rank_loss_configuration(**fixed)
    if fixed.get("q2") == 0.0:
        q[3] = 1.1  # keep off the north pole
    state = arm_state(paper_arm, q)
    sigma = np.linalg.svd(dec.wrist_jacobian_with_self_motion(state), compute_uv=False)
    if rank_lost:
        assert sigma[-1] < 1e-12
    else:
        assert sigma[-1] > 1e-2


@pytest.mark.parametrize(
    "fixed, full_rank",
    [
        ({}, True),  # S6 = 0 alone: the arm keeps full rank (7 joints, 6 DOF)
        ({"q2": 0.0}, False),  # S6 = S2 = 0: rank 5, a genuine arm singularity
        ({"q5": math.pi / 2}, False),  # S6 = C5 = 0
        ({"q4": 0.0}, False),  # S6 = S4 = 0 (and S4 = 0 alone is the elbow singularity)
    ],
)
def test_full_jacobian_rank_on_the_wrist_rank_loss_sets(paper_arm, fixed, full_rank):
    """All three J-bar_omega rank-loss sets are arm singularities (derivation section 9)."""
    q = _rank_loss_configuration(**fixed)
    sigma = np.linalg.svd(paper_arm.jacobian(q), compute_uv=False)
    if full_rank:
        assert sigma[5] > 1e-2
    else:
        assert sigma[4] > 1e-3 and sigma[5] < 1e-12


# ----------------------------------------------------------------- unsupported sets
@pytest.mark.parametrize(
    "q, kind",
    [
        (np.zeros(7), "north_pole"),
        (np.array([0.3, 0.0, math.pi / 2, 0.8, 0.1, 0.5, 0.0]), "internal"),
    ],
)
def test_self_motion_degeneracy_is_refused(paper_arm, q, kind):
    state = arm_state(paper_arm, q)
    with pytest.raises(srsik.exceptions.UnsupportedConfigurationError) as info:
        dec.scaled_singular_kernel_vector(state)
    assert info.value.kind == kind


def test_folded_arm_with_equal_links_is_refused():
    arm = srsik.SRSArm(d_se=0.4, d_ew=0.4)
    with pytest.raises(srsik.exceptions.UnsupportedConfigurationError, match="wrist_at_shoulder"):
        arm_state(arm, [0.1, 0.2, 0.3, math.pi, 0, 0, 0])


# ------------------------------------------------------------------- the folded arm
def test_triangle_is_accurate_near_the_folded_arm():
    """With d3 = d5 (KUKA iiwa 7) r_s = 2 d5 |cos(q4/2)|; the direct d3 + d5 C4 cancels."""
    arm = srsik.SRSArm(d_se=0.4, d_ew=0.4)
    for offset in (1e-3, 1e-6, 1e-8):
        q4 = math.pi - offset
        state = arm_state(arm, [0.1, 0.7, 0.3, q4, 0.2, 0.4, 0.0])
        exact = 2 * 0.4 * math.sin(offset / 2)
        assert state.r_s == pytest.approx(exact, rel=1e-12)
        assert arm.shoulder_wrist_distance(q4) == pytest.approx(exact, rel=1e-12)
        assert np.allclose(dec.wrist_frame(state).T @ dec.wrist_frame(state), np.eye(3))


def test_two_dimensional_wrist_kernel_is_chosen_independently_of_the_svd_basis():
    """S6 = 0 with S2 = 0: J-bar_omega has a 2-D kernel; the SVD's basis of it is arbitrary, the
    chosen null vector must not be (any rotated basis gives the same, swivel-maximal vector)."""
    arm = srsik.SRSArm.paper()
    state = arm_state(arm, np.array([0.0, 0.0, 0.0, 1.0, 0.3, 0.0, 0.0]))
    matrix = dec.wrist_jacobian_with_self_motion(state, normalized=True)
    _, sigma, vt = np.linalg.svd(matrix)
    assert sigma[-1] < 1e-14  # the kernel is a plane
    chosen = dec.wrist_kernel(vt, float(sigma[-1]))
    assert np.linalg.norm(matrix @ chosen) < 1e-14 and abs(np.linalg.norm(chosen) - 1) < 1e-14
    for angle in np.linspace(0.1, 3.0, 5):
        rotated = vt.copy()
        c, s = math.cos(angle), math.sin(angle)
        rotated[-2], rotated[-1] = c * vt[-2] + s * vt[-1], -s * vt[-2] + c * vt[-1]
        assert np.allclose(dec.wrist_kernel(rotated, float(sigma[-1])), chosen, atol=1e-14)
    # Swivel-maximal: no unit vector of the plane has a larger q_sm component.
    plane = vt[-2:]
    assert abs(chosen[3]) == pytest.approx(np.linalg.norm(plane[:, 3]), abs=1e-14)


def test_the_null_vector_sign_rule_does_not_depend_on_round_off():
    """docs/derivation.md section 16, items 1 and 3: without a (significant) swivel component
    joint 5's component is made positive; |k5| = |k7| at S6 = 0 is no tie-break."""
    half = 1.0 / math.sqrt(2.0)
    for kernel in ([half, 0.0, -half, 0.0], [-half, 0.0, half, 0.0]):
        flipped = dec.null_vector_flipped(np.array(kernel), s2=0.4)
        assert (kernel[0] < 0.0) == flipped
    # A swivel component below the round-off floor does not decide the sign either.
    floor = dec.swivel_round_off(sigma_min=1e-7, threshold=0.01)
    assert floor == pytest.approx(1e-7)
    tiny = np.array([half, 0.0, -half, -0.5 * floor])
    assert not dec.null_vector_flipped(tiny, s2=0.4, round_off=floor)
    assert dec.null_vector_flipped(tiny, s2=0.4)  # with the plain 1e-12 floor the swivel rules
    # Where the kernel is a plane the exact choice applies: the plain floor.
    assert dec.swivel_round_off(sigma_min=1e-13, threshold=0.01) == dec.SWIVEL_ROUND_OFF


# --------------------------------------------------- the complete solution (5, 21-23)
@pytest.mark.parametrize("q", CONFIGS[:20])
def test_wrist_velocities_of_a_flange_twist(arm, q):
    """Eq. (5): for any joint rates, the flange twist J qdot gives back the wrist-centre
    velocity J_v qdot[:4] and the flange angular velocity, both in {W}."""
    state = arm_state(arm, q)
    qdot = np.random.default_rng(3).normal(size=7)
    wrist_w, angular_w = dec.wrist_velocities(state, arm.jacobian(q) @ qdot)
    frame = dec.wrist_frame(state)
    assert np.allclose(wrist_w, frame.T @ arm.position_jacobian(q) @ qdot[:4], atol=1e-12)
    assert np.allclose(angular_w, frame.T @ arm.jacobian(q)[3:] @ qdot, atol=1e-12)


@pytest.mark.parametrize("q", CONFIGS[:20])
def test_wrist_and_self_motion_rates_solve_eq22(arm, q):
    """Eq. (22): J-bar_omega (normalised) times the rates is the relative angular velocity;
    the null vector is a unit kernel vector with a positive swivel (lambda q_sm > 0)."""
    state = arm_state(arm, q)
    relative = np.array([0.2, -0.4, 0.3])
    wrist = dec.wrist_and_self_motion_rates(state, relative)
    matrix = dec.wrist_jacobian_with_self_motion(state, normalized=True)
    assert not wrist.active
    assert np.allclose(matrix @ wrist.rates, relative, atol=1e-12)
    assert np.allclose(matrix @ wrist.null_vector, 0.0, atol=1e-12)
    assert np.linalg.norm(wrist.null_vector) == pytest.approx(1.0, abs=1e-14)
    assert wrist.null_vector[3] * dec.self_motion_angular_rate(state) > 0.0
    assert wrist.sigma_min == pytest.approx(np.linalg.svd(matrix, compute_uv=False)[-1])


@pytest.mark.parametrize("q", CONFIGS[:20])
def test_complete_solution_eq23_moves_the_flange_by_the_scaled_twist(arm, q):
    """Eq. (23): J(q) qdot = b twist (the arm's own Jacobian), the self-motion rate moves
    nothing of the flange, and the reported null vector is a unit kernel vector of J."""
    state = arm_state(arm, q)
    twist = np.array([0.1, -0.2, 0.15, 0.3, -0.1, 0.2])
    b, b_over_s4 = 0.7, 0.7 / math.sin(q[3])
    rates = dec.complete_solution(state, twist, scale=b, scale_over_s4=b_over_s4)
    jacobian = arm.jacobian(q)
    assert rates.regularized == ()
    assert np.allclose(jacobian @ rates.qdot, b * twist, atol=1e-9)
    assert np.allclose(jacobian @ rates.null_vector, 0.0, atol=1e-12)
    assert np.linalg.norm(rates.null_vector) == pytest.approx(1.0, abs=1e-12)
    swivel = dec.complete_solution(
        state, twist, scale=b, scale_over_s4=b_over_s4, self_motion_rate=0.5
    )
    assert np.allclose(swivel.qdot - rates.qdot, 0.5 * rates.null_vector, atol=1e-12)
