"""The compiled follower (srsik._kernels.follow_kernels) against the follower's Python path.

The Python path is the same PathFollower with its compiled rates switched off: the twins must
give the same rates per stage, the same RK4 step, and the same runs (samples and events) to
round-off, on every path of the report's following section, on an arm with a joint map, a
base pose, a tip rotation and a tool, and with the joint limits switching inside steps.
"""

from __future__ import annotations

import hashlib
import math
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

import srsik
from conftest import cache_stamps
from srsik._kernels import load_follow
from srsik.exceptions import SrsikError
from srsik.model import rotations
from srsik.motion.following import (
    ArcPath,
    CallablePath,
    CompositePath,
    PathFollower,
    SplinePath,
    StraightPath,
)
from srsik.motion.integrator import rk4_step
from srsik.motion.modes import FollowMode, Phase
from srsik.reproduce import cases as following_cases

ARM = srsik.SRSArm.paper()
Q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])


def _rigid(vector: list[float], translation: list[float]) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotations.exp_so3(np.array(vector))
    pose[:3, 3] = translation
    return pose


#: An arm with every map the kernels apply: joint signs and offsets, base, tip, tool.
MAPPED = srsik.SRSArm(
    d_bs=0.36,
    joint_signs=(1, -1, 1, -1, 1, 1, -1),
    joint_offsets=(0.1, 0.0, -0.2, 0.0, 0.3, 0.0, 0.05),
    base_pose=_rigid([0.2, -0.1, 0.4], [0.3, -0.2, 0.1]),
    tip_rotation=rotations.exp_so3(np.array([0.0, 0.3, -0.2])),
).with_tool(_rigid([0.1, 0.2, 0.0], [0.02, -0.01, 0.12]))


@contextmanager
def python_path(follower: PathFollower):
    """The follower with its compiled rates and step switched off (the Python path)."""
    kept, follower._compiled = follower._compiled, None
    try:
        yield follower
    finally:
        follower._compiled = kept


