"""Solver behaviour: the contract, the SC scaling and reflection, self-motion, the baselines,
and what happens near the sets where no exact bounded solution exists (docs/derivation.md
section 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import random_configurations
from srsik.exceptions import UnsupportedConfigurationError

TWIST_A = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])  # experiment A: +y at 0.4 m/s, +x at 0.2 rad/s
Q_A = np.radians([70, 20, 20, 50, 50, 20, 0])


def assert_close(actual: np.ndarray, expected: np.ndarray, rel: float = 1e-9, scale=None) -> None:
    """|actual - expected| <= rel * |scale| (default |expected|), with a floor for zero."""
    reference = np.linalg.norm(expected if scale is None else scale)
    assert np.linalg.norm(np.asarray(actual) - expected) <= rel * max(reference, 1e-300)


def with_q4(q: np.ndarray, q4: float) -> np.ndarray:
    q = np.array(q, dtype=float)
    q[3] = q4
    return q


def radial_twist(arm: srsik.SRSArm, q: np.ndarray, speed: float = 0.3) -> np.ndarray:
    """A pure translation of the flange that moves the wrist centre outwards along e_z."""
    e_z = srsik.arm_state(arm, q).singular_direction
    return np.concatenate([speed * e_z, np.zeros(3)])


@pytest.mark.parametrize("q", random_configurations(60, seed=20))
def test_contract_full_solver(arm, q):
    solver = srsik.SingularityConsistentSolver(arm)
    twist = np.random.default_rng(int(abs(q[0]) * 1e6)).normal(size=6)
    solution = solver.solve(q, twist)
    assert solution.qdot.shape == (7,)
    assert abs(solution.scale) <= 1.0
    if solution.exact:
        assert_close(arm.jacobian(q) @ solution.qdot, solution.scale * twist, scale=twist)


def test_scale_is_one_away_from_the_region_on_the_elbow_branch(paper_arm):
    for elbow_sign, q4, expected in [
        (1, 0.9, 1.0),
        (1, -0.9, -1.0),
        (-1, -0.9, 1.0),
        (-1, 0.9, -1.0),
    ]:
        solver = srsik.SingularityConsistentSolver(paper_arm, elbow_sign=elbow_sign)
        if expected < 0.0:  # the arm starts on the other branch: reported
            with pytest.warns(srsik.exceptions.ReversalWarning, match="against the command"):
                solution = solver.solve(with_q4(Q_A, q4), TWIST_A)
        else:
            solution = solver.solve(with_q4(Q_A, q4), TWIST_A)
        assert solution.unexpected_reversal == (expected < 0.0)
        assert solution.scale == expected
        assert_close(paper_arm.jacobian(solution.q) @ solution.qdot, expected * TWIST_A)


def test_scale_changes_sign_across_the_elbow_singularity(paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm, n=2)
    before = solver.solve(with_q4(Q_A, 1e-4), TWIST_A)
    at = solver.solve(with_q4(Q_A, 0.0), TWIST_A)
    after = solver.solve(with_q4(Q_A, -1e-4), TWIST_A)
    assert before.scale > 0 > after.scale
    assert at.scale == 0.0
    assert before.scale == pytest.approx(math.sin(4e-4))


def test_joint_rates_at_s4_zero_are_finite_and_move_through(arm):
    """At S4 = 0 the arm keeps moving (q4 rate non-zero, same sign on both sides): no stall."""
    solver = srsik.SingularityConsistentSolver(arm, n=2)
    q0 = with_q4(Q_A, 0.0)
    twist = radial_twist(arm, q0)
    rates = {q4: solver.solve(with_q4(Q_A, q4), twist).qdot for q4 in (1e-9, 0.0, -1e-9)}
    for qdot in rates.values():
        assert np.all(np.isfinite(qdot))
        assert np.linalg.norm(qdot) < 100 * np.linalg.norm(twist)
    assert abs(rates[0.0][3]) > 0.1
    assert np.sign(rates[1e-9][3]) == np.sign(rates[0.0][3]) == np.sign(rates[-1e-9][3])
    assert np.allclose(rates[1e-9], rates[0.0], atol=1e-6)
    # Outward radial command with S4 > 0: the elbow straightens (q4 decreases towards 0).
    assert rates[1e-9][3] < 0


def test_zero_command_gives_zero_rates(arm):
    for solver in (
        srsik.SingularityConsistentSolver(arm),
        srsik.PseudoinverseSolver(arm),
        srsik.DampedLeastSquaresSolver(arm),
    ):
        assert np.array_equal(solver.solve(Q_A, np.zeros(6)).qdot, np.zeros(7))


@pytest.mark.parametrize("q", [Q_A, *random_configurations(12, seed=23)])
def test_self_motion_is_pure_self_motion(arm, q):
    solver = srsik.SingularityConsistentSolver(arm)
    base = solver.solve(q, TWIST_A)
    moved = solver.solve(q, TWIST_A, self_motion_rate=0.5)
    delta = moved.qdot - base.qdot
    assert np.linalg.norm(delta) == pytest.approx(0.5)
    assert np.linalg.norm(arm.jacobian(q) @ delta) < 1e-12
    # A positive rate swivels the elbow positively about e_z (shoulder -> wrist).
    state = srsik.arm_state(arm, q)
    elbow_velocity = (arm.elbow(q + 1e-7 * delta) - arm.elbow(q - 1e-7 * delta)) / 2e-7
    swivel = np.cross(state.singular_direction, arm.elbow(q) - arm.shoulder) @ elbow_velocity
    assert swivel > 1e-6


@pytest.mark.parametrize("q", random_configurations(30, seed=21))
def test_positioning_sc_equals_scaled_pseudoinverse(arm, q):
    """Eq. (23) on joints 1-4 is eq. (3) in {W} coordinates, scaled by b (docs/derivation.md
    section 6)."""
    if abs(math.sin(q[3])) < 0.05:
        q = with_q4(q, 0.5)
    solver = srsik.PositioningSolver(arm)
    velocity = np.array([0.2, -0.1, 0.3])
    solution = solver.solve(q[:4], velocity)
    expected = solution.scale * np.linalg.pinv(arm.position_jacobian(q)) @ velocity
    assert solution.exact
    assert_close(solution.qdot, expected, rel=1e-8)
    assert solution.qdot.shape == (4,)
    assert solver.solve(q, velocity).qdot.shape == (7,)


@pytest.mark.parametrize("elbow_sign", [1, -1])
@pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")  # -1 starts reflected
def test_positioning_sc_contract_through_s4_zero(arm, elbow_sign):
    solver = srsik.PositioningSolver(arm, rule="singularity_consistent", elbow_sign=elbow_sign)
    velocity = np.array([0.1, 0.2, -0.3])
    for q4 in (0.9, 0.3, 1e-3, 0.0, -1e-3, -0.9):
        q = with_q4(Q_A, q4)[:4]
        solution = solver.solve(q, velocity)
        expected_scale = elbow_sign * srsik.method.scaling.sc_factor(q4, 2)
        assert solution.scale == expected_scale
        assert_close(
            arm.position_jacobian(q) @ solution.qdot, expected_scale * velocity, scale=velocity
        )


def test_path_factor_passes_tangentially_at_full_speed(arm):
    """Section V.B: b = 1, the radial speed is S4 times the path's finite ratio."""
    solver = srsik.PositioningSolver(arm, rule="path_factor")
    ratio = -0.2  # m/s: radial wrist speed divided by S4
    for q4 in (0.2, 1e-6, 0.0, -1e-6, -0.2):
        q = with_q4(Q_A, q4)[:4]
        state = srsik.arm_state(arm, q)
        tangential = state.wrist_frame @ np.array([0.3, -0.1, 0.0])
        solution = solver.solve(q, tangential, radial_velocity_over_s4=ratio)
        assert solution.scale == 1.0
        expected = tangential + math.sin(q4) * ratio * state.singular_direction
        assert_close(arm.position_jacobian(q) @ solution.qdot, expected)
        assert_close(solution.command, expected, rel=1e-14)
        # The elbow keeps turning through S4 = 0: S4 changes sign along the path.
        assert solution.qdot[3] != 0.0 and np.isfinite(solution.qdot).all()


