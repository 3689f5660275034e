"""srsik.motion.following: the closed-loop path follower on straight lines, arcs and user paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError, ShapeError
from srsik.model.rotations import exp_so3, log_so3
from srsik.motion.following import (
    POLICIES,
    ArcPath,
    CallablePath,
    CompositePath,
    PathFollower,
    StraightPath,
    pose_error,
)
from srsik.motion.modes import Hold, Phase, Transition
from srsik.paths.flange import FlangePath, WristPath, pose_distance
from srsik.reproduce import cases as following_cases
from srsik.reproduce.experiments import boundary_contacts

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
    with pytest.raises(InvalidParameterError, match="speed"):
        PathFollower(solver, path, -0.1)
    with pytest.raises(InvalidParameterError, match="speed"):
        PathFollower(solver, path, lambda s: math.nan).run(Q0, 0.01)
    with pytest.raises(ShapeError, match="q0"):
        PathFollower(solver, path, 0.1).run(Q0[:6], 0.01)
    with pytest.raises(InvalidParameterError, match="dt"):
        PathFollower(solver, path, 0.1).run(Q0, 0.01, dt=0.1)
    with pytest.raises(InvalidParameterError, match="s0"):
        PathFollower(solver, path, 0.1).run(Q0, 0.01, s0=path.s_end + 0.1)
    with pytest.raises(InvalidParameterError, match="must return a number"):
        PathFollower(solver, path, lambda s: None).run(Q0, 0.01)
    with pytest.raises(InvalidParameterError, match="rigid transform"):  # refused when built
        scaled = CallablePath(lambda s: np.diag([1.5, 1.5, 1.5, 1.0]) @ START, 0.0, 1.0)
        PathFollower(solver, scaled, 0.1)
    with pytest.raises(InvalidParameterError, match="end_pose"):
        StraightPath(START, START)
    assert pose_error(START, START) == pytest.approx(np.zeros(6), abs=1e-15)


# ---------------------------------------------------------------- through the boundary
def _random_unit(rng, size=3):
    vector = rng.normal(size=size)
    return vector / np.linalg.norm(vector)


def _assert_passes_at_full_speed(follower, run, path, bound=1e-9):
    """b = 1 at every sample, S4 changes sign, the run reaches the path's end on the path,
    and the joint rates stay bounded."""
    assert np.all(run.scale == 1.0)
    assert np.any(run.path_factor)
    assert np.sign(run.elbow_index[0]) == -np.sign(run.elbow_index[-1]) != 0.0
    assert run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    assert run.position_error.max() < bound and run.orientation_error.max() < bound
    assert np.abs(run.qdot).max() < 10.0
    assert [c.kind for c in follower.contacts] == ["tangent"]


@pytest.mark.parametrize("seed", range(4))
def test_random_tangent_circles_pass_at_full_speed(seed):
    """Issue 6: random circle planes, radii and speeds; flange arcs whose wrist circle
    touches the outer boundary. The path error is the flange pose from the arm's FK against
    the path's pose at the follower's s."""
    rng = np.random.default_rng(seed)
    direction = _random_unit(rng)
    direction[2] = abs(direction[2]) + 0.3  # away from the shoulder's own singular axis
    path, q0 = following_cases.tangent_circle(
        ARM,
        rng.uniform(0.1, 0.45),
        direction,
        _random_unit(rng),
        tilt=rng.uniform(-1.0, 1.0),
        angle_before=1.2,
        angle_after=1.2,
        elbow_sign=int(rng.choice([-1, 1])),
    )
    speed = rng.uniform(0.1, 0.4)
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, speed)
    run = follower.run(q0, path.s_end / speed + 0.1, dt=4e-3)
    _assert_passes_at_full_speed(follower, run, path)


@pytest.mark.parametrize("seed", range(3))
def test_random_lines_tangent_to_the_inner_boundary_pass_at_full_speed(seed):
    """Straight lines touching the inner sphere r_s = |d3 - d5| (the folded arm): the outer
    sphere cannot have a straight wrist line touching it from inside."""
    rng = np.random.default_rng(10 + seed)
    direction = _random_unit(rng)
    direction[2] *= 0.3  # roughly horizontal: the wrist stays off joint 1's axis
    path, q0 = following_cases.inner_tangent_line(
        ARM, direction, _random_unit(rng), before=0.2, after=0.2
    )
    speed = rng.uniform(0.05, 0.15)
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, speed)
    run = follower.run(q0, path.s_end / speed + 0.1, dt=4e-3)
    # Folded, the wrist is 5 cm from the shoulder: joint rates up to ~7 rad/s, larger RK4
    # errors than on the outer boundary (measured 4e-9 rad at most).
    _assert_passes_at_full_speed(follower, run, path, bound=1e-7)
    assert follower.contacts[0].boundary == "inner"


def test_a_spline_tangent_to_the_boundary_passes_at_full_speed():
    """A C2 spline through waypoints with the tool turning (the wrist path is not the
    flange path shifted): one tangent contact, passed with b = 1."""
    waypoints = np.array([[0.35, -0.45, 0.55], [0.5, -0.15, 0.8], [0.45, 0.2, 0.85]])
    turns = [[0.0, 0.0, 0.0], [0.3, 0.1, -0.2], [0.1, -0.3, 0.3]]
    path, q0 = following_cases.tangent_spline(ARM, waypoints + ARM.shoulder, turns)
    wrist = WristPath(ARM, path)
    grid = np.linspace(path.s_start, path.s_end, 20001)
    reach = np.linalg.norm(wrist(grid) - ARM.shoulder, axis=1).max()
    assert reach == pytest.approx(ARM.outer_reach, abs=1e-12)  # touches, from inside
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.3)
    run = follower.run(q0, path.s_end / 0.3 + 0.1, dt=4e-3)
    _assert_passes_at_full_speed(follower, run, path)


def test_the_closed_loop_also_acts_inside_a_tangent_window():
    """From an injected error the path factor still gives b = 1 and the error decays: the
    correction acts in full on the non-radial directions and fades radially only where S4 is
    small (at S4 = 0 no joint rate moves the wrist radially)."""
    path, q0 = following_cases.tangent_circle(
        ARM, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], angle_before=0.4, angle_after=0.4
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2, gain=10.0)
    assert follower.windows[0].s_low == -math.inf  # the whole run is inside the window
    run = follower.run(q0 + np.radians([0.3, -0.3, 0.2, 0.0, 0.3, 0.2, -0.3]), 1.9, dt=2e-3)
    assert np.all(run.scale == 1.0) and np.all(run.path_factor)
    assert run.position_error[0] > 1e-3
    assert run.position_error[-1] < 1e-6 * run.position_error[0]
    assert run.orientation_error[-1] < 1e-6 * run.orientation_error[0]


def test_the_path_runs_forward_on_the_branch_the_arm_starts_on():
    """A start with S4 < 0 and the solver's default elbow_sign = +1: the follower still runs
    the path forward (b > 0), where the bare SC solver would run it backwards."""
    path, q0 = following_cases.exit_line(ARM, [0.5, -0.6, 0.6], elbow_sign=-1)
    assert math.sin(ARM.to_model(q0)[3]) < 0.0
    solver = srsik.SingularityConsistentSolver(ARM)
    run = PathFollower(solver, path, 0.2).run(q0, 0.5, dt=5e-3)
    assert run.scale[0] == 1.0 and run.s[-1] == pytest.approx(0.1, abs=1e-12)


def test_a_policy_object_acts_as_its_name():
    """at_boundary also takes an object of the BoundaryPolicy protocol: srsik's own Hold gives
    the run "hold" gives, bit for bit; a user's policy that always holds does too."""
    line = _experiment_a_line()
    solver = srsik.SingularityConsistentSolver(ARM)
    by_name = PathFollower(solver, line, 0.4, at_boundary="hold").run(Q0, 1.0, dt=2e-3)

    class AlwaysHold:
        name = "always hold"

        def at_boundary(self, turning, b):
            return Transition("hold", Phase.HELD)

    for policy in (Hold(), AlwaysHold()):
        follower = PathFollower(solver, line, 0.4, at_boundary=policy)
        assert follower.at_boundary == policy.name
        run = follower.run(Q0, 1.0, dt=2e-3)
        assert np.array_equal(run.q, by_name.q) and run.held_at == by_name.held_at


