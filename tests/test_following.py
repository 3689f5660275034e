"""srsik.following: the closed-loop path follower on straight lines, arcs and user paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.experiments import boundary_contacts
from srsik.following import ArcPath, CallablePath, PathFollower, StraightPath, pose_error
from srsik.rotations import exp_so3, log_so3

ARM = srsik.SRSArm.paper()
Q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])  # experiment A's start
START = ARM.fk(Q0)


def _experiment_a_line() -> CallablePath:
    """Experiment A's constant twist [0, 0.4, 0, 0.2, 0, 0] as a geometric path, s in metres."""
    twist = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
    direction, rate = twist[:3] / 0.4, twist[3:] / 0.4

    def pose(s: float) -> np.ndarray:
        result = np.eye(4)
        result[:3, :3] = exp_so3(rate * s) @ START[:3, :3]
        result[:3, 3] = START[:3, 3] + direction * s
        return result

    return CallablePath(pose, 0.0, 2.0, tangent=lambda s: np.concatenate([direction, rate]))


@pytest.mark.parametrize(
    "path",
    [
        StraightPath(START, ARM.fk(Q0 + 0.2)),
        ArcPath(START, START[:3, 3] + [0.05, 0.02, 0.0], [0.3, 0.1, 1.0], 2.0, rotate=True),
        ArcPath(START, START[:3, 3] + [0.05, 0.0, 0.0], [0.0, 0.0, 1.0], 2.0),
        _experiment_a_line(),
    ],
    ids=["straight", "arc-rotating", "arc", "callable"],
)
def test_path_tangents_are_the_derivative_of_the_pose(path):
    """Independent of each path's own formula: central differences of pose(s)."""
    step = 1e-6
    for s in np.linspace(path.s_start + 0.01, path.s_end - 0.01, 7):
        ahead, behind = path.pose(s + step), path.pose(s - step)
        velocity = (ahead[:3, 3] - behind[:3, 3]) / (2 * step)
        rate = log_so3(ahead[:3, :3] @ behind[:3, :3].T) / (2 * step)
        assert path.tangent(s) == pytest.approx(np.concatenate([velocity, rate]), abs=1e-8)
    assert np.allclose(path.pose(path.s_start), START, atol=1e-15)


def test_the_closed_loop_removes_an_injected_error_exponentially():
    """Away from the singular region b = 1 and the pose error obeys e' = -K e exactly."""
    path = StraightPath(START, ARM.fk(Q0 + np.radians([-3.0, 2.0, 0.0, -4.0, 0.0, 0.0, 0.0])))
    gain = 10.0
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.02, gain=gain)
    run = follower.run(Q0 + np.radians([1.0, -1.0, 0.5, 0.0, 1.0, 0.0, -1.0]), 0.5, dt=1e-3)
    assert np.all(run.scale == 1.0)
    for t in (0.1, 0.2, 0.5):
        k = int(round(t / 1e-3))
        decay = math.exp(-gain * t)
        assert run.position_error[k] == pytest.approx(run.position_error[0] * decay, rel=1e-6)
        assert run.orientation_error[k] == pytest.approx(run.orientation_error[0] * decay, rel=1e-6)


def test_a_60_s_run_at_1_khz_ends_on_the_path():
    """Issue 6: 60 s at 1 kHz, from an injected error, ends within 1e-6 m and 1e-6 rad."""
    path = ArcPath(START, START[:3, 3] + [0.05, 0.0, 0.0], [0.0, 0.0, 1.0], 2.0 * math.pi)
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, path.s_end / 60.0)
    run = follower.run(Q0 + np.radians([0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]), 60.0, dt=1e-3)
    assert len(run.time) == 60_001 and run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    assert run.position_error[-1] < 1e-6 and run.orientation_error[-1] < 1e-6
    assert run.position_error[1000:].max() < 1e-6  # after the first second


def test_the_feed_forward_direction_is_exact_along_a_run():
    """The solver moves the flange with b times the command: the directional error of the
    feed-forward part is at round-off at every sample (b from the solver's own solution)."""
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), _experiment_a_line(), 0.4)
    run = follower.run(Q0, 0.6, dt=2e-3)
    for q, s in zip(run.q[::25], run.s[::25], strict=True):
        command = 0.4 * follower.path.tangent(s)  # on the path (error at round-off)
        solution = follower.solver.solve(q, command)
        achieved = ARM.jacobian(q) @ solution.qdot
        assert np.abs(achieved - solution.scale * command).max() < 1e-12


def test_reflect_runs_back_along_the_path_and_hold_stops_at_the_boundary():
    """Experiment A's line leaves the workspace at s = 0.307 s x 0.4 m/s (solver-independent
    contact). "reflect": s turns there and runs back to the start, on the path; "hold": the arm
    stops there with zero rates."""
    contact = 0.4 * boundary_contacts(srsik.ConstantTwist([0, 0.4, 0, 0.2, 0, 0]), ARM, Q0)[-1]
    line = _experiment_a_line()
    solver = srsik.SingularityConsistentSolver(ARM)
    reflect = PathFollower(solver, line, 0.4).run(Q0, 2.0, dt=2e-3)
    assert reflect.s.max() == pytest.approx(contact, abs=1e-3)
    assert reflect.scale.min() == -1.0 and reflect.s[-1] == 0.0  # back at the start
    back = np.flatnonzero(reflect.s > 0.0)[-1] + 1  # the first sample back at the start
    assert reflect.position_error[:back].max() < 1e-8  # on the path, out and back
    # Stopping at the path's start within a step leaves a transient the feedback removes.
    assert reflect.position_error.max() < 1e-4 and reflect.position_error[-1] < 1e-8
    hold = PathFollower(solver, line, 0.4, at_boundary="hold").run(Q0, 2.0, dt=2e-3)
    assert hold.held_at is not None and hold.s[-1] == pytest.approx(contact, abs=1e-3)
    after = hold.time >= hold.held_at
    assert np.ptp(hold.q[after], axis=0).max() == 0.0 and np.all(hold.scale[after] == 0.0)
    assert hold.position_error.max() < 1e-8


def test_the_follower_refuses_bad_arguments():
    path = StraightPath(START, ARM.fk(Q0 + 0.1))
    solver = srsik.SingularityConsistentSolver(ARM)
    with pytest.raises(InvalidParameterError, match="at_boundary"):
        PathFollower(solver, path, 0.1, at_boundary="bounce")
    with pytest.raises(InvalidParameterError, match="solver"):
        PathFollower(srsik.PseudoinverseSolver(ARM), path, 0.1)
    with pytest.raises(InvalidParameterError, match="end_pose"):
        StraightPath(START, START)
    assert pose_error(START, START) == pytest.approx(np.zeros(6), abs=1e-15)