def test_path_factor_requires_its_ratio(paper_arm):
    with pytest.raises(srsik.exceptions.InvalidInputError, match="radial_velocity_over_s4"):
        srsik.PositioningSolver(paper_arm, rule="path_factor").solve(Q_A[:4], [0.1, 0, 0])
    with pytest.raises(srsik.exceptions.InvalidInputError, match="only used by the path-factor"):
        srsik.PositioningSolver(paper_arm).solve(Q_A[:4], [0.1, 0, 0], radial_velocity_over_s4=1.0)


# -------------------------------------------------------------------------- baselines
def test_pseudoinverse_is_exact_at_a_regular_configuration(arm):
    solution = srsik.PseudoinverseSolver(arm).solve(Q_A, TWIST_A)
    assert_close(arm.jacobian(Q_A) @ solution.qdot, TWIST_A)
    assert solution.scale == 1.0 and solution.exact
    positioning = srsik.PseudoinverseSolver(arm, subchain="positioning")
    sol = positioning.solve(Q_A[:4], [0.1, 0.2, 0.3])
    assert_close(arm.position_jacobian(Q_A) @ sol.qdot[:4], np.array([0.1, 0.2, 0.3]))


def test_pseudoinverse_reports_when_it_is_not_exact(paper_arm):
    """At S4 = 0 the flange Jacobian is rank-deficient: the residual is measured, not assumed."""
    q = with_q4(Q_A, 0.0)
    twist = radial_twist(paper_arm, q)
    solution = srsik.PseudoinverseSolver(paper_arm).solve(q, twist)
    measured = np.linalg.norm(paper_arm.jacobian(q) @ solution.qdot - twist)
    assert measured > 1e-3 and solution.regularized == ("inexact",) and not solution.exact


