"""Joint limits: velocity limits by one scale (direction exact), position limits never crossed,
self-motion that stays pure self-motion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import JointLimitError
from srsik.method.limits import OUTSIDE_TOLERANCE, LimitPolicy, apply_limits, rate_bounds
from srsik.motion.following import PathFollower, StraightPath
from srsik.reproduce.cases import tangent_circle
from srsik.reproduce.experiments import experiment_a

# These tests sample configurations on both sides of S4 = 0 with a fixed branch, on purpose.
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")

IIWA = srsik.SRSArm.kuka_iiwa14()
IIWA14 = IIWA
PRESETS = [srsik.SRSArm.kuka_iiwa7(), IIWA, srsik.SRSArm.kuka_lwr4()]
# The iiwa 14 with joint 4's range widened to +-3.2 rad: it reaches the folded arm (S4 = 0 at
# q4 = +-pi), where a clip of the limits' vertex breaks exactness (derivation section 23).
WIDE_IIWA14 = dataclasses.replace(
    IIWA,
    position_limits=tuple((-3.2, 3.2) if i == 3 else r for i, r in enumerate(IIWA.position_limits)),
    name="iiwa 14, joint 4 widened",
)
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
    errors = srsik.motion.metrics.directional_errors(run)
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
        srsik.method.decomposition.complete_solution(
            srsik.arm_state(arm, q), arm.vector_to_model(twist), scale=1.0, scale_over_s4=1.0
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

    from srsik.method.limits import DEFAULT_LIMIT_POLICY, _best_motion

    rng = np.random.default_rng(11)
    arm = srsik.SRSArm.kuka_iiwa7()
    limited = 0
    for _ in range(60):
        q = rng.uniform(arm.lower_limits + 0.02, arm.upper_limits - 0.02)
        joint = rng.integers(7)
        q[joint] = arm.upper_limits[joint] - rng.uniform(0.0, 0.02)
        twist = 2.0 * rng.normal(size=6)
        task = srsik.SingularityConsistentSolver(arm, limits=None).solve(q, twist).qdot
        null = _null_vector(arm, q, twist)
        desired = srsik.method.limits.avoidance_rate(arm, q, null, DEFAULT_LIMIT_POLICY)
        lower, upper = rate_bounds(arm, q, DEFAULT_LIMIT_POLICY)
        weight = DEFAULT_LIMIT_POLICY.self_motion_weight / np.linalg.norm(task)  # per |task|
        kappa, mu, _ = _best_motion(task, null, lower, upper, desired, weight)
        rates = kappa * task + mu * null
        assert np.all(rates >= lower - 1e-12) and np.all(rates <= upper + 1e-12)

        def value(
            m, task=task, null=null, lower=lower, upper=upper, desired=desired, weight=weight
        ):
            return _largest_kappa(task, null, lower, upper, m) - 0.5 * weight * (m - desired) ** 2

        grid = np.linspace(-8.0, 8.0, 2001)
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
    assert limited > 20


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
    """A unit-null component of 1e-11: kappa comes from that joint's own bound (the 1e-11
    kappa a large self-motion could add is not worth it), the vertex is well conditioned and
    the rates stay within every bound (a vertex that divided by 1e-11 would round mu by
    ~1e-5 rad/s; derivation section 16, item 4)."""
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


# ---------------------------------------------------------------- outside the position limits
DEGREES_AS_RADIANS = np.array([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])


def _limited_solvers(arm, backend):
    return [
        srsik.SingularityConsistentSolver(arm, backend=backend),
        srsik.PseudoinverseSolver(arm, backend=backend),
        srsik.DampedLeastSquaresSolver(arm, damping=0.05, backend=backend),
    ]


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_angles_outside_the_limits_are_an_error_naming_the_joint(backend):
    """Degrees passed as radians: joint 2 at 30 rad (limit 120 deg = 2.0944 rad)."""
    for solver in _limited_solvers(IIWA14, backend):
        with pytest.raises(JointLimitError, match=r"q: joint 2 at 30 rad .* upper limit 2.0944"):
            solver.solve(DEGREES_AS_RADIANS, np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(JointLimitError, match="joint 4 at -60 rad .* lower limit -2.0944") as info:
        srsik.PositioningSolver(IIWA14, backend=backend).solve(
            np.array([0.0, 0.5, 0.0, -60.0]), [0.1, 0.0, 0.0]
        )
    error = info.value
    assert (error.joint, error.angle, error.limit) == (3, -60.0, pytest.approx(-math.pi * 2 / 3))
    assert isinstance(error, srsik.exceptions.InvalidInputError) and error.argument == "q"
    rows = np.tile(np.radians([10.0, 40.0, -20.0, -60.0, 30.0, 50.0, 10.0]), (5, 1))
    rows[3] = DEGREES_AS_RADIANS
    solver = srsik.SingularityConsistentSolver(IIWA14, backend=backend)
    with pytest.raises(JointLimitError, match=r"q\[3\]: joint 2 at 30 rad"):
        solver.solve_batch(rows, np.ones(6))
    # Without limits the same configuration is only a configuration.
    free = srsik.SingularityConsistentSolver(IIWA14, limits=None, backend=backend)
    assert free.solve(DEGREES_AS_RADIANS, np.ones(6)).exact


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_round_off_past_a_limit_is_tolerated_and_only_moves_back(backend):
    q = Q.copy()
    q[2] = IIWA14.upper_limits[2] + 0.5 * OUTSIDE_TOLERANCE
    solution = srsik.SingularityConsistentSolver(IIWA14, backend=backend).solve(q, np.ones(6))
    assert solution.qdot[2] <= 0.0 and solution.exact
    q[2] = IIWA14.upper_limits[2] + 2.0 * OUTSIDE_TOLERANCE
    with pytest.raises(JointLimitError, match="joint 3"):
        srsik.SingularityConsistentSolver(IIWA14, backend=backend).solve(q, np.ones(6))


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_recovery_moves_only_the_joints_outside_back_and_says_so(backend):
    policy = LimitPolicy(outside="recover", recovery_speed=0.4)
    q = Q.copy()
    q[1] = IIWA14.upper_limits[1] + 0.2
    q[5] = IIWA14.lower_limits[5] - 0.01
    for solver in (
        srsik.SingularityConsistentSolver(IIWA14, limits=policy, backend=backend),
        srsik.DampedLeastSquaresSolver(IIWA14, damping=0.05, limits=policy, backend=backend),
    ):
        solution = solver.solve(q, np.ones(6))
        # Joint 2: back at the recovery speed; joint 6: at position_gain times 0.01 rad.
        expected = np.zeros(7)
        expected[1], expected[5] = -0.4, policy.position_gain * 0.01
        assert np.allclose(solution.qdot, expected, rtol=1e-12, atol=0.0)
        assert not solution.exact and "limits_recovery" in solution.regularized
        assert solution.scale == 0.0 and solution.limits.recovering == (1, 5)
        assert solution.limits.active
    # A run from there comes back inside and then follows the command within the limits.
    solver = srsik.SingularityConsistentSolver(IIWA14, limits=policy, backend=backend)
    twist = srsik.ConstantTwist([0.02, 0.0, 0.0, 0.0, 0.0, 0.0])
    run = srsik.simulate(solver, q, twist, 1.5, 4e-3, progress=False)
    inside = np.all(run.q <= IIWA14.upper_limits + OUTSIDE_TOLERANCE, axis=1) & np.all(
        run.q >= IIWA14.lower_limits - OUTSIDE_TOLERANCE, axis=1
    )
    first = int(np.argmax(inside))
    assert 0 < first and np.all(inside[first:])
    # Joint 2 (the slower): 0.4 rad/s down to 0.04 rad past its limit (where position_gain
    # times the distance is 0.4 rad/s), then exponentially at 10/s to the tolerance.
    capped = 0.04
    expected = (0.2 - capped) / 0.4 + math.log(capped / OUTSIDE_TOLERANCE) / 10.0
    assert run.time[first] == pytest.approx(expected, abs=3 * 4e-3)
    assert np.all(run.exact[first + 1 :])


def test_the_outside_mode_is_checked():
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="outside='clip'"):
        LimitPolicy(outside="clip")
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="self_motion_weight"):
        LimitPolicy(self_motion_weight=0.0)


def test_the_tolerance_is_far_above_what_runs_overshoot():
    """simulate's RK4 with the default policy (position_gain dt <= 0.04) brings a joint onto
    its limit without crossing it: a joint pushed against its limit for 3 s, and experiment
    A's twist on the iiwa 14 for 20 s, at dt = 4 ms (derivation section 23 has all cases)."""
    q0 = np.radians([10.0, 118.0, -20.0, -60.0, 30.0, 50.0, 10.0])
    column = IIWA14.jacobian(q0)[:3, 1]
    push = np.concatenate([0.15 * column / np.linalg.norm(column), np.zeros(3)])
    qa = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
    runs = [
        (q0, srsik.ConstantTwist(push), 3.0),
        (qa, experiment_a().command, 20.0),
    ]
    for q, command, duration in runs:
        for solver in (
            srsik.SingularityConsistentSolver(IIWA14, elbow_sign=_branch(IIWA14, q)),
            srsik.DampedLeastSquaresSolver(IIWA14, damping=0.05),
        ):
            run = srsik.simulate(solver, q, command, duration, 4e-3, progress=False)
            assert run.completed
            beyond = np.maximum(run.q - IIWA14.upper_limits, IIWA14.lower_limits - run.q)
            assert beyond.max() <= 1e-12 and beyond.max() > -1e-4  # reached, not crossed