class _BadPath(FlangePath):
    """A path in one piece whose tangent or corners a test spoils."""

    def __init__(self, tangent=None, corners=None):
        self._line, self._tangent, self._corners = _experiment_a_line(), tangent, corners
        self.s_start, self.s_end = self._line.s_start, self._line.s_end

    def pose(self, s):
        return self._line.pose(s)

    def tangent(self, s):
        return self._line.tangent(s) if self._tangent is None else self._tangent

    @property
    def corners(self):
        return self._line.corners if self._corners is None else self._corners


class _CornersOnly:
    """An object with pose, tangent and corners but no segment methods."""

    s_start, s_end, corners = 0.0, 0.1, (0.05,)

    def pose(self, s):
        return _experiment_a_line().pose(s)

    def tangent(self, s):
        return _experiment_a_line().tangent(s)


@pytest.mark.parametrize(
    ("path", "name"),
    [
        (_BadPath(tangent=np.zeros(3)), "path.tangent"),
        (_BadPath(tangent=[0.0] * 5 + [math.nan]), "path.tangent"),
        (_BadPath(corners="ab"), "path.corners"),
        (_BadPath(corners=[0.2, 0.1]), "path.corners"),
        (_BadPath(corners=[math.nan]), "path.corners"),
        (_BadPath(corners=[-1.0]), "path.corners"),
        (_CornersOnly(), "path"),
    ],
)
def test_a_path_with_a_bad_tangent_or_corners_is_refused(path, name):
    with pytest.raises(srsik.exceptions.SrsikError, match=name):
        PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.4)


