"""SingularityConsistentSolver.solve(..., arm_angle_rate=...): the arm angle's rate achieved
with the self-motion while the flange moves with scale * twist (docs/derivation.md, section
"The arm angle at the velocity level"). The evidence for psi's rate is the central difference
of srsik.model.arm_angle along the returned rates; for the flange, J(q) qdot."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import srsik
from conftest import MAPPED, _rigid
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.model import arm_angle, arm_angle_feedback
from srsik.model.arm_angle import reference_plane_sine
from srsik.paths.commands import CommandSample
from srsik.solvers.singularity_consistent import (
    ARM_ANGLE_AXIS_FADE,
    SingularityConsistentSolver,
)

BACKENDS = ("compiled", "numpy")
ARMS = {
    "paper": srsik.SRSArm.paper(),
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    "iiwa7": srsik.SRSArm.kuka_iiwa7(),
    "med7": srsik.SRSArm.kuka_med7(),
    "lwr4": srsik.SRSArm.kuka_lwr4(),
    "mapped_with_tool": MAPPED.with_tool(_rigid(0.4, [0.3, -1.0, 0.2], [0.02, -0.03, 0.11])),
}
H = 1e-6


def _psi_rate(arm: srsik.SRSArm, q: np.ndarray, qdot: np.ndarray) -> float:
    """d psi / dt of the rates qdot at q by central differences of the arm angle."""
    change = arm_angle(arm, q + H * qdot) - arm_angle(arm, q - H * qdot)
    return math.remainder(change, 2.0 * math.pi) / (2 * H)


def _model_to_robot(arm: srsik.SRSArm, model: np.ndarray) -> np.ndarray:
    return (model - np.array(arm.joint_offsets)) / np.array(arm.joint_signs)


def _generic(arm: srsik.SRSArm, rng: np.random.Generator) -> np.ndarray:
    """Robot angles of a model configuration well away from the sets where psi or its control
    is ill-conditioned: |S2|, |S4|, |S6| >= 0.3 and the wrist centre >= 0.3 rad off the joint-1
    axis (at S2 = 0 or S6 = 0 the self-motion no longer swivels the arm)."""
    while True:
        model = rng.uniform(-math.pi, math.pi, 7)
        if min(abs(math.sin(model[joint])) for joint in (1, 3, 5)) < 0.3:
            continue
        q = _model_to_robot(arm, model)
        wrist = arm.vector_to_model(arm.wrist_center(q) - arm.shoulder)
        if math.hypot(wrist[0], wrist[1]) >= math.sin(0.3) * np.linalg.norm(wrist):
            return q


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", list(ARMS))
def test_requested_rate_is_achieved_with_the_flange_exact(name: str, backend: str) -> None:
    arm = ARMS[name]
    # A bound the self-motion never reaches here (the flange's own psi rate needs up to ~5 rad/s
    # of self-motion at these configurations; the default 2 rad/s bound is tested below).
    solver = SingularityConsistentSolver(
        arm, limits=None, backend=backend, arm_angle_self_motion_speed=20.0
    )
    rng = np.random.default_rng(len(name))
    for _ in range(25):
        q = _generic(arm, rng)
        twist = np.concatenate([rng.normal(scale=0.05, size=3), rng.normal(scale=0.1, size=3)])
        rate = float(rng.uniform(-0.5, 0.5))
        solver.start(q)
        solution = solver.solve(q, twist, arm_angle_rate=rate)
        assert solution.arm_angle_rate == pytest.approx(rate, abs=1e-12)
        assert _psi_rate(arm, q, solution.qdot) == pytest.approx(rate, abs=1e-7)
        assert solution.exact
        np.testing.assert_allclose(
            arm.jacobian(q) @ solution.qdot, solution.scale * twist, atol=1e-12
        )


@pytest.mark.parametrize("name", ["iiwa14", "mapped_with_tool"])
def test_backends_agree_also_with_the_limits_binding(name: str) -> None:
    arm = ARMS[name]
    if arm.position_limits is None:
        arm = dataclasses.replace(
            arm, position_limits=((-2.5, 2.5),) * 7, velocity_limits=(1.2,) * 7
        )
    compiled = SingularityConsistentSolver(arm, backend="compiled")
    reference = SingularityConsistentSolver(arm, backend="numpy")
    rng = np.random.default_rng(4)
    for k in range(40):
        q = _generic(arm, rng)
        lower, upper = arm.lower_limits, arm.upper_limits
        assert lower is not None and upper is not None
        q = np.clip(q, lower + 0.02, upper - 0.02)
        speed = 0.05 if k % 2 else 1.5  # every other command fast enough for kappa < 1
        twist = np.concatenate([rng.normal(scale=speed, size=3), rng.normal(scale=speed, size=3)])
        rate = float(rng.uniform(-1.0, 1.0))
        results = []
        for solver in (compiled, reference):
            solver.start(q)
            try:
                results.append(solver.solve(q, twist, arm_angle_rate=rate))
            except InvalidInputError:  # psi undefined at a clipped configuration: both refuse
                results.append(None)
        if results[0] is None or results[1] is None:
            assert results[0] is None and results[1] is None
            continue
        first, second = results
        np.testing.assert_allclose(first.qdot, second.qdot, atol=1e-12)
        assert first.scale == pytest.approx(second.scale, abs=1e-12)
        assert first.arm_angle_rate == pytest.approx(second.arm_angle_rate, abs=1e-12)


def _iiwa_arm() -> srsik.SRSArm:
    return ARMS["iiwa14"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_rate_is_not_scaled_by_the_sc_factor(backend: str) -> None:
    """Inside the SC region the flange moves with b * twist, b < 1, while psi moves at the
    requested rate itself (a self-motion is not part of the flange command)."""
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, limits=None, backend=backend)
    q = np.array([0.4, 0.9, -0.3, 0.05, 0.4, -0.6, 0.2])
    twist = np.array([0.05, 0.02, -0.04, 0.1, -0.1, 0.2])
    solver.start(q)
    solution = solver.solve(q, twist, arm_angle_rate=0.3)
    assert 0.0 < solution.scale < 0.5
    assert _psi_rate(arm, q, solution.qdot) == pytest.approx(0.3, abs=1e-6)
    np.testing.assert_allclose(arm.jacobian(q) @ solution.qdot, solution.scale * twist, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_path_factor_rule_follows_its_twist_with_the_requested_rate(backend: str) -> None:
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, rule="path_factor", limits=None, backend=backend)
    q = np.array([0.4, 0.9, -0.3, 0.02, 0.4, -0.6, 0.2])
    twist = np.array([0.05, 0.02, -0.04, 0.1, -0.1, 0.2])
    solution = solver.solve(q, twist, radial_velocity_over_s4=0.3, arm_angle_rate=0.2)
    assert solution.arm_angle_rate == pytest.approx(0.2, abs=1e-12)
    assert _psi_rate(arm, q, solution.qdot) == pytest.approx(0.2, abs=1e-6)
    np.testing.assert_allclose(arm.jacobian(q) @ solution.qdot, solution.command, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_near_the_straight_elbow_the_rate_is_achieved_with_bounded_rates(backend: str) -> None:
    """psi has one-sided limits at S4 = 0, so its rate stays controllable as the elbow
    straightens: the requested rate is met and the joint rates stay bounded."""
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, limits=None, backend=backend)
    twist = np.array([0.1, -0.05, 0.08, 0.0, 0.2, -0.1])
    largest = 0.0
    for s4 in (1e-2, 1e-4, 1e-6):
        q = np.array([0.4, 0.9, -0.3, math.asin(s4), 0.4, -0.6, 0.2])
        solver.start(q)
        solution = solver.solve(q, twist, arm_angle_rate=-0.4)
        assert solution.arm_angle_rate == pytest.approx(-0.4, abs=1e-12)
        if s4 >= 1e-2:  # the differences of psi lose accuracy as eps / S4
            assert _psi_rate(arm, q, solution.qdot) == pytest.approx(-0.4, abs=1e-6)
        np.testing.assert_allclose(
            arm.jacobian(q) @ solution.qdot, solution.scale * twist, atol=1e-12
        )
        largest = max(largest, float(np.abs(solution.qdot).max()))
    assert largest < 2.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_at_the_straight_elbow_psi_is_undefined_and_refused(backend: str) -> None:
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, backend=backend)
    q = np.array([0.4, 0.9, -0.3, 0.0, 0.4, -0.6, 0.2])
    with pytest.raises(InvalidInputError) as caught:
        solver.solve(q, np.zeros(6), arm_angle_rate=0.1)
    assert caught.value.argument == "q"
    assert "arm angle is undefined" in str(caught.value)
    solver.solve(q, np.zeros(6))  # without an arm-angle rate the solver works there


@pytest.mark.parametrize("backend", BACKENDS)
def test_near_the_shoulder_singularity_the_self_motion_fades(backend: str) -> None:
    """At S2 -> 0 the self-motion no longer swivels the arm (J_psi . n = r_s S2 ... -> 0): its
    speed fades with the gain (the bounded reciprocal below ARM_ANGLE_SWIVEL_THRESHOLD) rather
    than running at arm_angle_self_motion_speed for nothing, and the reported rate is the
    smaller one achieved, measured by the differences."""
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(
        arm, limits=None, backend=backend, arm_angle_self_motion_speed=1.5
    )
    q = np.array([0.4, 1e-4, -0.3, 1.0, 0.4, -0.6, 0.2])
    solution = solver.solve(q, np.zeros(6), arm_angle_rate=0.5)
    speed = float(np.linalg.norm(solution.qdot))  # pure self-motion
    assert 0.0 < speed < 0.05
    assert 0.0 < solution.arm_angle_rate < 1e-4
    assert _psi_rate(arm, q, solution.qdot) == pytest.approx(solution.arm_angle_rate, abs=1e-7)
    np.testing.assert_allclose(arm.jacobian(q) @ solution.qdot, 0.0, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_velocity_limits_slow_the_rate_with_the_flange_and_report_it(backend: str) -> None:
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, backend=backend)
    q = np.array([0.4, 0.9, -0.3, 1.1, 0.4, -0.6, 0.2])
    twist = np.array([1.5, -1.0, 0.8, 1.0, 2.0, -1.5])  # far beyond the joints' speeds
    solution = solver.solve(q, twist, arm_angle_rate=0.5)
    assert solution.limits.velocity_scale < 0.5
    achieved = _psi_rate(arm, q, solution.qdot)
    assert solution.arm_angle_rate == pytest.approx(achieved, abs=1e-7)
    assert abs(achieved - 0.5) > 0.1  # slowed with the whole motion: not the request
    speeds = arm.max_joint_rates
    assert speeds is not None and np.all(np.abs(solution.qdot) <= speeds * (1 + 1e-12))
    np.testing.assert_allclose(arm.jacobian(q) @ solution.qdot, solution.scale * twist, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_position_limits_win_over_the_requested_rate(backend: str) -> None:
    """Joint 3 just inside its upper limit may approach it only at position_gain times the
    distance left: of the two opposite requests, the one whose self-motion drives joint 3
    into the limit is not met, and the report says what the rates do."""
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, backend=backend)
    upper = arm.upper_limits
    assert upper is not None
    q = np.array([0.4, 0.9, upper[2] - 1e-4, 1.1, 0.4, -0.6, 0.2])
    reports = []
    for rate in (0.5, -0.5):
        solution = solver.solve(q, np.zeros(6), arm_angle_rate=rate)
        assert solution.qdot[2] <= 10.0 * (upper[2] - q[2]) * (1 + 1e-12)
        assert solution.arm_angle_rate == pytest.approx(_psi_rate(arm, q, solution.qdot), abs=1e-7)
        reports.append(solution.arm_angle_rate)
    met = [abs(report - rate) < 1e-9 for report, rate in zip(reports, (0.5, -0.5), strict=True)]
    assert sorted(met) == [False, True]


def _rk4_hold(backend: str, mode: str) -> tuple[float, float]:
    """The flange moves along a line at 0.1 m/s for 1.5 s (RK4, dt = 5 ms) with psi held by
    ``mode``: "rate" (arm_angle_rate = 0), "feedback" (arm_angle_feedback to psi(0), gain 5 /s)
    or "none" (no request: the default limit avoidance swivels the elbow). Returns the largest
    |psi - psi(0)| and the flange's largest distance from the line."""
    arm = _iiwa_arm()
    solver = SingularityConsistentSolver(arm, backend=backend)
    q = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.2])
    solver.start(q)
    target, elbow = arm_angle(arm, q), arm.elbow_branch(q)
    start = arm.fk(q)[:3, 3]
    direction = np.array([0.6, -0.48, 0.64])
    twist = np.concatenate([0.1 * direction, np.zeros(3)])

    def rates(q: np.ndarray) -> np.ndarray:
        if mode == "none":
            return solver.solve(q, twist).qdot
        rate = (
            arm_angle_feedback(arm, q, target, 5.0, target_elbow=elbow)
            if mode == "feedback"
            else 0.0
        )
        return solver.solve(q, twist, arm_angle_rate=rate).qdot

    dt, drift, off_line = 0.005, 0.0, 0.0
    for _ in range(300):
        k1 = rates(q)
        k2 = rates(q + 0.5 * dt * k1)
        k3 = rates(q + 0.5 * dt * k2)
        k4 = rates(q + dt * k3)
        q = q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        drift = max(drift, abs(math.remainder(arm_angle(arm, q) - target, 2 * math.pi)))
        moved = arm.fk(q)[:3, 3] - start
        off_line = max(off_line, float(np.linalg.norm(moved - (moved @ direction) * direction)))
    assert float((arm.fk(q)[:3, 3] - start) @ direction) == pytest.approx(0.15, abs=1e-6)
    return drift, off_line


