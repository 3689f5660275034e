"""The live drive (srsik.viewer.drive) checked by forward kinematics of the motion it commands,
the arm's Jacobian and the arm angle, with no browser."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model.arm_angle import arm_angle
from srsik.model.rotations import exp_so3, log_so3
from srsik.viewer import Drive, SolverStep, pose_twist, servo_step

START = np.radians([0, 30, 0, 60, 0, -60, 0])


@pytest.fixture(scope="module")
def arm():
    return srsik.SRSArm.kuka_iiwa14()


def _s4(arm: srsik.SRSArm, q: np.ndarray) -> float:
    return math.sin(arm.joint_signs[3] * q[3] + arm.joint_offsets[3])


def test_the_drive_reaches_a_dragged_target_pose(arm) -> None:
    target = arm.fk(np.radians([10, 20, 10, 80, 10, -40, 10]))
    drive = Drive(arm)
    drive.set_target(target)
    q = START.copy()
    for _ in range(400):
        q = drive.update(q)
    reached = arm.fk(q)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-6
    assert np.linalg.norm(log_so3(reached[:3, :3].T @ target[:3, :3])) < 1e-6


def test_pushing_the_target_out_of_reach_takes_the_arm_through_full_extension(arm) -> None:
    pose = arm.fk(START)
    out = pose[:3, 3] - arm.shoulder
    target = pose.copy()
    target[:3, 3] = arm.shoulder + 1.3 * arm.outer_reach * out / np.linalg.norm(out)
    drive = Drive(arm, dt=0.01, max_speed=0.3)
    drive.set_target(target)
    q, s4 = START.copy(), []
    for _ in range(300):
        q_next = drive.update(q)
        # Bounded joint motion per tick: the rates stay finite through S4 = 0.
        assert np.all(np.isfinite(q_next)) and np.abs(q_next - q).max() < 0.05
        q = q_next
        s4.append(_s4(arm, q))
    assert s4[0] < 0 < s4[-1]  # the elbow passed the boundary


def test_a_solver_step_moves_the_tcp_along_the_scaled_twist(arm) -> None:
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    step = SolverStep(solver, 1e-3)
    twist = np.array([0.05, -0.02, 0.1, 0.2, 0.0, -0.1])
    q_next = step(START, twist)
    solution = solver.solve(START, twist)
    achieved = arm.jacobian(START) @ ((q_next - START) / 1e-3)
    assert np.allclose(achieved, solution.scale * twist, atol=1e-10)
    # The TCP itself moves by about dt * twist (first order).
    moved = arm.fk(q_next)[:3, 3] - arm.fk(START)[:3, 3]
    assert np.allclose(moved, 1e-3 * solution.scale * twist[:3], atol=1e-6)


def test_the_arm_angle_slider_swivels_the_elbow_with_the_tcp_still(arm) -> None:
    drive = Drive(arm)
    assert drive.steers_arm_angle
    start = np.radians([10, 40, -20, 70, 10, -50, 30])
    pose = arm.fk(start)
    drive.set_target(pose)
    target = arm_angle(arm, start) + 0.5
    drive.set_arm_angle(target, arm.elbow_branch(start))
    q = start.copy()
    for _ in range(500):
        q = drive.update(q)
    assert arm_angle(arm, q) == pytest.approx(target, abs=1e-4)
    assert np.linalg.norm(arm.fk(q)[:3, 3] - pose[:3, 3]) < 1e-6


def test_a_streaming_servo_plugs_in_through_its_step(arm) -> None:
    calls = []

    class Result:
        def __init__(self, q_next: np.ndarray) -> None:
            self.q_next = q_next

    class FakeServo:
        def step(self, q, twist):
            calls.append((np.array(q), np.array(twist)))
            return Result(np.asarray(q) + 0.001)

    target = arm.fk(START)
    target[:3, 3] += [0.01, 0.0, 0.0]
    drive = Drive(arm, servo_step(FakeServo()), gain=2.0)
    drive.set_target(target)
    assert not drive.steers_arm_angle
    q_next = drive.update(START)
    assert np.allclose(q_next, START + 0.001)
    ((q_seen, twist_seen),) = calls
    assert np.array_equal(q_seen, START)
    assert np.allclose(twist_seen, [0.02, 0, 0, 0, 0, 0], atol=1e-12)
    with pytest.raises(InvalidParameterError, match="servo"):
        servo_step(object())


def test_a_servo_that_takes_an_arm_angle_rate_gets_the_slider(arm) -> None:
    seen = []

    class Result:
        q_next = START

    class FakeServo:
        def step(self, q, twist, *, arm_angle_rate=None):
            seen.append(arm_angle_rate)
            return Result()

    q = np.radians([10, 40, -20, 70, 10, -50, 30])
    drive = Drive(arm, servo_step(FakeServo()))
    assert drive.steers_arm_angle
    drive.set_arm_angle(arm_angle(arm, q) + 0.1, arm.elbow_branch(q))
    drive.update(q)
    assert seen == [pytest.approx(2.0 * 0.1)]  # arm_angle_feedback's gain 2 1/s


def _position_error(pose: np.ndarray, target: np.ndarray) -> float:
    return float(np.linalg.norm(target[:3, 3] - pose[:3, 3]))


def _rotation_error(pose: np.ndarray, target: np.ndarray) -> float:
    return float(np.linalg.norm(log_so3(pose[:3, :3].T @ target[:3, :3])))


def test_pose_twist_closes_the_error_at_the_gain_and_respects_the_caps() -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        current = np.eye(4)
        current[:3, :3] = exp_so3(rng.normal(size=3))
        current[:3, 3] = rng.normal(size=3)
        target = np.eye(4)
        target[:3, :3] = current[:3, :3] @ exp_so3(0.3 * rng.normal(size=3))
        target[:3, 3] = current[:3, 3] + 0.01 * rng.normal(size=3)
        twist = pose_twist(current, target, 2.0, math.inf, math.inf)
        h = 1e-6  # one small step along the twist shrinks both errors by (1 - gain h)
        moved = current.copy()
        moved[:3, 3] += h * twist[:3]
        moved[:3, :3] = exp_so3(h * twist[3:]) @ current[:3, :3]
        for errors in (_position_error, _rotation_error):
            before, after = errors(current, target), errors(moved, target)
            assert after == pytest.approx((1 - 2.0 * h) * before, rel=1e-6)
        capped = pose_twist(current, target, 1e3, 0.1, 0.2)
        assert np.linalg.norm(capped[:3]) == pytest.approx(0.1)
        assert np.linalg.norm(capped[3:]) == pytest.approx(0.2)


def test_bad_drive_arguments_are_refused_by_name(arm) -> None:
    with pytest.raises(InvalidParameterError, match="dt"):
        Drive(arm, dt=0.0)
    with pytest.raises(InvalidParameterError, match="step"):
        Drive(arm, step=3)
    with pytest.raises(InvalidParameterError, match="solver"):
        SolverStep(object(), 0.01)
    with pytest.raises(srsik.exceptions.InvalidInputError):
        Drive(arm).set_target(np.ones((4, 4)))