def _assert_same_runs(a: srsik.FollowRun, b: srsik.FollowRun, bound: float = 1e-11) -> None:
    assert a.time.shape == b.time.shape
    for name in ("q", "qdot", "s", "s_rate", "scale", "elbow_index"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() <= bound, name
    for name in ("position_error", "orientation_error"):  # through FK and the path's pose
        assert np.abs(getattr(a, name) - getattr(b, name)).max() <= bound, name
    assert np.array_equal(a.path_factor, b.path_factor)
    assert [(e.kind, e.branch) for e in a.events] == [(e.kind, e.branch) for e in b.events]
    assert np.allclose([e.time for e in a.events], [e.time for e in b.events], atol=1e-12)
    assert (a.held_at is None) == (b.held_at is None)


# ------------------------------------------------------------------ the twins' stages
def _random_rotation(rng: np.random.Generator, angle: float) -> np.ndarray:
    axis = rng.normal(size=3)
    return rotations.exp_so3(angle * axis / np.linalg.norm(axis))


@pytest.mark.parametrize("angle", [0.0, 1e-10, 1e-6, 0.3, 2.0, math.pi - 1e-5, math.pi - 1e-8])
def test_the_rotation_twins_are_the_model_s(angle):
    """log, exp and the left Jacobian of srsik.model.rotations, near 0 and pi too."""
    kernels, rng = load_follow(), np.random.default_rng(7)
    for _ in range(5):
        rotation = _random_rotation(rng, angle)
        vector = np.empty(3)
        kernels.log_so3(rotation, vector)
        assert vector == pytest.approx(rotations.log_so3(rotation), abs=1e-12)
        phi, rate = rotations.log_so3(rotation), rng.normal(size=3)
        matrix, product = np.empty((3, 3)), np.empty(3)
        kernels.exp_so3(phi, matrix)
        assert np.abs(matrix - rotations.exp_so3(phi)).max() <= 1e-15
        kernels.left_jacobian_so3(phi, rate, product)
        assert np.abs(product - rotations.left_jacobian_so3(phi) @ rate).max() <= 1e-15


def _paths() -> dict[str, object]:
    start = ARM.fk(Q0)
    line = StraightPath(start, ARM.fk(Q0 + 0.2))
    held = StraightPath(start, start @ _rigid([0.0, 0.0, 0.0], [0.1, 0.05, -0.1]))
    arc = ArcPath(start, start[:3, 3] + [0.05, 0.02, 0.0], [0.3, 0.1, 1.0], 2.0, rotate=True)
    flat_arc = ArcPath(start, start[:3, 3] + [0.05, 0.0, 0.0], [0.0, 0.0, 1.0], 2.0)
    points = start[:3, 3] + np.array([[0, 0, 0], [0.1, 0.05, 0], [0.15, 0.1, 0.05], [0.2, 0, 0.1]])
    turns = [start[:3, :3]] + [_random_rotation(np.random.default_rng(k), 0.4) @ start[:3, :3]
                               for k in range(3)]  # fmt: skip
    spline = SplinePath(points, turns)
    held_spline = SplinePath(points[:2], start[:3, :3])  # two points: natural, held
    chain = CompositePath([line, StraightPath(line.pose(line.s_end), start)])
    return {
        "line": line,
        "held line": held,
        "arc": arc,
        "flat arc": flat_arc,
        "spline": spline,
        "held spline": held_spline,
        "chain": chain,
    }


@pytest.mark.parametrize("name", list(_paths()))
def test_the_path_twin_is_the_path(name):
    """pose and tangent at s on and beyond the path (a chain's segments continued past their
    joints, as a step that ends on one reads them)."""
    path = _paths()[name]
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.1)
    rows, data, offsets, _ = follower._compiled.path
    composite = isinstance(path, CompositePath)
    kernels = load_follow()
    rotation, position, tangent = np.empty((3, 3)), np.empty(3), np.empty(6)
    length = path.s_end - path.s_start
    for s in np.linspace(path.s_start - 0.1 * length, path.s_end + 0.1 * length, 97):
        kernels.path_point(rows, data, offsets, composite, -1, s, rotation, position, tangent)
        pose = path.pose(s)
        assert np.abs(rotation - pose[:3, :3]).max() <= 1e-14
        assert np.abs(position - pose[:3, 3]).max() <= 1e-14
        assert np.abs(tangent - path.tangent(s)).max() <= 1e-13
        for k in range(len(offsets) - 1) if composite else ():
            kernels.path_point(rows, data, offsets, True, k, s, rotation, position, tangent)
            assert np.abs(position - path.segment_pose(k, s)[:3, 3]).max() <= 1e-14
            assert np.abs(tangent - path.segment_tangent(k, s)).max() <= 1e-13


def _modes(follower: PathFollower, branch: int) -> list[FollowMode]:
    modes = [FollowMode(branch=branch), FollowMode(branch=branch, ends=False)]
    for window in follower.windows:
        for sigma, direction in ((1, 1), (-1, -1)):
            modes.append(
                FollowMode(branch, Phase.TANGENT, window, sigma=sigma, direction=direction)
            )
    return modes


def _stage_cases() -> dict[str, tuple[srsik.SRSArm, object]]:
    """Paths with a tangent window (circle, spline) and a corner, for the paper arm and for
    the mapped one (a circle and a corner built for its own geometry)."""
    report = {c.key: c for c in following_cases.report_cases()}
    direction, side = [0.6, 0.3, 0.74], [0.0, 0.0, 1.0]
    circle = following_cases.tangent_circle(
        MAPPED, 0.2, direction, [0.3, -1.0, 0.2], angle_before=1.0, angle_after=1.0
    )[0]
    return {
        "circle": (ARM, report["tangent_circle_2"].path),
        "spline": (ARM, report["tangent_spline"].path),
        "corner": (ARM, report["corner_pass"].path),
        "mapped circle": (MAPPED, circle),
        "mapped corner": (MAPPED, following_cases.corner_path(MAPPED, direction, side)[0]),
    }