@pytest.fixture(scope="module")
def corner():
    return following_cases.corner_path(ARM, [0.6, 0.3, 0.74], [0.0, 0.0, 1.0])


def _run_policy(path, q0, policy, duration=4.0):
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2, at_boundary=policy)
    return follower, follower.run(q0, duration, dt=2e-3)


def test_at_a_corner_reflect_runs_back(corner):
    """A turning contact (the wrist path reaches the boundary at a corner and turns back in):
    "reflect" waits at the corner until the elbow straightens (b = 0, S4 = 0), then s runs
    back to the start on the other elbow branch."""
    path, q0 = corner
    follower, run = _run_policy(path, q0, "reflect")
    contact = follower.turning[0]
    assert [c.kind for c in follower.contacts] == ["turning"]
    assert contact == path.corners[0]  # the joint itself (the contact is found to 1e-9)
    assert run.s.max() <= contact and run.s.max() == pytest.approx(contact, abs=1e-7)
    assert [e.kind for e in run.events] == ["reflect"]
    assert run.s[-1] == 0.0 and run.scale.min() == -1.0
    assert np.sign(run.elbow_index[0]) == -np.sign(run.elbow_index[-1])
    assert run.position_error.max() < 1e-7 and run.position_error[-1] < 1e-12


def test_at_a_corner_hold_stops_with_zero_rates(corner):
    path, q0 = corner
    follower, run = _run_policy(path, q0, "hold")
    assert [e.kind for e in run.events] == ["hold"] and run.held_at is not None
    after = run.time >= run.held_at
    assert np.ptp(run.q[after], axis=0).max() == 0.0
    assert np.all(run.qdot[after] == 0.0) and np.all(run.scale[after] == 0.0)
    assert "largest joint rate after the hold: 0.0e+00 rad/s" in run.summary()
    assert f"event 'hold' at t = {run.held_at:.3f} s" in run.summary()
    assert run.s[-1] == pytest.approx(follower.turning[0], abs=1e-7)
    assert abs(run.elbow_index[-1]) < 1e-12  # stopped on the boundary: the step is split there
    assert run.position_error.max() < 1e-7


def test_at_a_corner_pass_continues_forward_on_the_other_branch(corner):
    """ "pass": at the corner the elbow crosses S4 = 0 and the path continues forward, b >= 0
    throughout, to the end of the path on the other elbow branch."""
    path, q0 = corner
    follower, run = _run_policy(path, q0, "pass")
    assert [e.kind for e in run.events] == ["pass"]
    assert run.events[0].branch == -1 and run.scale.min() >= 0.0
    assert np.all(np.diff(run.s) >= 0.0) and run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    assert np.sign(run.elbow_index[0]) == 1.0 and np.sign(run.elbow_index[-1]) == -1.0
    assert run.position_error.max() < 1e-7 and run.position_error[-1] < 1e-12
    final = ARM.fk(run.q[-1])
    assert max(pose_distance(final, path.pose(path.s_end))) < 1e-12