def _branch(arm, q):
    """The physical elbow branch of robot angles q: joint_signs[3] * sign(sin(model q4))."""
    return int(arm.joint_signs[3] * math.copysign(1.0, math.sin(arm.to_model(q)[3])))


# ---------------------------------------------------------------- exact, with limits on
def test_a_vertex_off_its_bounds_by_round_off_is_exact_on_both_backends():
    """Near S4 = 0 (q4 = -pi, so joint 4's range is widened to reach it) the largest-kappa
    vertex is off its bounds by 1e-8 rad/s, and clipping it leaves a 1.1e-7 |twist| residual
    while claiming exact (derivation section 23). srsik's motion is exact to round-off, the
    bounds kept."""
    arm = WIDE_IIWA14
    q = np.array([2.2630346884850208, -0.40146794531316665, 2.0092749686302795,
                  -3.141592653489793, -0.8587997323625413, -1.2797885619770994,
                  -1.225911730884204])  # fmt: skip
    twist = np.array([-0.4523431200076565, 0.1211219338532542, 0.3462762346996824,
                      0.5376991598922587, -0.5224153717539138, 0.31427653588834226])  # fmt: skip
    lower, upper = rate_bounds(arm, q, LimitPolicy())
    for backend in ("compiled", "numpy"):
        solver = srsik.SingularityConsistentSolver(arm, elbow_sign=1, backend=backend)
        solution = solver.solve(q, twist)
        assert solution.exact and solution.limits.active
        residual = arm.jacobian(q) @ solution.qdot - solution.scale * twist
        assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(twist)
        assert np.all(solution.qdot <= upper) and np.all(solution.qdot >= lower)