@pytest.mark.parametrize("name", list(_stage_cases()))
def test_each_stage_and_step_is_the_python_one(name):
    """rates() and one RK4 step at states near the path, in every mode (forward, ends off,
    inside each window forwards and reflected), both paths to 1e-12."""
    arm, path = _stage_cases()[name]
    follower = PathFollower(srsik.SingularityConsistentSolver(arm), path, 0.2)
    assert follower._compiled is not None
    rng = np.random.default_rng(3)
    compared = 0
    for s in np.linspace(path.s_start, path.s_end, 9):
        q = _configuration(arm, path.pose(s), rng)
        if q is None:
            continue
        for mode in _modes(follower, 1 if math.sin(arm.to_model(q)[3]) >= 0.0 else -1):
            x = np.append(q, s)
            compiled = follower.rates(q, s, mode)
            compiled_step = follower._rk4(x, 1e-3, follower._derivative(x, mode), mode)
            with python_path(follower):
                reference = follower.rates(q, s, mode)
                step = follower._rk4(x, 1e-3, follower._derivative(x, mode), mode)
            assert np.abs(compiled[0] - reference[0]).max() <= 1e-12
            assert compiled[1] == pytest.approx(reference[1], abs=1e-12)
            assert compiled[2] == pytest.approx(reference[2], abs=1e-12)
            assert np.abs(compiled_step - step).max() <= 1e-13
            compared += 1
    assert compared >= 10
    assert len(follower.windows) == (0 if "corner" in name else 1)  # the window rule is read


def _configuration(arm: srsik.SRSArm, pose: np.ndarray, rng: np.random.Generator):
    """Joints whose flange is near ``pose`` (the closed-form IK, a little off), or None."""
    for psi in np.linspace(-2.0, 2.0, 9):
        for elbow in (1, -1):
            try:
                q = srsik.ik(arm, pose, float(psi), (1, elbow, 1))
            except SrsikError:
                continue
            return q + rng.normal(scale=1e-3, size=7)
    return None


# ------------------------------------------------------------------ whole runs
@pytest.mark.parametrize("case", following_cases.report_cases(), ids=lambda c: c.key)
def test_runs_on_the_shipped_paths_are_the_python_ones(case):
    """Every path of the report's following section (circles and a spline through tangent
    windows, the inner line, corners and exits under each policy, the SC scale alone)."""
    follower = case.follower()
    assert follower._compiled is not None
    compiled = follower.run(case.q0, case.duration, case.dt, progress=False)
    with python_path(follower):
        reference = follower.run(case.q0, case.duration, case.dt, progress=False)
    _assert_same_runs(compiled, reference)