def test_where_the_path_leaves_the_workspace_pass_holds():
    """A transversal contact: no path continues inside, so "pass" holds (as "hold" does),
    and "reflect" runs back."""
    path, q0 = following_cases.exit_line(ARM, [0.5, -0.6, 0.6])
    runs = {policy: _run_policy(path, q0, policy, duration=3.0) for policy in POLICIES}
    assert [c.kind for c in runs["pass"][0].contacts] == ["transversal"]
    for policy in ("hold", "pass"):
        run = runs[policy][1]
        assert [e.kind for e in run.events] == ["hold"]
        assert run.s[-1] == pytest.approx(0.2, abs=1e-3) and run.position_error.max() < 1e-9
    reflect = runs["reflect"][1]
    assert [e.kind for e in reflect.events] == ["reflect"] and reflect.s[-1] == 0.0


def test_without_the_path_factor_a_tangent_path_stalls():
    """The SC scale alone treats the tangent contact as degenerate: b ~ S4 ~ the distance to
    the contact, so s approaches it exponentially and the elbow never passes S4 = 0."""
    path, q0 = following_cases.tangent_circle(
        ARM, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], angle_before=1.0, angle_after=1.0
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.3, path_factor=False)
    assert follower.windows == () and [c.kind for c in follower.contacts] == ["tangent"]
    run = follower.run(q0, 2.0 * path.s_end / 0.3, dt=5e-3)
    contact = follower.contacts[0].s
    assert run.s.max() < contact and run.scale.min() > 0.0 and run.scale[-1] < 0.01
    assert np.all(run.elbow_index > 0.0) and run.events == ()


def test_a_corner_inside_the_workspace_is_not_straddled():
    """A joint of a CompositePath away from the boundary: the tangent jumps there, and the
    step is split at it (RK4 across it left 1.8e-4 m at dt = 4 ms)."""
    middle, end = START.copy(), START.copy()
    middle[:3, 3] += [0.1, 0.0, 0.0]
    end[:3, 3] = middle[:3, 3] + [0.0, 0.1, 0.0]
    path = CompositePath([StraightPath(START, middle), StraightPath(middle, end)])
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2)
    run = follower.run(Q0, 1.1, dt=4e-3)
    assert follower.contacts == [] and run.s[-1] == pytest.approx(0.2, abs=1e-12)
    assert run.position_error.max() < 1e-8 and run.orientation_error.max() < 1e-8


def test_a_reflected_motion_runs_back_through_a_tangent_window():
    """A line tangent to the inner boundary that later leaves the workspace: forwards through
    the tangent window (b = 1), reflected at the exit, and backwards through the window again
    (b = -1 there, the path factor acting), each change logged once."""
    path, q0 = following_cases.inner_tangent_line(
        ARM, [0.8, -0.5, 0.1], [0.4, 0.7, -0.3], before=0.25, after=1.0
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2)
    assert [c.kind for c in follower.contacts] == ["tangent", "transversal"]
    run = follower.run(q0, 13.0, dt=4e-3)
    kinds = [e.kind for e in run.events]
    assert kinds == ["tangent", "tangent_done", "reflect", "tangent", "tangent_done"]
    back = run.path_factor & (run.time > run.events[2].time)
    assert back.any() and np.all(run.scale[back] == -1.0)
    assert run.s[-1] == 0.0 and run.position_error.max() < 1e-8


def test_a_start_on_a_tangent_contact_with_the_elbow_straight():
    """q0 with S4 = 0 exactly at the contact: the path factor takes over at once and the arm
    leaves on the other branch of the solver's elbow_sign, at full speed."""
    path, q0 = following_cases.tangent_circle(
        ARM, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], angle_before=0.0, angle_after=1.0
    )
    q0[3] = 0.0  # the IK's q4 is sqrt(round-off), 4e-8: straight exactly
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2)
    run = follower.run(q0, path.s_end / 0.2 + 0.1, dt=4e-3)
    assert run.events[0].kind == "tangent" and run.events[0].time == 0.0
    assert np.all(run.scale == 1.0) and run.elbow_index[-1] < -0.5
    assert run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    # Straightening the IK's elbow moved the wrist 2e-8 m off the contact; the loop removes it.
    assert run.position_error.max() == run.position_error[0] < 1e-7
    assert run.position_error[-1] < 1e-10


def test_the_last_sample_is_stamped_at_the_duration():
    line = StraightPath(START, ARM.fk(Q0 + 0.1))
    run = PathFollower(srsik.SingularityConsistentSolver(ARM), line, 0.1).run(Q0, 0.0105, 0.002)
    assert run.time[-1] == 0.0105 and run.s[-1] == pytest.approx(0.1 * 0.0105, rel=1e-12)