@pytest.mark.parametrize("backend", BACKENDS)
def test_rk4_holds_psi_while_the_flange_moves(backend: str) -> None:
    """Measured: drift 4e-13 rad (rate 0) and 2e-11 rad (feedback), the flange within 4e-13 m
    of its line; without a request the same motion swivels psi by 0.39 rad."""
    drift, off_line = _rk4_hold(backend, "rate")
    assert drift < 1e-10 and off_line < 1e-10
    drift, off_line = _rk4_hold(backend, "feedback")
    assert drift < 1e-9 and off_line < 1e-10
    drift, off_line = _rk4_hold(backend, "none")
    assert drift > 0.1 and off_line < 1e-10


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("rate", [math.nan, math.inf, -math.inf, "0.1", True, [0.1]])
def test_bad_arm_angle_rate_is_refused(backend: str, rate: object) -> None:
    solver = SingularityConsistentSolver(_iiwa_arm(), backend=backend)
    q = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.2])
    with pytest.raises(InvalidParameterError) as caught:
        solver.solve(q, np.zeros(6), arm_angle_rate=rate)  # type: ignore[arg-type]
    assert caught.value.parameter == "arm_angle_rate"


@pytest.mark.parametrize("backend", BACKENDS)
def test_arm_angle_rate_and_self_motion_rate_are_exclusive(backend: str) -> None:
    solver = SingularityConsistentSolver(_iiwa_arm(), backend=backend)
    q = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.2])
    with pytest.raises(InvalidParameterError) as caught:
        solver.solve(q, np.zeros(6), arm_angle_rate=0.1, self_motion_rate=0.2)
    assert caught.value.parameter == "arm_angle_rate"
    # A zero self-motion rate is the default, accepted; without a request the report is None.
    assert solver.solve(q, np.zeros(6), arm_angle_rate=0.1, self_motion_rate=0.0).arm_angle_rate
    assert solver.solve(q, np.zeros(6)).arm_angle_rate is None


