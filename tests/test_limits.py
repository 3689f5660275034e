"""Joint limits: velocity limits by one scale (direction exact), position limits never crossed,
self-motion that stays pure self-motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.limits import LimitPolicy, apply_limits, rate_bounds

IIWA = srsik.SRSArm.kuka_iiwa14()
Q = np.radians([10.0, 40.0, -20.0, -60.0, 30.0, 50.0, 10.0])


def test_velocity_limits_scale_the_whole_motion():
    fast = np.array([1.5, -1.0, 0.8, 0.0, 2.0, -1.0])  # far beyond what the iiwa can do
    limited = srsik.SingularityConsistentSolver(IIWA).solve(Q, fast)
    free = srsik.SingularityConsistentSolver(IIWA, limits=None).solve(Q, fast)
    kappa = limited.limits.velocity_scale
    assert limited.limits.active and 0.0 < kappa < 1.0
    assert np.all(np.abs(limited.qdot) <= IIWA.max_joint_rates * (1 + 1e-12))
    # Exactly one joint (or a tie) sits at its limit; the others are below it.
    at_limit = np.isclose(np.abs(limited.qdot), IIWA.max_joint_rates, rtol=1e-9)
    assert set(np.flatnonzero(at_limit)) >= set(limited.limits.limiting_joints)
    # Direction preserved: the achieved twist is the scaled command, to round-off.
    residual = IIWA.jacobian(Q) @ limited.qdot - limited.scale * fast
    assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(fast)
    assert limited.scale == pytest.approx(free.scale * kappa)
    assert limited.exact


def test_limits_never_clip_single_joints():
    """Away from the position limits the limited rates are kappa times the free ones plus a
    pure self-motion (no joint is clipped on its own)."""
    fast = np.array([0.0, 2.0, 0.0, 1.0, 0.0, 0.0])
    limited = srsik.SingularityConsistentSolver(IIWA).solve(Q, fast)
    free = srsik.SingularityConsistentSolver(IIWA, limits=None).solve(Q, fast)
    difference = limited.qdot - limited.limits.velocity_scale * free.qdot
    assert np.linalg.norm(IIWA.jacobian(Q) @ difference) < 1e-12
    assert np.linalg.norm(difference) == pytest.approx(abs(limited.limits.self_motion_rate))


def test_position_limits_are_never_crossed_in_a_run():
    """Joint 2 starts 2 deg from its limit and the command pushes it there."""
    q0 = Q.copy()
    q0[1] = math.radians(118.0)
    twist = np.zeros(6)
    solver = srsik.SingularityConsistentSolver(IIWA)
    jac_q2 = IIWA.jacobian(q0)[:3, 1]
    twist[:3] = 0.15 * jac_q2 / np.linalg.norm(jac_q2)  # the flange motion joint 2 would make
    run = srsik.simulate(solver, q0, srsik.ConstantTwist(twist), 2.0, 2e-3, progress=False)
    assert run.completed
    assert np.all(run.q <= IIWA.upper_limits + 1e-9) and np.all(run.q >= IIWA.lower_limits - 1e-9)
    errors = srsik.metrics.directional_errors(run)
    assert errors["linear"].max_against_scaled < 1e-9  # slowed, never bent
    assert run.scale.min() < 1.0  # a limit did slow the motion down


def test_avoidance_is_pure_self_motion_and_lowers_the_limit_cost():
    q = Q.copy()
    q[2] = math.radians(160.0)  # joint 3 near its +170 deg limit
    solution = srsik.SingularityConsistentSolver(IIWA).solve(q, np.zeros(6))
    assert solution.limits.self_motion_rate != 0.0
    assert np.linalg.norm(IIWA.jacobian(q) @ solution.qdot) < 1e-12
    middle = 0.5 * (IIWA.lower_limits + IIWA.upper_limits)
    half = 0.5 * (IIWA.upper_limits - IIWA.lower_limits)
    gradient = 2 * (q - middle) / half**2
    assert gradient @ solution.qdot < 0.0


def test_rate_bounds_shrink_towards_position_limits():
    policy = LimitPolicy(position_gain=10.0)
    q = np.zeros(7)
    q[0] = IIWA.upper_limits[0] - 0.01
    lower, upper = rate_bounds(IIWA, q, policy)
    assert upper[0] == pytest.approx(0.1) and lower[0] == -IIWA.max_joint_rates[0]
    q[0] = IIWA.upper_limits[0] + 0.01  # past the limit: only back inside
    lower, upper = rate_bounds(IIWA, q, policy)
    assert upper[0] == 0.0 and lower[0] < 0.0
    assert rate_bounds(srsik.SRSArm.paper(), q, policy) is None


def test_apply_limits_is_the_identity_without_limits():
    rates = np.arange(7.0)
    out, status = apply_limits(srsik.SRSArm.paper(), Q, rates, None)
    assert out is rates and not status.active and status.velocity_scale == 1.0


def test_positioning_solver_respects_velocity_limits():
    solver = srsik.PositioningSolver(IIWA)
    solution = solver.solve(Q[:4], [2.0, -1.5, 1.0])
    assert solution.limits.active
    assert np.all(np.abs(solution.qdot) <= IIWA.max_joint_rates[:4] * (1 + 1e-12))
    residual = IIWA.position_jacobian(Q) @ solution.qdot - solution.scale * np.array(
        [2.0, -1.5, 1.0]
    )
    assert np.linalg.norm(residual) < 1e-9


@pytest.mark.parametrize("field", ["position_gain", "self_motion_gain", "self_motion_speed"])
def test_policy_parameters_are_checked(field):
    with pytest.raises(srsik.exceptions.InvalidParameterError, match=field):
        LimitPolicy(**{field: -1.0})


def test_baselines_clip_single_joints_and_say_so():
    """The common practice srsik is compared with: clipping changes the direction."""
    fast = np.array([1.5, -1.0, 0.8, 0.0, 2.0, -1.0])
    solution = srsik.DampedLeastSquaresSolver(IIWA, damping=1e-6).solve(Q, fast)
    assert "clipped" in solution.regularized and not solution.exact
    assert np.all(np.abs(solution.qdot) <= IIWA.max_joint_rates * (1 + 1e-12))
    assert solution.linear_directional_error > 1e-3
    unclipped = srsik.DampedLeastSquaresSolver(IIWA, damping=1e-6, limits=None).solve(Q, fast)
    assert "clipped" not in unclipped.regularized


def _null_vector(arm, q, twist):
    return arm.rates_from_model(
        srsik.decomposition._complete_rates(
            srsik.arm_state(arm, q),
            arm.vector_to_model(twist),
            1.0,
            1.0,
            0.0,
            srsik.decomposition.DEFAULT_REGULARIZATION,
        ).null_vector
    )


def _largest_kappa(task, null, lower, upper, mu):
    """max kappa in [0, 1] with lower <= kappa task + mu null <= upper (-inf if none): each
    joint's bounds solved for kappa by hand."""
    high, low = 1.0, 0.0
    for t, n, lo, up in zip(task, null, lower, upper, strict=True):
        if t == 0.0:
            if not lo - 1e-12 <= mu * n <= up + 1e-12:
                return -math.inf
            continue
        ends = sorted(((lo - mu * n) / t, (up - mu * n) / t))
        low, high = max(low, ends[0]), min(high, ends[1])
    return high if high >= low - 1e-12 else -math.inf  # (round-off at a vertex)


