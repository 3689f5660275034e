"""What the servo keeps between cycles: the command filter between device packets, a rejected
step leaving the state and the clock as they were, and the refusals and flags of its
construction and status (a positioning solver, NumPy scalar limits, a too-long period, a
non-singularity-consistent solver's direction, the solver's own scale)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik import ServoStatus
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.servo.status import OFF_DIRECTION

ARM = srsik.SRSArm.kuka_iiwa14()
DT = 0.001
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
TWIST = np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.0])


def sc(backend: str = "compiled", **options) -> srsik.SingularityConsistentSolver:
    return srsik.SingularityConsistentSolver(ARM, backend=backend, **options)


def twist_by_differences(q: np.ndarray, qdot: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """The flange twist [v; omega] (world) of the rates qdot at q, by central differences of
    forward kinematics (independent of the arm's Jacobian)."""
    plus, minus = ARM.fk(q + h * qdot), ARM.fk(q - h * qdot)
    v = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
    dr = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ ARM.fk(q)[:3, :3].T
    return np.concatenate([v, [dr[2, 1], dr[0, 2], dr[1, 0]]])


def angle(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return 2.0 * math.atan2(np.linalg.norm(a - b), np.linalg.norm(a + b))


# ------------------------------------------------------------------ the command filter
@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("every", [1, 11])  # a packet every cycle, or at about 90 Hz
def test_the_filter_reaches_the_command_between_device_packets(backend, every):
    """First order towards the raw command every cycle, whether a packet arrived or not:
    after k cycles the followed twist is the command times 1 - (1 - f)^k (f = 1 - exp(-dt /
    tau)), the same at 90 Hz packets as at 1 kHz."""
    tau = 0.02
    servo = srsik.Servo(sc(backend), DT, command_filter=tau, acceleration_limits=1000.0)
    q = Q0.copy()
    for k in range(200):
        step = servo.step(q, TWIST if k % every == 0 else None)
        q = step.q_next.copy()
    expected = 0.05 * (1.0 - math.exp(-200 * DT / tau))
    assert step.twist[1] == pytest.approx(expected, rel=1e-9)


# ------------------------------------------------------------------ a rejected step
@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_rejected_twist_leaves_the_servo_as_it_was(backend, bad):
    """A non-finite twist is refused by name; the next good cycle is the one the servo would
    have run without it (same rates, same clock), the filter on."""
    servos = [srsik.Servo(sc(backend), DT, command_filter=0.02) for _ in range(2)]
    q = Q0.copy()
    for _ in range(50):
        steps = [servo.step(q, TWIST) for servo in servos]
        q = steps[0].q_next.copy()
    with pytest.raises(InvalidInputError, match="twist"):
        servos[1].step(q, np.r_[bad, TWIST[1:]])
    assert servos[1].time == servos[0].time
    for _ in range(3):
        steps = [servo.step(q, TWIST) for servo in servos]
        assert steps[1].status == steps[0].status
        np.testing.assert_array_equal(steps[1].qdot, steps[0].qdot)
        np.testing.assert_array_equal(steps[1].twist, steps[0].twist)
        q = steps[0].q_next.copy()
    assert servos[1].time == servos[0].time == pytest.approx(52 * DT)


def test_a_refused_arm_angle_rate_or_time_does_not_advance_the_clock():
    servo = srsik.Servo(srsik.DampedLeastSquaresSolver(ARM), DT)
    servo.step(Q0, TWIST, now=1.0)
    with pytest.raises(InvalidParameterError, match="arm_angle_rate"):
        servo.step(Q0, TWIST, arm_angle_rate=0.1)
    with pytest.raises(InvalidParameterError, match="now"):
        servo.step(Q0, TWIST, now=0.5)
    assert servo.time == 1.0
    servo.step(Q0, None)
    assert servo.time == pytest.approx(1.0 + DT)


# ------------------------------------------------------------------ construction
def test_a_positioning_solver_is_refused_by_name():
    for solver in (
        srsik.PositioningSolver(ARM),
        srsik.PseudoinverseSolver(ARM, subchain="positioning"),
    ):
        with pytest.raises(InvalidParameterError, match="solver"):
            srsik.Servo(solver, DT)


@pytest.mark.parametrize("value", [np.float32(1.0), np.float64(1.0), np.int64(1), np.array(1.0)])
def test_numpy_scalar_limits_are_broadcast(value):
    servo = srsik.Servo(sc(), DT, velocity_limits=value, acceleration_limits=value)
    np.testing.assert_array_equal(servo.velocity_limits, np.ones(7))
    np.testing.assert_array_equal(servo.acceleration_limits, np.ones(7))


def test_a_long_period_names_the_product_with_the_gain():
    with pytest.raises(InvalidParameterError, match=r"hold_gain \* dt must be <= 1 \(dt = 1 s\)"):
        srsik.Servo(sc(), 1.0)
    assert srsik.Servo(sc(), 1.0, hold_gain=1.0).hold_gain == 1.0


def test_the_hold_margin_may_be_a_right_angle():
    assert srsik.Servo(sc(), DT, hold_margin=0.5 * math.pi).hold_margin == 0.5 * math.pi
    with pytest.raises(InvalidParameterError, match="hold_margin"):
        srsik.Servo(sc(), DT, hold_margin=0.5 * math.pi + 1e-9)


# ------------------------------------------------------------------ the direction flags
@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_dls_servo_reports_its_direction_from_the_motion(backend):
    """The DLS solver is not along the command near full extension: every moving cycle has
    SOLVER_INEXACT and a directional_error equal to the angle between the motion (forward
    kinematics differences) and the command; cycles without it are along the command."""
    servo = srsik.Servo(srsik.DampedLeastSquaresSolver(ARM, damping=0.05, backend=backend), DT)
    q, worst, flagged = Q0.copy(), 0.0, 0
    for _ in range(1500):
        d = ARM.wrist_center(q) - ARM.shoulder
        twist = np.r_[0.15 * d / np.linalg.norm(d), 0.0, 0.0, 0.0]
        step = servo.step(q, twist)
        motion = twist_by_differences(q, step.qdot)
        if step.scale > 0.0 and np.linalg.norm(motion) > 1e-2:  # m/s: differences accurate
            measured = angle(motion, twist)
            if ServoStatus.SOLVER_INEXACT in step.status:
                flagged += 1
                assert step.directional_error == pytest.approx(measured, abs=1e-7)
            else:
                assert measured < 1e-6
            worst = max(worst, measured)
        q = step.q_next.copy()
    assert worst > 0.1 and flagged > 500
    assert ServoStatus.SOLVER_INEXACT in OFF_DIRECTION


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_the_solver_scale_below_one_is_flagged_and_ok_at_rest_is_scale_zero(backend):
    """SOLVER_SCALED exactly where the solver's own scale (SC region, its limits) is below 1;
    at rest after a zero twist the status is OK with scale 0 and zero rates."""
    solver = sc(backend)
    servo = srsik.Servo(solver, DT)
    q = Q0.copy()
    for k in range(2500):
        d = ARM.wrist_center(q) - ARM.shoulder
        twist = np.r_[0.2 * d / np.linalg.norm(d), 0.0, 0.0, 0.0]
        own = abs(solver.solve(q, twist).scale)
        step = servo.step(q, twist)
        assert (ServoStatus.SOLVER_SCALED in step.status) == (own < 1.0 - 1e-9), k
        q = step.q_next.copy()
    assert ServoStatus.SOLVER_SCALED in step.status  # held: joint 4's speed limits the solver
    for _ in range(400):
        step = servo.step(q, np.zeros(6))
        q = step.q_next.copy()
    assert step.status == ServoStatus.OK and step.scale == 0.0 and not step.qdot.any()