def test_pseudoinverse_blows_up_near_the_elbow_singularity(paper_arm):
    rates = []
    for q4 in (1e-2, 1e-4, 1e-6):
        q = with_q4(Q_A, q4)
        solution = srsik.PseudoinverseSolver(paper_arm).solve(q, radial_twist(paper_arm, q))
        rates.append(np.abs(solution.qdot).max())
    assert rates[1] > 50 * rates[0] and rates[2] > 50 * rates[1]


def test_dls_is_bounded_with_directional_error_near_the_singularity(paper_arm):
    q = with_q4(Q_A, 1e-6)
    twist = radial_twist(paper_arm, q) + np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0])
    twist[:3] += 0.2 * np.cross(srsik.arm_state(paper_arm, q).singular_direction, [0, 0, 1])
    fixed = srsik.DampedLeastSquaresSolver(paper_arm, damping=0.05).solve(q, twist)
    assert np.abs(fixed.qdot).max() < 50
    assert fixed.linear_directional_error > 0.05  # radians: the radial part is damped away
    assert fixed.regularized == ("damping", "inexact")


def test_dls_with_a_tiny_damping_stays_finite_at_the_north_pole(paper_arm):
    solver = srsik.DampedLeastSquaresSolver(paper_arm, damping=1e-100)
    solution = solver.solve(np.zeros(7), TWIST_A)
    assert np.all(np.isfinite(solution.qdot)) and not solution.exact


def test_adaptive_dls_equals_pseudoinverse_far_from_singularities(paper_arm):
    adaptive = srsik.DampedLeastSquaresSolver(paper_arm, damping=0.1, adaptive=True, threshold=0.01)
    solution = adaptive.solve(Q_A, TWIST_A)
    assert solution.exact
    assert np.allclose(solution.qdot, srsik.PseudoinverseSolver(paper_arm).solve(Q_A, TWIST_A).qdot)
    near = adaptive.solve(with_q4(Q_A, 1e-5), TWIST_A)
    assert near.regularized[0] == "damping"
    # lambda^2 = lambda_max^2 (1 - (sigma / t)^2): full at 0, three quarters at t/2, none at t.
    assert adaptive.damping_squared(0.0) == pytest.approx(0.01)
    assert adaptive.damping_squared(0.005) == pytest.approx(0.0075)
    assert adaptive.damping_squared(0.01) == 0.0