def test_with_the_joint_limits_switching_the_runs_are_the_python_ones():
    """The iiwa tangent circle at 1 m/s: the velocity limits bind and release inside steps,
    which are split where the active set changes (located steps read the compiled rates).
    Such a change is located to 1e-10 of the step (LIMIT_EVENT_WIDTH), so a round-off
    difference of the rates may move it within that width: the runs agree to 1e-10 rad (the
    integration error there is 1.7e-11 rad)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    path, q0 = following_cases.tangent_circle(
        arm, 0.25, [0.5, 0.3, 0.8], [0.3, -1.0, 0.2], angle_before=1.0, angle_after=1.0
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(arm), path, 1.0)
    compiled = follower.run(q0, 1.5, dt=4e-3, progress=False)
    assert compiled.scale.min() < 0.5  # the limits bind
    with python_path(follower):
        reference = follower.run(q0, 1.5, dt=4e-3, progress=False)
    _assert_same_runs(compiled, reference, bound=1e-10)


def test_the_compiled_step_is_the_integrators_rk4_without_drift():
    """follow_rk4 is srsik.motion.integrator.rk4_step over the same rates: one step equal to
    round-off, and 2000 chained steps of each (the integrator's on the compiled rates) stay
    within 1e-12 of each other: no second algorithm whose difference accumulates."""
    path, q0 = following_cases.tangent_circle(
        ARM, 0.3, [0.6, 0.3, 0.74], [0.3, -1.0, 0.2], angle_before=1.4, angle_after=1.4
    )
    follower = PathFollower(srsik.SingularityConsistentSolver(ARM), path, 0.05)
    mode = FollowMode(branch=1 if math.sin(q0[3]) > 0 else -1, ends=False)
    x_compiled = x_integrator = np.append(q0, 0.0)
    h = 1e-3
    for k in range(2000):
        k1 = follower._derivative(x_compiled, mode)
        x_compiled = follower._rk4(x_compiled, h, k1, mode)
        k1 = follower._derivative(x_integrator, mode)
        x_integrator = rk4_step(
            lambda t, y: follower._derivative(y, mode), 0.0, x_integrator, h, k1
        )
        if k == 0:
            assert np.abs(x_compiled - x_integrator).max() <= 1e-15
    assert x_compiled[7] > 0.09  # s moved along the path (not stuck at a window)
    assert np.abs(x_compiled - x_integrator).max() <= 1e-12


# ------------------------------------------------------------------ where Python stays
def test_other_paths_speed_profiles_and_the_numpy_backend_keep_the_python_path():
    start = ARM.fk(Q0)
    line = StraightPath(start, ARM.fk(Q0 + 0.1))

    class Shifted(StraightPath):  # a user's subclass: its own pose, not the kernel's
        def pose(self, s: float) -> np.ndarray:
            pose = super().pose(s)
            pose[2, 3] += 0.0
            return pose

    user = CallablePath(line.pose, line.s_start, line.s_end, tangent=line.tangent)
    back = StraightPath(line.pose(line.s_end), start)
    user_back = CallablePath(back.pose, back.s_start, back.s_end, tangent=back.tangent)
    solver = srsik.SingularityConsistentSolver(ARM)
    numpy = srsik.SingularityConsistentSolver(ARM, backend="numpy")
    for follower in (
        PathFollower(solver, user, 0.1),
        PathFollower(solver, Shifted(start, ARM.fk(Q0 + 0.1)), 0.1),
        PathFollower(solver, CompositePath([line, user_back]), 0.1),
        PathFollower(solver, line, lambda s: 0.1),
        PathFollower(numpy, line, 0.1),
    ):
        assert follower._compiled is None
    assert PathFollower(solver, line, 0.1)._compiled is not None
    runs = [PathFollower(solver, path, 0.1).run(Q0, 0.2, progress=False) for path in (user, line)]
    _assert_same_runs(*runs, bound=1e-12)


def test_the_follower_kernels_caches_are_stamped_with_the_solve():
    """numba checks a cache against its own file only: the follower's kernels, which call
    kernels.solve_step, are stamped with kernels.py too, so an edit of it recompiles them;
    kernels.py's functions keep their own stamp (the solvers' caches stay valid)."""
    kernels = load_follow()
    files = (kernels.__file__, kernels.kernels.__file__)
    both = b"".join(Path(name).read_bytes() for name in files)
    own = cache_stamps(kernels)
    assert {"follow_rates", "follow_rk4", "pose_errors", "path_point"} <= set(own)
    assert set(own.values()) == {hashlib.sha256(both).digest()}
    solve = hashlib.sha256(Path(kernels.kernels.__file__).read_bytes()).digest()
    assert set(cache_stamps(kernels.kernels).values()) == {solve}


def test_a_gain_changed_between_runs_is_read_by_both_paths():
    case = {c.key: c for c in following_cases.report_cases()}["corner_pass"]
    follower = case.follower()
    follower.run(case.q0, 0.05, case.dt, progress=False)
    follower.gain = 3.0
    q0 = case.q0 + 1e-3  # a small start error, which the gain removes
    compiled = follower.run(q0, 0.3, case.dt, progress=False)
    with python_path(follower):
        reference = follower.run(q0, 0.3, case.dt, progress=False)
    _assert_same_runs(compiled, reference)
    ratio = compiled.position_error[50] / compiled.position_error[0]
    assert ratio == pytest.approx(math.exp(-3.0 * 50 * case.dt), rel=1e-3)