@pytest.mark.parametrize("speed", [0.0, -1.0, math.nan, "2"])
def test_bad_self_motion_bound_is_refused(speed: object) -> None:
    with pytest.raises(InvalidParameterError) as caught:
        SingularityConsistentSolver(_iiwa_arm(), arm_angle_self_motion_speed=speed)  # type: ignore[arg-type]
    assert caught.value.parameter == "arm_angle_self_motion_speed"


def _elbow_travel(arm, trajectory) -> float:
    """Length of the elbow centre's path, m."""
    points = np.array([arm.elbow(q) for q in trajectory.q])
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _held_run(arm, q0, twist, target, elbow, duration):
    """simulate with the flange twist and the hold of psi at ``target`` (taken on ``elbow``)."""

    def command(t, q):
        rate = arm_angle_feedback(arm, q, target, 5.0, target_elbow=elbow)
        return CommandSample(twist, arm_angle_rate=rate)

    solver = SingularityConsistentSolver(arm)
    return srsik.simulate(solver, q0, command, duration, 2e-3, progress=False)


def test_near_the_joint_1_axis_line_an_arm_angle_request_fades_out() -> None:
    """With the wrist centre near the joint-1 axis line the reference plane, and so psi, turns
    with any motion: below ARM_ANGLE_AXIS_FADE's lower sine the request applies no self-motion
    (the rates are the plain ones), and a hold of psi while the wrist passes 7.5 mm from the
    line moves the elbow no more than the motion without it (it swept 0.37 m when psi was
    held there)."""
    arm = _iiwa_arm()

    def across(q2: float) -> float:  # the wrist centre's offset from the axis, in one plane
        wrist = arm.wrist_center(np.array([0.3, q2, 0.0, -1.2, 0.1, 0.8, 0.0]))
        return wrist[0] * math.cos(0.3) + wrist[1] * math.sin(0.3)

    on_axis = brentq(across, -1.5, 1.5)
    near = np.array([0.3, on_axis + 0.01, 0.0, -1.2, 0.1, 0.8, 0.0])
    assert reference_plane_sine(arm, near) < ARM_ANGLE_AXIS_FADE[0]
    for backend in BACKENDS:
        held = SingularityConsistentSolver(arm, limits=None, backend=backend)
        twist = np.array([0.02, 0.01, 0.0, 0.0, 0.0, 0.05])
        plain = held.solve(near, twist).qdot
        np.testing.assert_allclose(held.solve(near, twist, arm_angle_rate=0.5).qdot, plain)
    q0 = np.array([0.3, on_axis + 0.05, 0.02, -1.2, 0.1, 0.8, 0.0])
    twist = arm.jacobian(q0) @ np.array([0.0, -0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    free = srsik.simulate(SingularityConsistentSolver(arm), q0, lambda t, q: twist, 2.0, 2e-3)
    held = _held_run(arm, q0, twist, arm_angle(arm, q0), arm.elbow_branch(q0), 2.0)
    assert free.completed and held.completed
    assert _elbow_travel(arm, held) <= 1.05 * _elbow_travel(arm, free)


def test_a_hold_through_an_elbow_passage_keeps_the_elbow_plane() -> None:
    """A radial flange motion straightens the elbow and bends it the other way (q4 changes
    sign): psi jumps by pi, and the hold, told the branch its target was taken on, holds
    target + pi after the passage: the elbow travels as without the hold (with an unadjusted
    target it swung half a turn, 0.59 m against 0.32 m)."""
    arm = _iiwa_arm()
    q0 = np.array([0.3, 0.7, 0.4, -0.25, 0.3, 0.8, 0.2])
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    wrist = arm.wrist_center(q0)
    twist = np.concatenate([0.1 * (wrist - shoulder) / np.linalg.norm(wrist - shoulder), [0] * 3])
    free = srsik.simulate(SingularityConsistentSolver(arm), q0, lambda t, q: twist, 2.0, 2e-3)
    psi0 = arm_angle(arm, q0)
    held = _held_run(arm, q0, twist, psi0, arm.elbow_branch(q0), 2.0)
    assert np.sign(held.q[-1, 3]) != np.sign(held.q[0, 3])  # the elbow passed
    assert _elbow_travel(arm, held) <= 1.02 * _elbow_travel(arm, free)
    after = arm_angle(arm, held.q[-1])
    assert abs(math.remainder(after - (psi0 + math.pi), 2 * math.pi)) < 0.05