def test_all_solvers_share_the_protocol(paper_arm):
    solvers = [
        srsik.SingularityConsistentSolver(paper_arm),
        srsik.PseudoinverseSolver(paper_arm),
        srsik.DampedLeastSquaresSolver(paper_arm),
        srsik.DampedLeastSquaresSolver(paper_arm, adaptive=True),
    ]
    names = set()
    for solver in solvers:
        assert isinstance(solver, srsik.Solver)
        solution = solver.solve(Q_A, TWIST_A)
        assert isinstance(solution, srsik.Solution)
        names.add(solver.name)
    assert len(names) == len(solvers)


# ------------------------------------------------- near the rank losses: bounded, reported
def test_near_the_north_pole_the_solution_is_bounded_and_reported(paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm)
    q = np.array([0.3, 1e-4, 0.7, 1e-4, 0.4, 0.8, 0.1])
    solution = solver.solve(q, radial_twist(paper_arm, q) + np.array([0.1, 0, 0, 0, 0, 0.1]))
    assert "shoulder" in solution.regularized and not solution.exact
    assert np.all(np.isfinite(solution.qdot)) and np.linalg.norm(solution.qdot) < 1e3
    assert (
        np.linalg.norm(paper_arm.jacobian(q) @ solution.qdot - solution.scale * solution.command)
        > 1e-6
    )


def test_at_the_north_pole_the_solver_refuses(paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm)
    with pytest.raises(UnsupportedConfigurationError, match="north_pole") as info:
        solver.solve(np.zeros(7), TWIST_A)
    assert info.value.kind == "north_pole"
    assert "q2" in str(info.value) or "joint 2" in str(info.value)


def test_wrist_rank_loss_is_bounded_and_reported(paper_arm):
    """S6 = C5 = 0: a genuine arm singularity; the wrist filter acts and says so."""
    solver = srsik.SingularityConsistentSolver(paper_arm)
    q = np.array([0.4, 0.9, -0.6, 1.1, math.pi / 2, 0.0, 0.3])
    solution = solver.solve(q, TWIST_A)
    assert solution.regularized == ("wrist",)
    assert solution.wrist_sigma_min < 1e-12
    assert np.linalg.norm(solution.qdot) < 50
    # The lost angular direction at S6 = C5 = 0 (S5 = 1) is y of {W}: the angular residual
    # lies along it, and the linear residual is its lever-arm effect at the flange.
    residual = paper_arm.jacobian(q) @ solution.qdot - TWIST_A
    state = srsik.arm_state(paper_arm, q)
    lost = state.wrist_frame[:, 1]
    assert np.linalg.norm(residual[3:]) > 1e-3
    assert np.linalg.norm(np.cross(residual[3:], lost)) < 1e-9 * np.linalg.norm(residual[3:])
    lever = state.flange_position - state.wrist_center
    assert_close(residual[:3], np.cross(residual[3:], lever), rel=1e-9)
    assert solution.angular_directional_error > 1e-3


def test_wrist_singularity_alone_is_exact(paper_arm):
    """S6 = 0 with S2, C5, S4 away from zero: the self-motion column keeps rank (eq. 21)."""
    solver = srsik.SingularityConsistentSolver(paper_arm)
    q = np.array([0.4, 0.9, -0.6, 1.1, 0.7, 0.0, 0.3])
    solution = solver.solve(q, TWIST_A)
    assert solution.exact
    assert_close(paper_arm.jacobian(q) @ solution.qdot, TWIST_A)


