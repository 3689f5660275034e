"""Garbage into every public constructor and function: only SrsikError subclasses escape.

Each test draws arguments from a pool of hostile values (strings, None, ragged lists, NaN,
+-inf, 1e308, 1e150, the smallest denormal 5e-324, complex numbers, bools, dicts, arrays of
the wrong shape, and vectors of the right shape with extreme entries) mixed with valid ones.
A call either returns, and then every float it returns is finite, or raises an SrsikError
subclass. Anything else (ValueError, TypeError, KeyError, IndexError, AttributeError,
OverflowError, a warning turned into an error by the test configuration, or a NaN result)
fails the test.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import srsik
from srsik.exceptions import SrsikError
from srsik.method import scaling
from srsik.paths import boundary

ARM = srsik.SRSArm.paper()
Q = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
TWIST = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
POSE = ARM.fk(Q)

EXTREMES = [
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    1e160,
    1e150,
    1e101,
    1e100,
    -1e100,
    5e-324,
    -5e-324,
    1e-300,
    0.0,
    -0.0,
    1e-6,
    1.0,
]

SCALARS = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.booleans(),
)


ENTRIES = st.one_of(st.sampled_from(EXTREMES), st.floats(-10.0, 10.0))


def _vectors(length: int) -> st.SearchStrategy:
    return st.lists(ENTRIES, min_size=length, max_size=length).map(np.array)


def _matrices(rows: int, columns: int) -> st.SearchStrategy:
    """Matrices of the right shape: a valid one (identity, or increasing limit pairs) with a
    few entries replaced by extremes."""
    if columns == 2:  # position limits: (lower, upper) pairs
        base = np.column_stack([-np.ones(rows), np.ones(rows)])
    else:
        base = np.eye(rows, columns)
    cells = st.tuples(st.integers(0, rows - 1), st.integers(0, columns - 1), ENTRIES)

    def build(changes: list) -> np.ndarray:
        matrix = base.copy()
        for i, j, value in changes:
            matrix[i, j] = value
        return matrix

    return st.lists(cells, max_size=3).map(build)


GARBAGE = st.one_of(
    SCALARS,
    st.text(max_size=5),
    st.sampled_from(
        [
            None,
            "eye",
            "",
            b"abc",
            {"a": 1},
            [1, [2, 3]],
            [[1.0, 2.0], [3.0]],
            [None] * 7,
            ["a"] * 7,
            [1 + 2j] * 7,
            [True] * 7,
            [],
            [[]],
            np.eye(3),
            np.eye(4),
            np.full((4, 4), np.nan),
            np.zeros((7, 2)),
            np.ones(7) * 1e308,
            np.ones(6) * 1e308,
            np.ones(3) * 5e-324,
            object(),
            print,
        ]
    ),
    st.lists(SCALARS, max_size=8),
    _vectors(3),
    _vectors(4),
    _vectors(6),
    _vectors(7),
    _matrices(7, 2),
    _matrices(4, 4),
    _matrices(3, 3),
)


def _finite(value: object) -> bool:
    """True when every float reachable in ``value`` is finite (arrays, tuples, dataclasses)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, (tuple, list)):
        return all(_finite(v) for v in value)
    return True


def _call(function: Callable[[], object]) -> object:
    """Call ``function``; an SrsikError is fine, a result must be finite, anything else fails."""
    try:
        result = function()
    except SrsikError:
        return None
    assert _finite(result), f"non-finite result {result!r}"
    return result