def test_the_motion_is_the_optimum_of_the_two_variable_problem():
    """(kappa, mu) maximise kappa - w/2 (mu - mu_d)^2 s.t. lower <= kappa task + mu null <=
    upper, 0 <= kappa <= 1: checked by a dense scan of mu (the largest kappa at each mu solved
    by hand) refined by scipy's bounded scalar search, and against the largest kappa of the
    linear programme (scipy's linprog), which it may miss by at most w/2 (mu_LP - mu_d)^2, at
    random configurations near the limits."""
    from scipy.optimize import linprog, minimize_scalar

    from srsik.limits import DEFAULT_LIMIT_POLICY, _best_motion

    rng = np.random.default_rng(11)
    arm = srsik.SRSArm.kuka_iiwa7()
    weight = DEFAULT_LIMIT_POLICY.self_motion_weight
    limited = 0
    for _ in range(100):
        q = rng.uniform(arm.lower_limits + 0.02, arm.upper_limits - 0.02)
        joint = rng.integers(7)
        q[joint] = arm.upper_limits[joint] - rng.uniform(0.0, 0.02)
        twist = 2.0 * rng.normal(size=6)
        task = srsik.SingularityConsistentSolver(arm, limits=None).solve(q, twist).qdot
        null = _null_vector(arm, q, twist)
        desired = srsik.limits.avoidance_rate(arm, q, null, DEFAULT_LIMIT_POLICY)
        lower, upper = rate_bounds(arm, q, DEFAULT_LIMIT_POLICY)
        kappa, mu, _ = _best_motion(task, null, lower, upper, desired, weight)
        rates = kappa * task + mu * null
        assert np.all(rates >= lower - 1e-12) and np.all(rates <= upper + 1e-12)

        def value(m, task=task, null=null, lower=lower, upper=upper, desired=desired):
            return _largest_kappa(task, null, lower, upper, m) - 0.5 * weight * (m - desired) ** 2

        grid = np.linspace(-8.0, 8.0, 4001)
        values = np.array([value(m) for m in grid])
        k = int(np.argmax(values))
        refined = minimize_scalar(
            lambda m: -max(value(m), -10.0),  # finite outside the feasible mu
            bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]),
            method="bounded",
            options={"xatol": 1e-12},
        )
        best = max(values[k], -refined.fun)
        ours = kappa - 0.5 * weight * (mu - desired) ** 2
        assert ours >= best - 1e-12  # no better point than ours
        assert ours == pytest.approx(value(mu), abs=1e-12)  # kappa is the largest at mu
        assert mu == pytest.approx(refined.x, abs=1e-5)  # the maximiser is unique
        a = np.column_stack([task, null])
        lp = linprog(
            [-1.0, 0.0],
            A_ub=np.vstack([a, -a]),
            b_ub=np.concatenate([upper, -lower]),
            bounds=[(0.0, 1.0), (None, None)],
            method="highs",
        )
        assert lp.success
        loss_bound = 0.5 * weight * (lp.x[1] - desired) ** 2
        assert -lp.fun - loss_bound - 1e-9 <= kappa <= -lp.fun + 1e-9
        limited += kappa < 1.0
    assert limited > 30