def test_larger_thresholds_filter_more(paper_arm):
    q = np.array([0.4, 0.9, -0.6, 1.1, 0.7, 0.05, 0.3])
    default = srsik.SingularityConsistentSolver(paper_arm).solve(q, TWIST_A)
    wide = srsik.SingularityConsistentSolver(
        paper_arm, regularization=srsik.Regularization(wrist=0.5)
    ).solve(q, TWIST_A)
    assert default.exact and "wrist" in wide.regularized


def test_double_elbow_wrist_rotation_is_reported_as_lost_direction(paper_arm):
    """S4 = S6 = 0: b = 0, yet the elbow keeps turning and the flange must rotate (sec. 9)."""
    q = np.array([0.4, 0.9, -0.6, 0.0, 0.7, 0.0, 0.3])
    solution = srsik.SingularityConsistentSolver(paper_arm).solve(q, radial_twist(paper_arm, q))
    assert solution.scale == 0.0 and "wrist" in solution.regularized
    rotation = paper_arm.jacobian(q)[3:] @ solution.qdot
    assert np.linalg.norm(rotation) > 0.1
    assert solution.angular_directional_error == math.pi  # moving although b = 0


@pytest.mark.parametrize("q4", [1e6 * math.pi + 0.2, 1e12 + 0.3, 1e16, -1e20])
def test_contract_holds_for_huge_joint_angles(paper_arm, q4):
    q = np.array([0.3, 0.8, -0.4, q4, 0.2, 0.9, 0.1])
    for n in (2, 5):
        solution = srsik.SingularityConsistentSolver(paper_arm, n=n).solve(q, TWIST_A)
        assert solution.exact
        assert_close(paper_arm.jacobian(q) @ solution.qdot, solution.scale * TWIST_A, scale=TWIST_A)


def test_solution_does_not_alias_the_inputs(paper_arm):
    q, twist = Q_A.copy(), TWIST_A.copy()
    solution = srsik.SingularityConsistentSolver(paper_arm).solve(q, twist)
    q += 0.05 * solution.qdot
    twist[:] = 0.0
    assert np.array_equal(solution.q, Q_A) and np.array_equal(solution.command, TWIST_A)
    assert np.linalg.norm(solution.residual) < 1e-12
    with pytest.raises(ValueError):
        solution.q[0] = 1.0  # read-only


@pytest.mark.parametrize("rule", ["singularity_consistent", "path_factor"])
def test_equal_links_near_the_folded_arm_are_bounded_and_reported(rule):
    """d3 = d5 (iiwa 7): as q4 -> pi the wrist reaches the shoulder; the planar filter acts."""
    arm = srsik.SRSArm(d_se=0.4, d_ew=0.4, d_wf=0.126)
    solver = srsik.PositioningSolver(arm, rule=rule)
    options = {"radial_velocity_over_s4": 0.1} if rule == "path_factor" else {}
    q = np.array([0.3, 0.8, -0.4, math.pi - 1e-8])
    solution = solver.solve(q, [0.1, 0.2, -0.3], **options)
    assert "planar" in solution.regularized
    assert np.all(np.isfinite(solution.qdot)) and np.linalg.norm(solution.qdot) < 1e4
    full = srsik.SingularityConsistentSolver(arm, n=8).solve(np.r_[q, 0.2, 0.9, 0.1], TWIST_A)
    assert "planar" in full.regularized and np.linalg.norm(full.qdot) < 1e4


def test_baselines_measure_anywhere_even_with_the_wrist_at_the_shoulder():
    arm = srsik.SRSArm(d_se=0.4, d_ew=0.4)
    q = np.array([0.3, 0.8, -0.4, math.pi, 0.2, 0.9, 0.1])
    solution = srsik.DampedLeastSquaresSolver(arm).solve(q, TWIST_A)
    assert solution.measures.r_s == pytest.approx(0.0, abs=1e-15)
    assert math.isfinite(solution.measures.shoulder_index)
    with pytest.raises(UnsupportedConfigurationError, match="wrist_at_shoulder"):
        srsik.SingularityConsistentSolver(arm).solve(q, TWIST_A)