def _near_wrist_and_elbow_singularities(arm, count, rng):
    """Robot angles inside the limits with S4 or S6 (model) at or near 0."""
    q = rng.uniform(arm.lower_limits, arm.upper_limits, (count, 7))
    model = np.array([arm.to_model(row) for row in q])
    folded = arm.upper_limits[3] > math.pi  # the range reaches the folded arm, q4 = +-pi
    for k, row in enumerate(model):
        offset = rng.choice([0.0, 1e-12, -1e-9, 1e-6, -1e-4, 1e-3])
        if k % 3 != 1:
            row[3] = offset + (rng.choice([0.0, math.pi, -math.pi]) if folded else 0.0)
        if k % 3 != 0:
            row[5] = rng.choice([0.0, 1e-10, -1e-7, 1e-4])
    robot = (model - np.array(arm.joint_offsets)) * np.array(arm.joint_signs)
    return np.clip(robot, arm.lower_limits, arm.upper_limits)


@pytest.mark.parametrize("arm", [*PRESETS, WIDE_IIWA14], ids=lambda arm: arm.name)
def test_every_solution_claiming_exact_is_exact_near_the_singularities(arm):
    """Over random configurations at and near S4 = 0 and S6 = 0 inside the limits, with fast
    twists (the limits bind in most rows): every solution with exact=True has
    |J qdot - scale twist| <= 1e-9 |twist| (J from SRSArm.jacobian), on both backends, and its
    rates are within the bounds. (The largest-kappa vertex, off its bounds by round-off over a
    1e-9 null component and then clipped, fails 30 of these with residuals up to 5e-7.)"""
    rng = np.random.default_rng(23)
    checked = active = 0
    solvers = [
        srsik.SingularityConsistentSolver(arm, elbow_sign=sign, backend=backend)
        for backend in ("compiled", "numpy")
        for sign in (1, -1)
    ]
    for q in _near_wrist_and_elbow_singularities(arm, 300, rng):
        twist = rng.normal(size=6) * rng.choice([0.1, 1.0, 5.0])
        jacobian = arm.jacobian(q)
        lower, upper = rate_bounds(arm, q, LimitPolicy())
        for solver in solvers:
            try:
                solution = solver.solve(q, twist)
            except srsik.exceptions.UnsupportedConfigurationError:
                continue
            assert np.all(solution.qdot <= upper) and np.all(solution.qdot >= lower)
            if solution.exact:
                residual = jacobian @ solution.qdot - solution.scale * twist
                assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(twist)
                checked += 1
                active += solution.limits.active
    assert checked > 600 and active > 400