def test_avoidance_never_slows_the_task():
    """Next to a limit, the flange gets as far with avoidance on as with it off (the LP puts the
    task first)."""
    arm = srsik.SRSArm.kuka_iiwa7()
    q0 = np.radians([10.0, 40.0, 169.6, -60.0, 30.0, 50.0, 10.0])  # joint 3 at 169.6 of 170 deg
    twist = srsik.ConstantTwist([0.1, 0.1, -0.05, 0.0, 0.2, 0.0])
    travel = {}
    for label, policy in (("on", LimitPolicy()), ("off", LimitPolicy(self_motion_gain=0.0))):
        run = srsik.simulate(
            srsik.SingularityConsistentSolver(arm, limits=policy),
            q0,
            twist,
            2.0,
            4e-3,
            progress=False,
        )
        travel[label] = np.linalg.norm(run.flange_pose[-1, :3, 3] - run.flange_pose[0, :3, 3])
        assert np.all(run.q <= arm.upper_limits + 1e-9)
    assert travel["on"] >= travel["off"] - 1e-9


def test_a_joint_the_self_motion_barely_moves_binds_kappa_directly():
    """A unit-null component of 1e-11 is treated as not moved: kappa comes from that joint's
    own bound, well conditioned, and the rates stay within every bound (docs/derivation.md
    section 16, item 4: dividing by 1e-11 used to round mu by ~1e-5 rad/s)."""
    arm = srsik.SRSArm(velocity_limits=(1.0,) * 7)
    q = np.full(7, 0.3)
    null = np.array([1e-11, 0.5, -0.5, 0.5, -0.5, 0.0, 0.0])
    null /= np.linalg.norm(null)
    task = np.array([2.0, 0.9, -0.4, 0.3, 0.2, -0.6, 0.1])  # joint 1 is twice its bound
    rates, status = apply_limits(arm, q, task, null, LimitPolicy())
    assert status.velocity_scale == pytest.approx(0.5, abs=1e-15)
    assert status.limiting_joints == (0,)
    lower, upper = rate_bounds(arm, q, LimitPolicy())
    assert np.all(rates <= upper) and np.all(rates >= lower)
    # Apart from the (round-off) clip, a pure self-motion on top of kappa * task.
    assert np.allclose(rates - 0.5 * task, status.self_motion_rate * null, atol=1e-12)