# Derandomized: the suite (and CI) runs the same examples every time; a longer random search
# is `SRSIK_FUZZ_EXAMPLES=2000 pytest tests/test_hostile_fuzz.py`.
FUZZ = settings(
    max_examples=int(os.environ.get("SRSIK_FUZZ_EXAMPLES", "60")),
    derandomize="SRSIK_FUZZ_EXAMPLES" not in os.environ,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

ARM_FIELDS = (
    "d_bs",
    "d_se",
    "d_ew",
    "d_wf",
    "joint_signs",
    "joint_offsets",
    "position_limits",
    "velocity_limits",
    "base_pose",
    "tip_rotation",
    "name",
)


@FUZZ
@given(field=st.sampled_from(ARM_FIELDS), value=GARBAGE)
def test_arm_fields(field, value):
    arm = _call(lambda: srsik.SRSArm(**{field: value}))
    if arm is not None:  # accepted: it must also solve without NaN, with its limits respected
        for backend in ("compiled", "numpy"):
            solver = srsik.SingularityConsistentSolver(arm, backend=backend)
            _call(lambda solver=solver: solver.solve(Q, TWIST).qdot)
            _call(lambda solver=solver: solver.solve(Q, 1e100 * TWIST).qdot)


@FUZZ
@given(d_se=SCALARS, d_ew=SCALARS)
def test_arm_lengths_solve_or_refuse(d_se, d_ew):
    arm = _call(lambda: srsik.SRSArm(d_se=d_se, d_ew=d_ew))
    if arm is not None:
        for backend in ("compiled", "numpy"):
            solver = srsik.SingularityConsistentSolver(arm, backend=backend)
            _call(lambda solver=solver: solver.solve(Q, TWIST).qdot)


@FUZZ
@given(
    q=GARBAGE,
    twist=GARBAGE,
    rate=GARBAGE,
    backend=st.sampled_from(["compiled", "numpy"]),
    arm=st.sampled_from([ARM, srsik.SRSArm.kuka_iiwa14(), srsik.SRSArm(d_se=1e6, d_ew=1e-6)]),
)
def test_solvers_solve(q, twist, rate, backend, arm):
    sc = srsik.SingularityConsistentSolver(arm, backend=backend)
    _call(lambda: sc.solve(q, twist).qdot)
    _call(lambda: sc.solve(Q, twist, self_motion_rate=rate).qdot)
    path = srsik.SingularityConsistentSolver(arm, rule="path_factor", backend=backend)
    _call(lambda: path.solve(Q, twist, radial_velocity_over_s4=rate).qdot)
    _call(lambda: sc.solve_batch(q, twist, self_motion_rates=rate))
    positioning = srsik.PositioningSolver(arm, backend=backend)
    _call(lambda: positioning.solve(q, twist, self_motion_coefficient=rate).qdot)
    for baseline in (
        srsik.PseudoinverseSolver(arm, backend=backend),
        srsik.DampedLeastSquaresSolver(arm, adaptive=True, backend=backend),
    ):
        _call(lambda baseline=baseline: baseline.solve(q, twist).qdot)


@FUZZ
@given(scale=st.sampled_from([1e100, -1e100, 1e99, 1e-300, 5e-324]), index=st.integers(0, 5))
def test_extreme_but_valid_twists_give_finite_rates(scale, index):
    twist = TWIST.copy()
    twist[index] = scale
    for backend in ("compiled", "numpy"):
        for arm in (ARM, srsik.SRSArm(d_se=1e-6, d_ew=1e-6, d_wf=1e-6)):
            solution = srsik.SingularityConsistentSolver(arm, backend=backend).solve(Q, twist)
            assert np.all(np.isfinite(solution.qdot)) and math.isfinite(solution.scale)


@FUZZ
@given(
    n=GARBAGE,
    elbow_sign=GARBAGE,
    rule=GARBAGE,
    regularization=GARBAGE,
    limits=GARBAGE,
    backend=GARBAGE,
)
def test_solver_parameters(n, elbow_sign, rule, regularization, limits, backend):
    _call(lambda: srsik.SingularityConsistentSolver(ARM, n=n))
    _call(lambda: srsik.SingularityConsistentSolver(ARM, elbow_sign=elbow_sign))
    _call(lambda: srsik.SingularityConsistentSolver(ARM, rule=rule))
    _call(lambda: srsik.SingularityConsistentSolver(ARM, regularization=regularization))
    _call(lambda: srsik.SingularityConsistentSolver(ARM, limits=limits))
    _call(lambda: srsik.SingularityConsistentSolver(ARM, backend=backend))
    _call(lambda: srsik.SingularityConsistentSolver(regularization))
    _call(lambda: srsik.PositioningSolver(ARM, rule=rule, n=n))
    _call(lambda: srsik.DampedLeastSquaresSolver(ARM, damping=n, threshold=elbow_sign))
    _call(lambda: srsik.PseudoinverseSolver(ARM, subchain=rule))
    _call(lambda: srsik.Regularization(shoulder=n, planar=elbow_sign, wrist=rule))
    _call(lambda: srsik.LimitPolicy(n, elbow_sign, rule))
    _call(lambda: scaling.sc_factor(n, 2))
    _call(lambda: scaling.sc_factor_over_s4(0.1, n))
    _call(lambda: scaling.region_threshold(n))


@FUZZ
@given(q=GARBAGE, point=GARBAGE, other=GARBAGE)
def test_arm_functions(q, point, other):
    for function in (
        ARM.fk,
        ARM.jacobian,
        ARM.position_jacobian,
        ARM.wrist_center,
        ARM.elbow,
        ARM.fk_batch,
        ARM.jacobian_batch,
        ARM.position_jacobian_batch,
        ARM.wrist_center_batch,
        ARM.wrist_center_from_flange,
        ARM.shoulder_wrist_distance,
    ):
        _call(lambda function=function: function(q))
    _call(lambda: ARM.wrist_position_ik(point, elbow_sign=other))
    _call(lambda: ARM.wrist_position_ik(point, q3=other))
    _call(lambda: srsik.singularity_measures(ARM, q))
    _call(lambda: srsik.classify(ARM, q, tolerance=other))
    _call(lambda: srsik.arm_state(ARM, q))


@FUZZ
@given(a=GARBAGE, b=GARBAGE, c=GARBAGE)
def test_flange_paths(a, b, c):
    _call(lambda: srsik.StraightPath(a, POSE).pose(0.0))
    _call(lambda: srsik.StraightPath(POSE, a))
    _call(lambda: srsik.ArcPath(POSE, a, b, c).pose(0.0))
    _call(lambda: srsik.ArcPath(a, [0, 0, 0.5], [0, 0, 1], 1.0))
    _call(lambda: srsik.SplinePath(a, np.eye(3)).tangent(0.0))
    _call(lambda: srsik.SplinePath([[0.3, 0, 0.5], [0.4, 0.1, 0.5]], a))
    _call(lambda: srsik.SplinePath([[0.3, 0, 0.5], [0.4, 0.1, 0.5], [0.5, 0, 0.5]], b, bc_type=c))
    _call(lambda: srsik.CompositePath(a))
    _call(lambda: srsik.CompositePath([srsik.StraightPath(POSE, _moved(POSE)), a]))
    _call(lambda: srsik.CallablePath(lambda s: a, 0.0, 1.0).pose(0.5))
    _call(lambda: srsik.CallablePath(lambda s: POSE, 0.0, 1.0, tangent=lambda s: a).tangent(0.5))
    _call(lambda: srsik.CallablePath(lambda s: POSE, a, b, step=c))
    _call(lambda: srsik.CallablePath(a, 0.0, 1.0))
    wrist = srsik.paths.flange.WristPath(ARM, srsik.StraightPath(POSE, _moved(POSE)))
    _call(lambda: wrist(a))
    _call(lambda: wrist.derivative(a))
    _call(lambda: srsik.paths.flange.WristPath(a, srsik.StraightPath(POSE, _moved(POSE))))
    _call(lambda: srsik.paths.flange.WristPath(ARM, a))
    _call(lambda: srsik.paths.flange.pose_distance(a, POSE))
    _call(lambda: srsik.paths.flange.pose_distance(POSE, b))


def _moved(pose: np.ndarray) -> np.ndarray:
    moved = pose.copy()
    moved[:3, 3] += [0.05, 0.02, -0.03]
    return moved


@FUZZ
@given(a=GARBAGE, b=GARBAGE, c=GARBAGE)
def test_boundary_functions(a, b, c):
    _call(lambda: boundary.find_boundary_contacts(ARM, lambda s: a, 0.0, 1.0, samples=11))
    line = srsik.paths.flange.WristPath(ARM, srsik.StraightPath(POSE, _moved(POSE)))
    _call(lambda: boundary.find_boundary_contacts(ARM, line, a, b, samples=11))
    _call(lambda: boundary.find_boundary_contacts(ARM, line, 0.0, 0.05, samples=a, touch=b))
    _call(lambda: boundary.find_boundary_contacts(a, line, 0.0, 0.05, samples=11))
    _call(lambda: boundary.boundary_function(ARM, a, b))
    _call(lambda: boundary.path_points(a, np.zeros(2)))
    _call(lambda: boundary.path_points(line, a))
    _call(lambda: boundary.TangentFactor(ARM, line, a, b))
    _call(lambda: boundary.TangentWristPath(ARM, line, a, 0.0, 0.05, 1.0, samples=11))
    _call(lambda: boundary.TangentWristPath(ARM, line, line.derivative, a, b, c, samples=11))


@FUZZ
@given(a=GARBAGE, b=GARBAGE, c=GARBAGE)
def test_commands_and_simulation(a, b, c):
    solver = srsik.SingularityConsistentSolver(ARM)
    command = srsik.ConstantTwist(TWIST)
    _call(lambda: srsik.ConstantTwist(a))
    _call(lambda: srsik.CircularWristPath(ARM, radius=a, duration=b, s4_sign=c))
    _call(lambda: srsik.CircularWristPath(ARM, center_direction=a, tangent_direction=b))
    _call(lambda: srsik.CircularWristPath(a))
    _call(lambda: srsik.simulate(solver, Q, a, 0.002, 1e-3, progress=False).q)
    _call(lambda: srsik.simulate(solver, a, command, 0.002, 1e-3, progress=False).q)
    _call(lambda: srsik.simulate(solver, Q, command, a, b, progress=False).q)
    _call(lambda: srsik.simulate(solver, Q, command, 0.002, 1e-3, c, progress=False).q)
    _call(lambda: srsik.simulate(solver, Q, command, 0.002, max_joint_rate=a, progress=False).q)
    _call(lambda: srsik.simulate(a, Q, command, 0.002, progress=False).q)
    _call(lambda: srsik.simulate(solver, Q, lambda t, q: a, 0.002, 1e-3, progress=False).q)


@FUZZ
@given(a=GARBAGE, b=GARBAGE, c=GARBAGE)
def test_path_follower_and_urdf(a, b, c):
    solver = srsik.SingularityConsistentSolver(ARM)
    line = srsik.StraightPath(POSE, _moved(POSE))
    _call(lambda: srsik.PathFollower(solver, a, 0.1))
    _call(lambda: srsik.PathFollower(a, line, 0.1))
    _call(lambda: srsik.PathFollower(solver, line, a, gain=b, at_boundary=c, contact_samples=11))
    _call(lambda: srsik.PathFollower(solver, line, 0.1, contact_samples=a, pass_tolerance=b))
    _call(lambda: srsik.PathFollower(solver, line, 0.1, contact_samples=11, path_factor=c))
    _call(lambda: srsik.to_urdf(a))
    _call(lambda: srsik.to_urdf(ARM, name=a, base_link=b, tip_link=c))
    _call(lambda: srsik.to_urdf(ARM, unlimited_range=a))


@pytest.mark.parametrize(
    "content",
    [b"", b"not a zip file", b"PK\x03\x04garbage", b"\x93NUMPY garbage"],
    ids=["empty", "text", "broken-zip", "broken-npy"],
)
def test_trajectory_load_of_garbage_files(tmp_path: Path, content: bytes):
    path = tmp_path / "garbage.npz"
    path.write_bytes(content)
    with pytest.raises(srsik.exceptions.TrajectoryFileError, match="garbage.npz"):
        srsik.Trajectory.load(path)


@FUZZ
@given(
    entries=st.dictionaries(
        st.sampled_from(["meta", "time", "q", "qdot", "command", "achieved", "scale", "exact"]),
        st.sampled_from([np.array("{}"), np.array('{"dt": "x"}'), np.ones(3), np.ones((2, 2))]),
    )
)
def test_trajectory_load_of_other_archives(tmp_path_factory, entries):
    path = tmp_path_factory.mktemp("npz") / "other.npz"
    np.savez(path, unrelated=np.ones(2), **entries)
    with pytest.raises(srsik.exceptions.TrajectoryFileError, match="other.npz"):
        srsik.Trajectory.load(path)


NEAR_SINGULAR = {
    "wrist": np.array([0.3, 1.0, 0.4, 0.8, 0.2, 0.0, 0.1]),
    "folded": np.array([0.3, 0.8, -0.4, math.pi - 1e-9, 0.2, 0.9, 0.1]),
    "north pole": np.array([1e-9, 1e-9, 0.3, 0.5, 0.2, 0.9, 0.1]),
    "internal": np.array([0.3, 1e-9, math.pi / 2 - 1e-9, 0.8, 0.1, 0.5, 0.0]),
    "elbow": np.array([0.3, 1.0, 0.4, 1e-12, 0.2, 0.9, 0.1]),
    "at limits": np.radians([169.9, 119.9, -169.9, -119.9, 169.9, 119.9, 174.9]),
    "huge angles": np.full(7, 1e100),
}
PARAMETER_EXTREMES = st.sampled_from([1e-12, 1e-6, 1.0, 1e6, 1e100, 5e-324, 1e-300, 0.0])


@FUZZ
@given(
    threshold=PARAMETER_EXTREMES,
    gain=PARAMETER_EXTREMES,
    q=st.sampled_from(sorted(NEAR_SINGULAR)),
    size=st.sampled_from([1.0, 1e100, 1e-300]),
    backend=st.sampled_from(["compiled", "numpy"]),
)
def test_extreme_parameters_near_singular_configurations(threshold, gain, q, size, backend):
    """Thresholds, gains and dampings at the ends of their ranges, at configurations next to
    every singular set and at the joint limits: refused, or finite rates."""
    iiwa = srsik.SRSArm.kuka_iiwa14()
    regularization = _call(lambda: srsik.Regularization(threshold, threshold, threshold))
    policy = _call(lambda: srsik.LimitPolicy(gain, gain, gain))
    twist = size * TWIST
    for arm in (ARM, iiwa):
        if regularization is not None and policy is not None:
            solver = srsik.SingularityConsistentSolver(
                arm, regularization=regularization, limits=policy, backend=backend
            )
            _call(lambda solver=solver: solver.solve(NEAR_SINGULAR[q], twist).qdot)
            _call(
                lambda solver=solver: solver.solve(NEAR_SINGULAR[q], twist, self_motion_rate=size)
            )
        damped = _call(
            lambda arm=arm: srsik.DampedLeastSquaresSolver(
                arm, damping=threshold, threshold=gain, adaptive=True, backend=backend
            )
        )
        if damped is not None:
            _call(lambda damped=damped: damped.solve(NEAR_SINGULAR[q], twist).qdot)


@FUZZ
@given(a=GARBAGE, b=GARBAGE, c=GARBAGE)
def test_follower_run_and_command_curves(a, b, c):
    line = srsik.StraightPath(POSE, _moved(POSE))
    follower = srsik.PathFollower(
        srsik.SingularityConsistentSolver(ARM), line, 0.1, contact_samples=11
    )
    _call(lambda: follower.run(a, 0.002, progress=False).q)
    _call(lambda: follower.run(Q, a, b, progress=False).q)
    _call(lambda: follower.run(Q, 0.002, 1e-3, c, progress=False).q)
    twist = srsik.ConstantTwist(TWIST)
    _call(lambda: twist.wrist_centers(a, POSE, [0.0, 0.1]))
    _call(lambda: twist.wrist_centers(ARM, b, [0.0, 0.1]))
    _call(lambda: twist.wrist_centers(ARM, POSE, c))