def test_on_the_iiwa_its_velocity_limits_slow_the_path_not_the_direction():
    """KUKA iiwa 14 with its limits, a tangent circle at 1 m/s: the limit policy's one scale
    kappa < 1 slows s (s-dot = kappa v), the rates stay within the limits, the path error small
    and the tangent contact is still passed onto the other branch."""
    arm = srsik.SRSArm.kuka_iiwa14()
    path, q0 = following_cases.tangent_circle(
        arm, 0.25, [0.5, 0.3, 0.8], [0.3, -1.0, 0.2], angle_before=1.0, angle_after=1.0
    )
    solver = srsik.SingularityConsistentSolver(arm, limits=srsik.LimitPolicy())
    follower = PathFollower(solver, path, 1.0)
    run = follower.run(q0, 1.5, dt=4e-3)
    assert [c.kind for c in follower.contacts] == ["tangent"]
    assert run.scale.min() < 0.5 and run.scale.max() == 1.0  # kappa binds on the way
    assert np.allclose(run.s_rate, run.scale * 1.0 * (run.s < path.s_end), atol=1e-15)
    assert (np.abs(run.qdot) / arm.max_joint_rates).max() <= 1.0 + 1e-12
    assert np.all(run.q >= arm.lower_limits) and np.all(run.q <= arm.upper_limits)
    assert run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    assert np.sign(run.elbow_index[0]) == -np.sign(run.elbow_index[-1])
    assert run.position_error.max() < 1e-7 and run.orientation_error.max() < 1e-7


def _zigzag(arm, start, step, count, turn, direction, sideways):
    """A CompositePath of ``count`` short straight segments, zigzagging sideways, the tool
    turning back and forth."""
    poses = [start]
    for k in range(count):
        pose = poses[-1].copy()
        pose[:3, 3] += step * np.asarray(direction) + (-1) ** k * np.asarray(sideways)
        pose[:3, :3] = exp_so3((-1) ** k * turn) @ pose[:3, :3]
        poses.append(pose)
    return CompositePath([StraightPath(a, b) for a, b in zip(poses[:-1], poses[1:], strict=True)])


def test_many_joints_in_one_step_and_backwards_through_joints():
    """Steps that cross up to 13 joints (0.3 mm segments at dt = 20 ms), and a reflected motion
    running back through 15 joints: each crossing is located on the step's own RK4 (regula
    falsi on the sub-step length), so the errors are integration errors (a split by a linear
    prediction leaves 1e-4 m running backwards, 1.7e-3 m at 13 joints)."""
    q0 = following_cases.start_configuration(ARM, ARM.shoulder + np.array([0.45, 0.1, 0.35]), 1)
    start = ARM.fk(q0)
    zigzag = _zigzag(
        ARM, start, 0.0003, 60, np.array([0.0, 0.0, 0.05]), [0.6, 0.0, 0.0], [0.0, 0.00024, 0.0]
    )
    run = PathFollower(srsik.SingularityConsistentSolver(ARM), zigzag, 0.2).run(
        q0, zigzag.s_end / 0.2 + 0.05, dt=0.02
    )
    assert run.s[-1] == pytest.approx(zigzag.s_end, abs=1e-12)
    assert run.position_error.max() < 1e-7 and run.orientation_error.max() < 1e-6
    u = np.array([0.5, -0.6, 0.6]) / np.linalg.norm([0.5, -0.6, 0.6])
    side = following_cases.perpendicular_unit([0.0, 0.0, 1.0], u)
    q0 = following_cases.start_configuration(ARM, ARM.shoulder + (ARM.outer_reach - 0.2) * u, 1)
    out = _zigzag(ARM, ARM.fk(q0), 0.013, 26, 0.03 * side, u, 0.004 * side)
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), out, 0.2)
    run = follower.run(q0, 6.0, dt=4e-3)
    assert [c.kind for c in follower.contacts] == ["transversal"]
    assert [e.kind for e in run.events] == ["reflect"] and run.s[-1] == 0.0
    assert run.position_error.max() < 1e-8 and run.orientation_error.max() < 1e-8


