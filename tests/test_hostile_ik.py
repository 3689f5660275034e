"""Garbage into the position IK, the arm angle and its velocity-level coupling.

As ``tests/test_hostile_fuzz.py``: each test draws arguments from a pool of hostile values
(strings, None, ragged lists, NaN, +-inf, 1e308, denormals, complex numbers, bools, dicts,
arrays of the wrong shape and arrays of the right shape with extreme entries) mixed with valid
ones. A call either returns, and then every float it returns is finite (an :class:`IKBatch`
may hold NaN rows, but only where its status says the row has no answer), or raises an
SrsikError subclass. Anything else fails the test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import srsik
from srsik.exceptions import SrsikError
from srsik.paths.commands import CommandSample
from test_hostile_fuzz import ENTRIES, FUZZ, GARBAGE, SCALARS, _call, _finite

IIWA = srsik.SRSArm.kuka_iiwa14()
PAPER = srsik.SRSArm.paper()
Q = np.radians([30.0, 40.0, -20.0, -70.0, 10.0, 50.0, 0.0])
POSE = IIWA.fk(Q)
PSI = srsik.arm_angle(IIWA, Q)
SIGNS = srsik.branch(IIWA, Q)
TWIST = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.1])
BACKENDS = st.sampled_from(["compiled", "numpy"])


def _poses(count: int) -> st.SearchStrategy:
    """(count, 4, 4) stacks of the valid pose with a few entries replaced by extremes."""
    cells = st.tuples(st.integers(0, count - 1), st.integers(0, 3), st.integers(0, 3), ENTRIES)

    def build(changes: list) -> np.ndarray:
        poses = np.stack([POSE] * count)
        for k, i, j, value in changes:
            poses[k, i, j] = value
        return poses

    return st.lists(cells, max_size=2).map(build)


def _pose() -> st.SearchStrategy:
    return _poses(1).map(lambda stack: np.ascontiguousarray(stack[0]))


POSE_LIKE = st.one_of(GARBAGE, _pose(), _poses(3), st.just(POSE))
BRANCH_LIKE = st.one_of(
    GARBAGE,
    st.sampled_from(srsik.position_ik.BRANCHES),
    st.sampled_from(
        [
            [1, -1, 1],
            np.array([1, -1, 1]),
            (1.0, -1.0, 1.0),
            (True, -1, 1),
            (1, 0, 1),
            (1, -1, 1, 1),
            (np.int64(1), np.int64(-1), np.int64(1)),
            "+-+",
        ]
    ),
)
ANGLE_LIKE = st.one_of(SCALARS, GARBAGE, st.floats(-10.0, 10.0), st.just(PSI))
# Configurations at or next to every set where psi or the branch is undefined.
EDGE_Q = {
    "elbow straight": np.array([0.3, 0.7, 0.2, 0.0, 0.1, 0.4, 0.0]),
    "elbow nearly straight": np.array([0.3, 0.7, 0.2, 1e-13, 0.1, 0.4, 0.0]),
    "shoulder S2 = 0": np.array([0.3, 0.0, 0.2, -1.0, 0.1, 0.4, 0.0]),
    "wrist S6 = 0": np.array([0.3, 0.7, 0.2, -1.0, 0.1, 0.0, 0.0]),
    "wrist on the joint-1 axis": np.array([0.3, 0.5, 0.0, -1.0, 0.0, 0.4, 0.0]),
    "at the limits": np.radians([169.99, 119.99, -169.99, -119.99, 169.99, 119.99, 174.99]),
    "beyond the limits": np.radians([200.0, 130.0, 0.0, -125.0, 0.0, 10.0, 0.0]),
    "huge": np.full(7, 1e100),
}
Q_LIKE = st.one_of(GARBAGE, st.sampled_from(list(EDGE_Q.values())), st.just(Q))


def _batch_ok(batch: srsik.IKBatch) -> None:
    """An IKBatch: finite joints on every row with status ok, NaN only on the others."""
    assert batch.status.shape == (len(batch.q),)
    assert np.all(np.isfinite(batch.q[batch.ok])), batch
    assert set(batch.reasons()) <= set(srsik.position_ik.batch.STATUS)


def _interval_list(value: object) -> None:
    assert isinstance(value, list)
    for low, high in value:  # type: ignore[attr-defined]
        assert -math.pi <= low <= high <= math.pi, value


@FUZZ
@given(q=Q_LIKE, arm=st.sampled_from([IIWA, PAPER]))
def test_arm_angle_and_branch(q, arm):
    psi = _call(lambda: srsik.arm_angle(arm, q))
    if psi is not None:
        assert isinstance(psi, float) and -math.pi < psi <= math.pi
    signs = _call(lambda: srsik.branch(arm, q))
    if signs is not None:
        assert signs in srsik.position_ik.BRANCHES
    _call(lambda: srsik.arm_angle_jacobian(arm, q))
    _call(lambda: srsik.arm_angle(q, arm))


@FUZZ
@given(pose=POSE_LIKE, psi=ANGLE_LIKE, signs=BRANCH_LIKE, backend=BACKENDS)
def test_ik_and_ik_all(pose, psi, signs, backend):
    q = _call(lambda: srsik.ik(IIWA, pose, psi, signs, backend=backend))
    if q is not None:
        assert np.shape(q) == (7,)
    solutions = _call(lambda: srsik.ik_all(IIWA, pose, psi, backend=backend))
    if solutions is not None:
        assert len(solutions) <= 8
        for branch, joints in solutions:
            assert branch in srsik.position_ik.BRANCHES and _finite(joints)
    intervals = _call(lambda: srsik.feasible_arm_angles(IIWA, pose, signs, backend=backend))
    if intervals is not None:
        _interval_list(intervals)


@FUZZ
@given(backend=GARBAGE, other=GARBAGE)
def test_backend_and_threads_arguments(backend, other):
    _call(lambda: srsik.ik(IIWA, POSE, PSI, SIGNS, backend=backend))
    _call(lambda: srsik.ik_all(IIWA, POSE, PSI, backend=backend))
    _call(lambda: srsik.feasible_arm_angles(IIWA, POSE, SIGNS, backend=backend))
    poses = np.stack([POSE] * 4)
    for batch in (
        _call(lambda: srsik.ik_batch(IIWA, poses, PSI, SIGNS, backend=backend)),
        _call(lambda: srsik.ik_batch(IIWA, poses, PSI, SIGNS, threads=other)),
        _call(lambda: srsik.ik_batch(IIWA, poses, PSI, SIGNS, backend=backend, threads=other)),
    ):
        if batch is not None:
            _batch_ok(batch)
    _call(lambda: srsik.ik_path(IIWA, poses, PSI, Q, backend=backend).q)
    _call(lambda: srsik.SingularityConsistentSolver(IIWA, backend=backend))
    _call(lambda: srsik.ik(other, POSE, PSI, SIGNS))
    _call(lambda: srsik.feasible_arm_angles(other, POSE, SIGNS))
    _call(lambda: srsik.ik_batch(other, poses, PSI, SIGNS))


@FUZZ
@given(
    poses=st.one_of(GARBAGE, _poses(1), _poses(5)),
    psi=st.one_of(ANGLE_LIKE, st.lists(ENTRIES, min_size=5, max_size=5).map(np.array)),
    signs=BRANCH_LIKE,
    backend=BACKENDS,
    threads=st.sampled_from([None, 1, 2]),
)
def test_ik_batch(poses, psi, signs, backend, threads):
    batch = _call(lambda: srsik.ik_batch(IIWA, poses, psi, signs, backend=backend, threads=threads))
    if batch is not None:
        _batch_ok(batch)


@FUZZ
@given(
    poses=st.one_of(GARBAGE, _poses(1), _poses(4)),
    psi=st.one_of(ANGLE_LIKE, st.lists(ENTRIES, min_size=4, max_size=4).map(np.array)),
    start=st.one_of(BRANCH_LIKE, Q_LIKE),
    # An array of more than one entry as ``convention`` is a known bug: the explicit case below.
    convention=st.one_of(
        st.sampled_from(["continued", "srsik"]),
        GARBAGE.filter(lambda value: not (isinstance(value, np.ndarray) and value.size > 1)),
    ),
    bound=st.one_of(st.none(), SCALARS, GARBAGE),
    backend=BACKENDS,
)
def test_ik_path(poses, psi, start, convention, bound, backend):
    path = _call(lambda: srsik.ik_path(IIWA, poses, psi, start, backend=backend))
    if path is not None:
        assert path.q.shape == (len(path.arm_angles), 7) and _finite(path.max_joint_step)
    _call(lambda: srsik.ik_path(IIWA, poses, psi, start, convention=convention).q)
    valid = np.stack([POSE] * 3)
    for name in ("max_position_step", "max_rotation_step", "max_arm_angle_step"):
        _call(lambda name=name: srsik.ik_path(IIWA, valid, PSI, Q, **{name: bound}).q)
    _call(lambda: srsik.ik_path(IIWA, valid, PSI, Q, max_joint_step=bound).q)


@pytest.mark.parametrize("convention", [np.array([1.0, 2.0]), np.eye(3)], ids=["(2,)", "(3, 3)"])
def test_ik_path_refuses_an_array_convention(convention):
    with pytest.raises(SrsikError):
        srsik.ik_path(IIWA, np.stack([POSE] * 3), PSI, Q, convention=convention)


@FUZZ
@given(q=Q_LIKE, target=ANGLE_LIKE, gain=st.one_of(SCALARS, GARBAGE))
def test_arm_angle_feedback(q, target, gain):
    rate = _call(lambda: srsik.arm_angle_feedback(IIWA, q, target, gain, target_elbow=1))
    if rate is not None:
        assert isinstance(rate, float)
    _call(lambda: srsik.arm_angle_feedback(IIWA, Q, target, 5.0, target_elbow=1))
    _call(lambda: srsik.arm_angle_feedback(IIWA, Q, PSI, gain, target_elbow=1))
    _call(lambda: srsik.arm_angle_feedback(target, Q, PSI, 5.0, target_elbow=1))


@FUZZ
@given(
    q=Q_LIKE,
    twist=st.one_of(GARBAGE, st.just(TWIST)),
    rate=st.one_of(SCALARS, GARBAGE, st.sampled_from([0.2, -0.2, 1e6, -1e300, 5e-324])),
    speed=st.one_of(SCALARS, GARBAGE),
    backend=BACKENDS,
    arm=st.sampled_from([IIWA, PAPER]),
)
def test_solve_with_arm_angle_rate(q, twist, rate, speed, backend, arm):
    # A fresh solver for every call: a solver follows the elbow branch of its first q, and a
    # q on the other branch is (by design) a ReversalWarning, which the tests turn into errors.
    def fresh(**options):
        return srsik.SingularityConsistentSolver(arm, backend=backend, **options)

    for args in ((q, twist), (Q, TWIST), (q, TWIST), (Q, twist)):
        solution = _call(lambda args=args: fresh().solve(*args, arm_angle_rate=rate))
        if solution is not None:
            assert _finite(solution.qdot) and _finite(solution.arm_angle_rate)
    _call(lambda: fresh().solve(Q, TWIST, arm_angle_rate=0.2, self_motion_rate=rate).qdot)
    if _call(lambda: fresh(arm_angle_self_motion_speed=speed)) is not None:
        for value in (0.2, rate):
            solution = _call(
                lambda value=value: fresh(arm_angle_self_motion_speed=speed).solve(
                    q, TWIST, arm_angle_rate=value
                )
            )
            if solution is not None:
                assert _finite(solution.qdot) and _finite(solution.arm_angle_rate)
    path = srsik.SingularityConsistentSolver(arm, rule="path_factor", backend=backend)
    _call(lambda: path.solve(Q, TWIST, radial_velocity_over_s4=0.0, arm_angle_rate=rate).qdot)


@FUZZ
@given(
    q=st.sampled_from(sorted(EDGE_Q)),
    rate=st.sampled_from([0.0, 0.2, -5.0, 1e6, 1e100, 5e-324]),
    size=st.sampled_from([0.0, 1.0, 1e100, 1e-300]),
    backend=BACKENDS,
)
def test_arm_angle_rate_near_undefined_sets(q, rate, size, backend):
    """Next to every set where psi, the branch or the decomposition is undefined: refused, or
    finite rates and a finite achieved arm-angle rate."""
    for arm in (IIWA, PAPER):
        solver = srsik.SingularityConsistentSolver(arm, backend=backend)
        solution = _call(
            lambda solver=solver: solver.solve(EDGE_Q[q], size * TWIST, arm_angle_rate=rate)
        )
        if solution is not None:
            assert _finite(solution.qdot) and _finite(solution.arm_angle_rate)
        _call(lambda arm=arm: srsik.arm_angle_feedback(arm, EDGE_Q[q], 0.0, 5.0, target_elbow=1))
        _call(lambda arm=arm: srsik.ArmAngleInterval(arm).rate(EDGE_Q[q]))


@FUZZ
@given(
    margin=st.one_of(SCALARS, GARBAGE, st.sampled_from([0.0, 0.2, math.pi, 3.14])),
    gain=st.one_of(SCALARS, GARBAGE),
    max_rate=st.one_of(st.none(), SCALARS, GARBAGE),
    q=Q_LIKE,
    command=st.one_of(GARBAGE, st.just(srsik.ConstantTwist(TWIST))),
)
def test_arm_angle_interval(margin, gain, max_rate, q, command):
    for arm in (IIWA, PAPER):
        _call(lambda arm=arm: srsik.ArmAngleInterval(arm, margin=margin))
        _call(lambda arm=arm: srsik.ArmAngleInterval(arm, gain=gain))
        _call(lambda arm=arm: srsik.ArmAngleInterval(arm, max_rate=max_rate))
        policy = _call(
            lambda arm=arm: srsik.ArmAngleInterval(arm, margin=margin, gain=gain, max_rate=max_rate)
        )
        if policy is None:
            policy = srsik.ArmAngleInterval(arm)
        _call(lambda policy=policy: repr(policy))
        intervals = _call(lambda policy=policy: policy.intervals(q))
        if intervals is not None:
            _interval_list(intervals)
        rate = _call(lambda policy=policy: policy.rate(q))
        if rate is not None:
            assert isinstance(rate, float)
        wrapped = _call(lambda policy=policy: policy.command(command))
        if wrapped is not None:
            sample = _call(lambda wrapped=wrapped: wrapped(0.0, q))
            if sample is not None:
                assert _finite(sample.value) and _finite(sample.arm_angle_rate)
    _call(lambda: srsik.ArmAngleInterval(margin))
    _call(lambda: srsik.ArmAngleCommand(margin, srsik.ConstantTwist(TWIST)))


@FUZZ
@given(value=st.one_of(GARBAGE, st.just(TWIST)), rate=st.one_of(SCALARS, GARBAGE))
def test_command_sample_and_simulate(value, rate):
    sample = _call(lambda: CommandSample(value, arm_angle_rate=rate))
    if sample is not None:
        assert sample.arm_angle_rate is None or math.isfinite(sample.arm_angle_rate)
    for backend in ("compiled", "numpy"):
        solver = srsik.SingularityConsistentSolver(IIWA, backend=backend)
        _call(
            lambda solver=solver: (
                srsik.simulate(
                    solver,
                    Q,
                    lambda t, q: CommandSample(value, arm_angle_rate=rate),
                    0.01,
                    5e-3,
                    progress=False,
                ).q
            )
        )
    # A solver without arm_angle_rate: refused with an SrsikError, not a TypeError.
    _call(
        lambda: (
            srsik.simulate(
                srsik.PseudoinverseSolver(IIWA),
                Q,
                lambda t, q: CommandSample(TWIST, arm_angle_rate=0.1),
                0.01,
                5e-3,
                progress=False,
            ).q
        )
    )


# At S6 = 0 (S2 = 0) exactly the unit self-motion is the wrist's (shoulder's) own null motion,
# joints 5 and 7 (1 and 3) turning against each other: J_psi . n = 0, no self-motion turns the
# elbow (docs/derivation.md section 27). Round-off gives J_psi . n = 0.0 on one backend and
# -4.9e-17 on the other.
AXES_ALIGNED = {
    "S6 = 0": np.array([0.3, 0.7, 0.2, -1.2, 0.1, 0.0, 0.0]),
    "S2 = 0": np.array([0.3, 0.0, 0.2, -1.2, 0.1, 0.8, 0.0]),
}


def test_backends_agree_with_an_arm_angle_rate_at_the_wrist_singularity():
    q = AXES_ALIGNED["S6 = 0"]
    rates = [
        srsik.SingularityConsistentSolver(IIWA, backend=backend)
        .solve(q, TWIST, arm_angle_rate=0.5)
        .qdot
        for backend in ("compiled", "numpy")
    ]
    np.testing.assert_allclose(rates[0], rates[1], atol=1e-9)


@pytest.mark.parametrize("where", sorted(AXES_ALIGNED))
@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_a_self_motion_that_cannot_turn_the_elbow_is_not_applied(where, backend):
    q = AXES_ALIGNED[where]
    solver = srsik.SingularityConsistentSolver(IIWA, backend=backend)
    plain = srsik.SingularityConsistentSolver(IIWA, backend=backend, limits=None)
    held = solver.solve(q, np.zeros(6), arm_angle_rate=0.5)
    null = plain.solve(q, np.zeros(6), self_motion_rate=1.0).qdot
    gradient = srsik.arm_angle_jacobian(IIWA, q)
    assert abs(gradient @ null) < 1e-15  # the premise: this self-motion does not turn psi
    assert abs(held.arm_angle_rate) < 1e-12  # nothing is achieved ...
    assert np.linalg.norm(held.qdot) < 1e-9  # ... so nothing should move


def test_nan_arm_angle_is_refused_on_both_backends():
    for backend in ("compiled", "numpy"):
        for value in (math.nan, math.inf, 1e308):
            solution = _call(
                lambda value=value, backend=backend: srsik.ik(
                    IIWA, POSE, value, SIGNS, backend=backend
                )
            )
            if value != 1e308:
                assert solution is None, (backend, value)
