"""The servo's options and refusals: the tool frame and a reference point (checked by finite
differences of forward kinematics), the DLS baseline, the arm-angle rate, the reflect and
pass boundary rules, reset, and every bad input raising an SrsikError that names it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik import ServoStatus
from srsik.exceptions import InvalidInputError, InvalidParameterError, SrsikError

ARM = srsik.SRSArm.kuka_iiwa14()
DT = 0.001
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])


def sc(backend: str = "compiled", **options) -> srsik.SingularityConsistentSolver:
    return srsik.SingularityConsistentSolver(ARM, backend=backend, **options)


def point_velocity(q: np.ndarray, qdot: np.ndarray, point: np.ndarray, h: float = 1e-6):
    """Velocity of the TCP-frame point and the angular velocity, both in the TCP frame, by
    central differences of forward kinematics along qdot."""
    plus, minus = ARM.fk(q + h * qdot), ARM.fk(q - h * qdot)
    p = lambda pose: pose[:3, :3] @ point + pose[:3, 3]  # noqa: E731
    rotation = ARM.fk(q)[:3, :3]
    v = (p(plus) - p(minus)) / (2 * h)
    dr = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ rotation.T
    omega = np.array([dr[2, 1], dr[0, 2], dr[1, 0]])
    return rotation.T @ v, rotation.T @ omega


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_tool_frame_command_of_an_offset_point_moves_that_point(backend):
    point = np.array([0.02, -0.05, 0.15])
    servo = srsik.Servo(sc(backend), DT, frame="tool", reference_point=point)
    twist = np.array([0.05, 0.02, -0.03, 0.2, -0.1, 0.3])
    q = Q0.copy()
    for _ in range(300):
        step = servo.step(q, twist)
        q = step.q_next.copy()
    v, omega = point_velocity(q - DT * step.qdot, step.qdot, point)
    assert step.scale > 0.5
    np.testing.assert_allclose(np.concatenate([v, omega]), step.scale * twist, atol=1e-8)


def test_the_dls_baseline_runs_inside_the_limits():
    servo = srsik.Servo(srsik.DampedLeastSquaresSolver(ARM), DT)
    q, rates = Q0.copy(), []
    for _ in range(1500):
        d = ARM.wrist_center(q) - ARM.shoulder
        step = servo.step(q, np.concatenate([0.3 * d / np.linalg.norm(d), np.zeros(3)]))
        rates.append(step.qdot.copy())
        q = step.q_next.copy()
    rates = np.array(rates)
    assert np.all(np.abs(rates) <= servo.velocity_limits * (1 + 1e-9))
    change = np.abs(np.diff(np.vstack([np.zeros(7), rates]), axis=0)) / DT
    assert np.all(change <= servo.acceleration_limits * (1 + 1e-9) + 1e-9)
    assert np.all(q <= ARM.upper_limits) and np.all(q >= ARM.lower_limits)


def test_an_arm_angle_rate_turns_the_elbow_with_the_flange_still():
    servo = srsik.Servo(sc(), DT)
    q, psi0 = Q0.copy(), srsik.arm_angle(ARM, Q0)
    for _ in range(400):
        step = servo.step(q, np.zeros(6), arm_angle_rate=0.3)
        q = step.q_next.copy()
    assert srsik.arm_angle(ARM, q) - psi0 > 0.3 * 0.25  # after the ramp, most of 0.3 rad/s
    # the flange does not move: J qdot = 0 (the Euler steps along the curved self-motion
    # leave a drift of second order in dt)
    assert np.linalg.norm(ARM.jacobian(q - DT * step.qdot) @ step.qdot) < 1e-9
    np.testing.assert_allclose(ARM.fk(q)[:3, 3], ARM.fk(Q0)[:3, 3], atol=1e-4)
    # then a translation holding the arm angle: the swivel brakes (REDIRECTING), then the
    # flange moves with psi held
    statuses = []
    for _ in range(300):
        step = servo.step(q, np.array([0.05, 0, 0, 0, 0, 0]), arm_angle_rate=0.0)
        statuses.append(step.status)
        q_before, q = q, step.q_next.copy()
    assert ServoStatus.REDIRECTING in statuses[0] and step.scale > 0.9
    assert abs(srsik.arm_angle_jacobian(ARM, q_before) @ step.qdot) < 1e-9


def _push(boundary: str, steps: int) -> tuple[list, np.ndarray]:
    servo = srsik.Servo(sc(), DT, boundary=boundary)
    q, out = Q0.copy(), []
    for _ in range(steps):
        d = ARM.wrist_center(q) - ARM.shoulder
        step = servo.step(q, np.concatenate([0.2 * d / np.linalg.norm(d), np.zeros(3)]))
        out.append((step.scale, step.abs_s4, q[3]))
        q = step.q_next.copy()
    return out, q


def test_reflect_crosses_full_extension_and_reflects_the_motion():
    rows, _ = _push("reflect", 2500)
    q4 = np.array([r[2] for r in rows])
    assert q4.min() < 0.0 < q4.max()  # the elbow passed S4 = 0
    assert min(r[0] for r in rows) < 0.0  # b < 0 past it: moving against the command


def test_pass_switches_the_followed_branch_at_the_crossing():
    rows, _ = _push("pass", 2500)
    q4 = np.array([r[2] for r in rows])
    assert q4.max() > 0.0  # onto the other branch
    scales = np.array([r[0] for r in rows])
    assert np.all(scales[q4 > 0.01] >= 0.0)  # followed forwards there


def test_reset_starts_from_rest_and_forgets_the_command():
    servo = srsik.Servo(sc(), DT)
    twist = np.array([0.0, 0.2, 0.0, 0.0, 0.0, 0.0])
    q = Q0.copy()
    for _ in range(100):
        q = servo.step(q, twist).q_next.copy()
    servo.reset()
    assert not servo.qdot.any() and servo.time == 0.0
    assert ServoStatus.COMMAND_TIMEOUT in servo.step(q, None).status
    first = servo.step(q, twist)
    assert ServoStatus.ACCELERATING in first.status
    assert np.all(np.abs(first.qdot) <= servo.acceleration_limits * DT * (1 + 1e-9))


def test_a_step_is_read_only():
    step = srsik.Servo(sc(), DT).step(Q0, np.array([0.0, 0.1, 0, 0, 0, 0]))
    with pytest.raises(ValueError):
        step.qdot[0] = 1.0
    assert "ServoStep(" in repr(step)


BAD_SERVO = [
    ({"dt": 0.0}, "dt"),
    ({"dt": -1e-3}, "dt"),
    ({"dt": math.nan}, "dt"),
    ({"acceleration_limits": -1.0}, "acceleration_limits"),
    ({"acceleration_limits": [1.0] * 6}, "acceleration_limits"),
    ({"acceleration_limits": [1.0] * 6 + [0.0]}, "acceleration_limits"),
    ({"timeout": -0.1}, "timeout"),
    ({"frame": "base"}, "frame"),
    ({"boundary": "stop"}, "boundary"),
    ({"reference_point": [0.0, 1.0]}, "reference_point"),
    ({"hold_margin": 0.0}, "hold_margin"),
    ({"hold_gain": 2000.0}, "hold_gain"),
    ({"velocity_scale": 0.0}, "velocity_scale"),
    ({"velocity_scale": 1.5}, "velocity_scale"),
    ({"velocity_limits": [1.0] * 6 + [-1.0]}, "velocity_limits"),
    ({"position_margin": -0.1}, "position_margin"),
]


@pytest.mark.parametrize(("options", "name"), BAD_SERVO)
def test_bad_servo_parameters_raise_named_errors(options, name):
    options = {"dt": DT, **options}
    with pytest.raises(SrsikError) as error:
        srsik.Servo(sc(), **options)
    assert getattr(error.value, "parameter", getattr(error.value, "argument", None)) == name


def test_a_servo_without_velocity_limits_or_a_solver_is_refused():
    with pytest.raises(InvalidParameterError, match="velocity_limits"):
        srsik.Servo(srsik.SingularityConsistentSolver(srsik.SRSArm.paper()), DT)
    srsik.Servo(srsik.SingularityConsistentSolver(srsik.SRSArm.paper()), DT, velocity_limits=2.0)
    with pytest.raises(InvalidParameterError, match="solver"):
        srsik.Servo(object(), DT)
    with pytest.raises(InvalidParameterError, match="boundary"):
        srsik.Servo(sc(elbow_sign=1), DT, boundary="pass")


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize(
    ("q", "twist", "name"),
    [
        (Q0, [math.nan, 0, 0, 0, 0, 0], "twist"),
        (Q0, np.array([0, 0, 0, math.inf, 0, 0]), "twist"),
        (Q0, np.zeros(5), "twist"),
        (Q0, ["a"] * 6, "twist"),
        (Q0[:6], np.zeros(6), "q"),
        (np.full(7, math.nan), np.ones(6), "q"),
        (np.full(7, math.nan), np.zeros(6), "q"),
    ],
)
def test_bad_step_inputs_raise_named_errors(backend, q, twist, name):
    servo = srsik.Servo(sc(backend), DT)
    with pytest.raises(InvalidInputError) as error:
        servo.step(q, twist)
    assert error.value.argument == name
    assert servo.step(Q0, None).status == ServoStatus.COMMAND_TIMEOUT  # nothing was kept


def test_bad_step_options_raise_named_errors():
    servo = srsik.Servo(sc(), DT)
    servo.step(Q0, np.zeros(6), now=1.0)
    with pytest.raises(InvalidParameterError, match="now"):
        servo.step(Q0, np.zeros(6), now=0.5)
    with pytest.raises(InvalidParameterError, match="arm_angle_rate"):
        servo.step(Q0, np.zeros(6), arm_angle_rate=math.nan)
    dls = srsik.Servo(srsik.DampedLeastSquaresSolver(ARM), DT)
    with pytest.raises(InvalidParameterError, match="arm_angle_rate"):
        dls.step(Q0, np.zeros(6), arm_angle_rate=0.1)


def test_the_command_filter_follows_a_noisy_device_with_the_filtered_direction_exact():
    rng = np.random.default_rng(4)
    base = np.array([0.05, 0.1, -0.05, 0.1, 0.0, 0.2])
    noisy = base + rng.normal(0.0, 0.01, (1500, 6))
    braking = {}
    for tau in (0.0, 0.05):
        servo = srsik.Servo(sc(), DT, command_filter=tau)
        q, count, worst = Q0.copy(), 0, 0.0
        for twist in noisy:
            step = servo.step(q, twist)
            count += ServoStatus.REDIRECTING in step.status
            if step.scale != 0.0:
                wanted = step.scale * step.twist
                error = np.linalg.norm(ARM.jacobian(q) @ step.qdot - wanted)
                worst = max(worst, error / np.linalg.norm(wanted))
            q = step.q_next.copy()
        braking[tau] = count
        assert worst < 1e-9
    assert braking[0.0] > 100 and braking[0.05] == 0