def test_a_tangent_contact_at_the_end_of_a_path_defined_only_on_its_range():
    """The band search stays within [s_start, s_end]: a user path that holds its end pose
    outside its range, ending at (or starting from) its tangent contact, is still followed
    with the path factor."""
    for before, after in ((0.8, 0.0), (0.0, 0.8)):
        arc, q0 = following_cases.tangent_circle(
            ARM, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], angle_before=before, angle_after=after
        )

        def clamped(s, arc=arc):
            return min(max(s, arc.s_start), arc.s_end)

        path = CallablePath(
            lambda s, arc=arc: arc.pose(clamped(s)),
            arc.s_start,
            arc.s_end,
            tangent=lambda s, arc=arc: arc.tangent(clamped(s)),
        )
        follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2)
        assert [c.kind for c in follower.contacts] == ["tangent"] and follower.windows
        run = follower.run(q0, arc.s_end / 0.2 + 0.1, dt=2e-3)
        assert np.all(run.scale == 1.0) and run.s[-1] == pytest.approx(arc.s_end, abs=1e-12)
        assert run.position_error.max() < 1e-8


def test_a_reflection_is_stamped_at_the_located_crossing():
    """A line leaving the workspace at dt = 4 ms where the crossing search lands on S4 = +0.0
    exactly: the reflection is stamped where S4 changes sign (the samples' S4 interpolated
    linearly agrees to 1e-9 s), not at the next sample (2 ms later)."""
    direction = np.array([0.32068649, 0.5409631, -0.77750826])
    path, q0 = following_cases.exit_line(ARM, direction, depth=0.17489935311757648)
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.2898268817821439)
    dt = 4e-3
    run = follower.run(q0, 2.79, dt=dt, progress=False)
    assert [e.kind for e in run.events] == ["reflect"]
    s4, t = run.elbow_index, run.time
    k = int(np.flatnonzero(s4[:-1] * s4[1:] < 0.0)[0])
    crossing = t[k] + dt * s4[k] / (s4[k] - s4[k + 1])
    assert run.events[0].time == pytest.approx(crossing, abs=1e-7)
    assert run.scale[k + 1] < 0.0 and run.s[-1] == 0.0  # reflected, back at the start


def test_on_the_iiwa_the_follower_keeps_its_order_while_its_limits_switch():
    """The iiwa tangent circle at 1 m/s: kappa leaves 1, the binding joints change and kappa
    returns to 1 during the run. With the steps split where the limits' active set changes
    the joint angles converge at fourth order (errors at dt = 8, 4 and 2 ms against 0.5 ms:
    2.7e-10, 1.7e-11, 1.1e-12 rad); RK4 across those changes shows no order (2.5e-6, 1.1e-7,
    2.2e-7 rad)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    path, q0 = following_cases.tangent_circle(
        arm, 0.25, [0.5, 0.3, 0.8], [0.3, -1.0, 0.2], angle_before=1.0, angle_after=1.0
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(arm), path, 1.0)

    def errors(follower: PathFollower) -> list[float]:
        runs = [follower.run(q0, 1.5, dt=dt, progress=False) for dt in (8e-3, 4e-3, 2e-3, 5e-4)]
        assert all(run.scale.min() < 0.5 for run in runs)  # the limits bind
        return [float(np.abs(run.q[-1] - runs[-1].q[-1]).max()) for run in runs[:3]]

    located = errors(follower)
    assert located[0] < 1e-8 and located[0] / located[1] > 10.0 and located[1] / located[2] > 8.0
    follower._limit_policy = None  # RK4 straight across the changes
    plain = errors(follower)
    assert plain[1] / plain[2] < 4.0 and plain[2] > 100.0 * located[2]


def test_a_start_far_from_the_path_is_refused():
    """0.5 m off the path the feedback would close the gap at the joints' rate limits: refused
    with the measured distance; a few degrees off (a few cm) is the feedback's job."""
    path = StraightPath(START, ARM.fk(Q0 + np.radians([-3.0, 2.0, 0.0, -4.0, 0.0, 0.0, 0.0])))
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.02)
    far = Q0 + np.radians([30.0, -20.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    distance = float(np.linalg.norm(ARM.fk(far)[:3, 3] - START[:3, 3]))
    assert distance > 0.1
    with pytest.raises(
        InvalidParameterError, match=rf"(?s)q0=.*{distance:.3g} m .*start_tolerance"
    ):
        follower.run(far, 0.1, dt=1e-3)
    assert follower.run(far, 0.01, dt=1e-3, start_tolerance=None).position_error[0] > 0.1
    near = Q0 + np.radians([1.0, -1.0, 0.5, 0.0, 1.0, 0.0, -1.0])
    assert follower.run(near, 0.01, dt=1e-3).position_error[0] < 0.05
    with pytest.raises(InvalidParameterError, match="start_tolerance"):
        follower.run(near, 0.01, dt=1e-3, start_tolerance=0.05)  # type: ignore[arg-type]