# ---------------------------------------------------------------- continuous in q
LINE_Q0 = np.array([-1.66213, 1.15925, 0.0, 0.50217, 0.25464, 0.69789, -1.38551])
LINE_DIRECTION = np.array([0.2497, 0.4801, 0.8409])


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_the_limited_rates_are_lipschitz_where_a_null_component_changes_sign(backend):
    """At q3 = 0 joint 2's null component passes through zero while joint 2 binds kappa; the
    largest-kappa vertex jumps there (rates 1.6 rad/s apart at q3 = +-1e-6). The chosen rates
    differ by less than 20 |dq3| over a scan of q3 (finite differences)."""
    solver = srsik.SingularityConsistentSolver(
        IIWA14, elbow_sign=_branch(IIWA14, LINE_Q0), backend=backend
    )
    twist = np.concatenate([LINE_DIRECTION, np.zeros(3)])
    steps = np.concatenate([[-1e-6, 0.0, 1e-6], np.linspace(-1e-3, 1e-3, 41)])
    rates, kappas = [], []
    for q3 in steps:
        q = LINE_Q0.copy()
        q[2] = q3
        solution = solver.solve(q, twist)
        assert solution.limits.active and solution.exact
        rates.append(solution.qdot)
        kappas.append(solution.limits.velocity_scale)
    rates = np.array(rates)
    assert np.abs(rates[0] - rates[1]).max() <= 20 * 1e-6
    assert np.abs(rates[2] - rates[1]).max() <= 20 * 1e-6
    scan = rates[3:]
    assert np.abs(np.diff(scan, axis=0)).max() <= 20 * (steps[4] - steps[3])
    assert max(kappas) < 1.0


def _run_with_velocity_limits(path, q0, speed, duration, dt):
    solver = srsik.SingularityConsistentSolver(IIWA14, elbow_sign=_branch(IIWA14, q0))
    run = PathFollower(solver, path, speed).run(q0, duration, dt, progress=False)
    peak = np.abs(run.qdot) / IIWA14.max_joint_rates
    assert peak.max() == pytest.approx(1.0, abs=1e-9)  # a velocity limit binds
    return run


def test_a_line_with_velocity_limits_binding_stays_on_the_path():
    """The straight flange line from LINE_Q0 along LINE_DIRECTION at 1 m/s: velocity limits
    bind (kappa down to 0.21) and q3 passes 0. With the largest-kappa vertex, whose
    self-motion jumps with the sign of q3, the RK4 run leaves the line by 6.8e-5 m at dt = 4 ms
    (first order in dt; derivation section 23)."""
    start = IIWA14.fk(LINE_Q0)
    end = start.copy()
    end[:3, 3] += 0.2 * LINE_DIRECTION
    run = _run_with_velocity_limits(StraightPath(start, end), LINE_Q0, 1.0, 0.24, 4e-3)
    assert np.abs(run.scale).min() < 0.3
    assert run.position_error.max() < 1e-7 and run.orientation_error.max() < 1e-7


def test_a_tangent_circle_with_velocity_limits_binding_stays_on_the_path():
    """A wrist circle tangent to the outer boundary (the report's second) on the iiwa 14 at
    0.6 m/s: velocity limits bind."""
    path, q0 = tangent_circle(
        IIWA14, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], tilt=0.6, angle_before=1.4,
        angle_after=1.4,
    )  # fmt: skip
    run = _run_with_velocity_limits(path, q0, 0.6, path.s_end / 0.6 + 0.25, 4e-3)
    assert np.abs(run.scale).min() < 0.9
    assert run.position_error.max() < 1e-7 and run.orientation_error.max() < 1e-7


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_the_outside_tolerance_is_the_policys(backend):
    """Measured angles with 1e-5 rad of noise at a limit: refused with the round-off default,
    accepted (as at the limit) with outside_tolerance=1e-4, on the SC solver and a baseline."""
    q = np.radians([10.0, 40.0, -20.0, -60.0, 30.0, 50.0, 10.0])
    q[4] = IIWA14.upper_limits[4] + 1e-5
    twist = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    noisy = srsik.LimitPolicy(outside_tolerance=1e-4)
    for make in (
        lambda policy: srsik.SingularityConsistentSolver(IIWA14, limits=policy, backend=backend),
        lambda policy: srsik.DampedLeastSquaresSolver(IIWA14, limits=policy, backend=backend),
    ):
        with pytest.raises(JointLimitError, match=r"joint 5 .*tolerance 1e-06 rad"):
            make(srsik.LimitPolicy()).solve(q, twist)
        solution = make(noisy).solve(q, twist)
        assert np.all(np.isfinite(solution.qdot)) and not solution.limits.recovering
        assert solution.qdot[4] <= 0.0  # nothing moves it further out
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="outside_tolerance"):
        srsik.LimitPolicy(outside_tolerance=-1.0)
