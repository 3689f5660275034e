"""Bad inputs raise the documented exceptions, with the argument named in the message."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik import exceptions as exc
from srsik.method import decomposition as dec

ARM = srsik.SRSArm.paper()
Q = np.radians([70, 20, 20, 50, 50, 20, 0])
TWIST = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])


def solvers():
    arm = srsik.SRSArm.paper()
    return [
        srsik.SingularityConsistentSolver(arm),
        srsik.PseudoinverseSolver(arm),
        srsik.DampedLeastSquaresSolver(arm, adaptive=True),
    ]


def test_hierarchy():
    for cls in (exc.ShapeError, exc.NonFiniteError, exc.DtypeError):
        assert issubclass(cls, exc.InvalidInputError)
    assert issubclass(exc.InvalidInputError, exc.SrsikError)
    assert issubclass(exc.InvalidInputError, ValueError)
    assert issubclass(exc.DtypeError, TypeError)
    assert issubclass(exc.InvalidParameterError, exc.SrsikError)
    assert issubclass(exc.UnsupportedConfigurationError, exc.SrsikError)


@pytest.mark.parametrize("solver", solvers(), ids=lambda s: s.name)
@pytest.mark.parametrize(
    "q, twist, error, fragment",
    [
        (Q[:6], TWIST, exc.ShapeError, r"q: expected shape \(7,\), got \(6,\)"),
        (Q.reshape(7, 1), TWIST, exc.ShapeError, r"q: expected shape \(7,\), got \(7, 1\)"),
        (Q, TWIST[:5], exc.ShapeError, r"twist: expected shape \(6,\)"),
        (np.where(np.arange(7) == 2, np.nan, Q), TWIST, exc.NonFiniteError, r"q: .*index \[2\]"),
        (Q, np.where(np.arange(6) == 4, np.inf, TWIST), exc.NonFiniteError, r"twist: .*\[4\]"),
        (Q.astype(complex), TWIST, exc.DtypeError, r"q: expected real numbers, got dtype complex"),
        (["a"] * 7, TWIST, exc.DtypeError, "q: expected real numbers"),
        (Q, [True] * 6, exc.DtypeError, "twist: expected real numbers, got dtype bool"),
        (None, TWIST, exc.DtypeError, "q: expected real numbers"),
    ],
)
def test_bad_inputs(solver, q, twist, error, fragment):
    with pytest.raises(error, match=fragment) as info:
        solver.solve(q, twist)
    assert info.value.argument in ("q", "twist")


def test_integer_inputs_are_accepted():
    solution = srsik.SingularityConsistentSolver(srsik.SRSArm.paper()).solve(
        [1, 1, 1, 1, 1, 1, 1], [0, 1, 0, 0, 0, 0]
    )
    assert solution.qdot.dtype == np.float64


@pytest.mark.parametrize(
    "make, fragment",
    [
        (lambda arm: srsik.SingularityConsistentSolver(arm, n=0), "n=0"),
        (lambda arm: srsik.SingularityConsistentSolver(arm, n=2.0), "n=2.0"),
        (lambda arm: srsik.SingularityConsistentSolver(arm, elbow_sign=0), "elbow_sign=0"),
        (lambda arm: srsik.SingularityConsistentSolver(arm, elbow_sign=True), "elbow_sign"),
        (lambda arm: srsik.SingularityConsistentSolver("arm"), "arm='arm'"),
        (lambda arm: srsik.SingularityConsistentSolver(arm, regularization=0.1), "regularization"),
        (lambda arm: srsik.PositioningSolver(arm, rule="fast"), "rule='fast'"),
        (lambda arm: srsik.DampedLeastSquaresSolver(arm, damping=0.0), "damping=0.0"),
        (lambda arm: srsik.DampedLeastSquaresSolver(arm, damping=-1), "damping=-1"),
        (lambda arm: srsik.DampedLeastSquaresSolver(arm, adaptive=1), "adaptive=1"),
        (lambda arm: srsik.PseudoinverseSolver(arm, subchain="wrist"), "subchain='wrist'"),
        (lambda arm: srsik.Regularization(wrist=float("nan")), "wrist=nan"),
    ],
)
def test_bad_parameters(make, fragment):
    with pytest.raises(exc.InvalidParameterError, match=fragment):
        make(srsik.SRSArm.paper())


def test_bad_self_motion_rate():
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper())
    with pytest.raises(exc.NonFiniteError, match="self_motion_rate"):
        solver.solve(Q, TWIST, self_motion_rate=float("nan"))
    with pytest.raises(exc.ShapeError, match="self_motion_rate"):
        solver.solve(Q, TWIST, self_motion_rate=[1.0, 2.0])


def test_positioning_solver_shapes():
    solver = srsik.PositioningSolver(srsik.SRSArm.paper())
    with pytest.raises(exc.ShapeError, match=r"q: expected shape \(4,\) or \(7,\)"):
        solver.solve(Q[:5], [0, 0, 0])
    with pytest.raises(exc.ShapeError, match="wrist_velocity"):
        solver.solve(Q[:4], TWIST)


@pytest.mark.parametrize(
    "q, kind",
    [
        (np.zeros(7), "north_pole"),
        (np.array([0.3, 0.0, np.pi / 2, 0.8, 0.1, 0.5, 0.0]), "internal"),
    ],
)
def test_unsupported_configurations_are_refused_with_their_name(q, kind):
    with pytest.raises(exc.UnsupportedConfigurationError) as info:
        srsik.SingularityConsistentSolver(srsik.SRSArm.paper()).solve(q, TWIST)
    assert info.value.kind == kind
    assert kind in str(info.value)
    assert np.array_equal(info.value.q, q)


def test_baselines_do_not_refuse_the_north_pole():
    """The baselines have no decomposition to break; they answer (with their own issues)."""
    solution = srsik.DampedLeastSquaresSolver(srsik.SRSArm.paper()).solve(np.zeros(7), TWIST)
    assert np.all(np.isfinite(solution.qdot))


@pytest.mark.parametrize(
    "call, error, fragment",
    [
        (lambda: srsik.classify(None, Q), exc.InvalidParameterError, "arm=None"),
        (lambda: srsik.singularity_measures("arm", Q), exc.InvalidParameterError, "arm='arm'"),
        (lambda: srsik.arm_state(None, Q), exc.InvalidParameterError, "arm=None"),
        (
            lambda: srsik.classify(ARM, Q, tolerance=float("nan")),
            exc.InvalidParameterError,
            "tolerance=nan",
        ),
        (lambda: srsik.classify(ARM, Q, tolerance=-1), exc.InvalidParameterError, "tolerance=-1"),
        (lambda: srsik.classify(ARM, Q, n=0), exc.InvalidParameterError, "n=0"),
        (lambda: ARM.shoulder_wrist_distance(float("nan")), exc.NonFiniteError, "q4"),
        (lambda: ARM.shoulder_wrist_distance("x"), exc.DtypeError, "q4"),
        (
            lambda: dec.complete_solution(
                srsik.arm_state(ARM, Q[:4]), TWIST, scale=1.0, scale_over_s4=1.0
            ),
            exc.InvalidInputError,
            "7-joint",
        ),
        (
            lambda: dec.complete_solution(
                srsik.arm_state(ARM, Q), np.full(6, np.nan), scale=1.0, scale_over_s4=1.0
            ),
            exc.NonFiniteError,
            "twist",
        ),
        (
            lambda: dec.positioning_solution(
                srsik.arm_state(ARM, Q), [0.1, 0.2], radial_rate_over_s4=1.0
            ),
            exc.ShapeError,
            "wrist_velocity_w",
        ),
        (
            lambda: dec.nonsingular_component(srsik.arm_state(ARM, Q), [0.1]),
            exc.ShapeError,
            "tangential_velocity",
        ),
        (lambda: srsik.Regularization(wrist=1e200), exc.InvalidParameterError, "wrist=1e"),
        (lambda: srsik.Regularization(shoulder=0), exc.InvalidParameterError, "shoulder=0"),
        (
            lambda: srsik.DampedLeastSquaresSolver(ARM, damping=1e200),
            exc.InvalidParameterError,
            "damping",
        ),
        (
            lambda: srsik.SingularityConsistentSolver(ARM, elbow_sign=np.array([1, 1])),
            exc.InvalidParameterError,
            "elbow_sign",
        ),
        (
            lambda: srsik.PositioningSolver(ARM, rule="path_factor").solve(
                Q[:4], [0.1, 0.0, 0.0], radial_velocity_over_s4=float("nan")
            ),
            exc.NonFiniteError,
            "radial_velocity_over_s4",
        ),
    ],
)
def test_bad_inputs_to_lower_level_functions(call, error, fragment):
    with pytest.raises(error, match=fragment):
        call()


@pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")
def test_numpy_integers_are_accepted_as_parameters():
    solver = srsik.SingularityConsistentSolver(ARM, n=np.int64(3), elbow_sign=np.int8(-1))
    assert (solver.n, solver.elbow_sign) == (3, -1)
    assert np.all(np.isfinite(solver.solve(Q.astype(np.float32), TWIST).qdot))


@pytest.mark.parametrize(
    "error",
    [
        exc.InvalidInputError("q", "bad"),
        exc.ShapeError("q", "(7,)", (6,)),
        exc.NonFiniteError("twist", (1, 2)),
        exc.DtypeError("q", np.dtype(complex)),
        exc.InvalidParameterError("dt", -1.0, "must be > 0"),
        exc.UnsupportedConfigurationError("north_pole", np.zeros(7), "detail"),
    ],
)
def test_exceptions_survive_pickling(error):
    """Errors raised in worker processes must reach the user intact."""
    import pickle

    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error) and str(copy) == str(error)


# ------------------------------------------------------------------ hostile input everywhere
BACKENDS = ("compiled", "numpy")


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("size", [1e308, 1e160, -1e101])
def test_a_huge_twist_is_refused_on_both_backends(backend, size):
    solver = srsik.SingularityConsistentSolver(ARM, backend=backend)
    twist = TWIST.copy()
    twist[3] = size
    with pytest.raises(exc.MagnitudeError, match=r"twist: entries at index \[3\] exceed 1e\+100"):
        solver.solve(Q, twist)
    with pytest.raises(exc.MagnitudeError, match=r"twists\[1\]: entries at index \[3\]"):
        solver.solve_batch(np.stack([Q, Q]), np.stack([TWIST, twist]))
    with pytest.raises(exc.MagnitudeError, match="self_motion_rate"):
        solver.solve(Q, TWIST, self_motion_rate=size)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_twist_at_the_bound_gives_the_scaled_rates(backend):
    """The paper arm has no limits, so the rates are homogeneous in the twist: 1e100 times the
    twist gives 1e100 times the rates, finite, with no overflow on the way."""
    solver = srsik.SingularityConsistentSolver(ARM, backend=backend)
    unit = solver.solve(Q, TWIST)
    huge = solver.solve(Q, 1e100 * TWIST)
    assert np.all(np.isfinite(huge.qdot))
    np.testing.assert_allclose(huge.qdot, 1e100 * unit.qdot, rtol=1e-12, atol=0.0)
    assert huge.scale == unit.scale


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"d_se": 1e150, "d_ew": 1e150}, r"d_se=1e\+150: must be <= 1e\+06 m"),
        ({"d_se": 1e160, "d_ew": 1e160}, r"d_se=1e\+160: must be <= 1e\+06 m"),
        ({"d_ew": 5e-324}, r"d_ew=5e-324: must be >= 1e-06 m"),
        ({"d_wf": 9e-7}, r"d_wf=9e-07: must be >= 1e-06 m"),
        ({"d_bs": 5e-324}, r"d_bs=5e-324: must be >= 1e-06 m \(or 0\)"),
        ({"d_bs": 2e6}, r"d_bs=2000000.0: must be <= 1e\+06 m"),
        ({"d_se": 10**400}, "d_se=1000.*: must be finite"),
        ({"joint_offsets": (1e101,) + (0.0,) * 6}, r"joint_offsets=1e\+101: must be within"),
        ({"base_pose": np.r_[np.c_[np.eye(3), [1e7, 0, 0]], [[0, 0, 0, 1]]]}, "within 1e\\+06 m"),
        ({"velocity_limits": (5e-324,) * 7}, r"velocity_limits=.*>= 1e-6 rad/s"),
        ({"position_limits": ((0.0, 1e-300),) * 7}, r"position_limits=.*at least 1e-6 apart"),
    ],
)
def test_arm_numbers_outside_the_valid_range_are_refused(kwargs, fragment):
    with pytest.raises(exc.InvalidParameterError, match=fragment):
        srsik.SRSArm(**kwargs)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", [1e6 / 0.5, 1e-6 / 0.08])
def test_arms_at_the_ends_of_the_length_range_solve_like_the_paper_arm(backend, k):
    """Geometric similarity: an arm k times as large, commanded with k times the linear
    velocity and the same angular velocity, turns its joints at the same rates."""
    big = srsik.SRSArm(d_se=0.45 * k, d_ew=0.5 * k, d_wf=0.08 * k)
    scaled = np.r_[k * TWIST[:3], TWIST[3:]]
    qdot = srsik.SingularityConsistentSolver(big, backend=backend).solve(Q, scaled).qdot
    reference = srsik.SingularityConsistentSolver(ARM, backend=backend).solve(Q, TWIST).qdot
    np.testing.assert_allclose(qdot, reference, rtol=1e-9, atol=1e-9 * np.abs(reference).max())


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_ragged_q_is_a_shape_error(backend):
    ragged = [0.1, [0.2, 0.3], 0.4, 0.5, 0.6, 0.7, 0.8]
    fragment = r"q: expected shape \(7,\), got ragged"
    with pytest.raises(exc.ShapeError, match=fragment):
        srsik.SingularityConsistentSolver(ARM, backend=backend).solve(ragged, TWIST)
    with pytest.raises(exc.ShapeError, match=fragment):
        srsik.PseudoinverseSolver(ARM, backend=backend).solve(ragged, TWIST)
    with pytest.raises(exc.ShapeError, match=fragment):
        ARM.fk(ragged)
    with pytest.raises(exc.ShapeError, match=r"q: expected shape \(N, 7\), got ragged"):
        ARM.fk_batch([Q, Q[:6]])


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"tip_rotation": "eye"}, "tip_rotation='eye': must be real numbers"),
        ({"base_pose": [[1, 0, 0, 0], [0, 1, 0]]}, "base_pose=.*ragged"),
        ({"position_limits": "abc"}, "position_limits='abc': must be real numbers"),
        ({"position_limits": [(-1, 1)] * 6 + [("a", 1)]}, "position_limits=.*real numbers"),
        ({"velocity_limits": [1.0] * 6 + ["x"]}, "velocity_limits=.*real numbers"),
        ({"joint_signs": "1111111"}, "joint_signs='1111111': must be real numbers"),
        ({"joint_signs": (True,) * 7}, "joint_signs=.*real numbers, not bool"),
        ({"joint_offsets": [0.0] * 6 + [1j]}, "joint_offsets=.*real numbers, not complex"),
        ({"name": None}, "name=None: must be a str"),
    ],
)
def test_arm_fields_of_the_wrong_kind_are_refused(kwargs, fragment):
    with pytest.raises(exc.InvalidParameterError, match=fragment):
        srsik.SRSArm(**kwargs)


def test_wrist_center_from_flange_checks_the_pose():
    iiwa = srsik.SRSArm.kuka_iiwa14(
        tip_rotation=srsik.model.rotations.rot_z(0.3), base_pose=srsik.SRSArm.paper().fk(Q)
    )
    q = np.radians([10, 40, -20, -60, 30, 50, 10])
    # Independent evidence: the wrist centre of the forward kinematics itself.
    np.testing.assert_allclose(
        iiwa.wrist_center_from_flange(iiwa.fk(q)), iiwa.wrist_center(q), atol=1e-12
    )
    with pytest.raises(exc.NonFiniteError, match=r"pose: contains NaN or inf at index \[0"):
        ARM.wrist_center_from_flange(np.full((4, 4), np.nan))
    with pytest.raises(exc.ShapeError, match=r"pose: expected shape \(4, 4\), got \(3, 3\)"):
        ARM.wrist_center_from_flange(np.eye(3))
    sheared = np.eye(4)
    sheared[0, 1] = 0.1
    with pytest.raises(exc.InvalidInputError, match="pose: rotation block is not a rotation"):
        ARM.wrist_center_from_flange(sheared)
    projective = np.eye(4)
    projective[3, 0] = 1.0
    with pytest.raises(exc.InvalidInputError, match="pose: last row must be 0 0 0 1"):
        ARM.wrist_center_from_flange(projective)


def test_paths_followers_and_exports_check_their_objects():
    solver = srsik.SingularityConsistentSolver(ARM)
    with pytest.raises(exc.InvalidParameterError, match="path=None: must be a flange path"):
        srsik.PathFollower(solver, None, 0.1)
    with pytest.raises(exc.InvalidParameterError, match=r"segments\[0\]=1: must be a flange"):
        srsik.CompositePath([1, 2])
    with pytest.raises(exc.InvalidParameterError, match="segments=5: must be a sequence"):
        srsik.CompositePath(5)
    with pytest.raises(exc.InvalidParameterError, match="arm=None: must be an srsik.SRSArm"):
        srsik.to_urdf(None)
    with pytest.raises(exc.InvalidParameterError, match="base_link=None: must be a non-empty"):
        srsik.to_urdf(ARM, base_link=None)
    with pytest.raises(exc.InvalidParameterError, match="tip_link='link3': clashes"):
        srsik.to_urdf(ARM, tip_link="link3")


def test_simulate_refuses_a_command_that_is_not_callable():
    solver = srsik.SingularityConsistentSolver(ARM)
    with pytest.raises(exc.InvalidParameterError, match="command=5: must be callable"):
        srsik.simulate(solver, Q, 5, 0.01, progress=False)
    with pytest.raises(exc.InvalidParameterError, match=r"dt=1e-09: makes .* more than 1e\+08"):
        srsik.simulate(solver, Q, srsik.ConstantTwist(TWIST), 1.0, 1e-9, progress=False)
    path = srsik.StraightPath(ARM.fk(Q), ARM.fk(Q + 0.01))
    follower = srsik.PathFollower(solver, path, 0.1, contact_samples=11)
    with pytest.raises(exc.InvalidParameterError, match=r"dt=1.0: makes .* 1e\+100 steps"):
        follower.run(Q, 1e100, 1.0, progress=False)


def test_trajectory_load_refuses_an_unrelated_archive(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, weights=np.ones(3))
    with pytest.raises(exc.TrajectoryFileError, match=r"other.npz is not a trajectory .*missing"):
        srsik.Trajectory.load(path)
    with pytest.raises(exc.InvalidParameterError, match="path=3: must be a str"):
        srsik.Trajectory.load(3)


def test_spline_path_refuses_complex_waypoints():
    points = np.array([[0.3, 0.0, 0.5], [0.35, 0.05, 0.5], [0.4, 0.0, 0.5]])
    with pytest.raises(exc.InvalidParameterError, match="(?s)positions=.*must be an array of real"):
        srsik.SplinePath(points + 1e-3j, np.eye(3))
    with pytest.raises(
        exc.InvalidParameterError, match="(?s)orientations=.*must be an array of real"
    ):
        srsik.SplinePath(points, np.eye(3) + 0j)
    with pytest.raises(exc.InvalidParameterError, match="bc_type='periodic'"):
        srsik.SplinePath(points, np.eye(3), bc_type="periodic")


def _pose_with_nan_at_half(s):
    pose = POSE_START.copy()
    pose[:3, 3] += [0.1 * s, 0.0, 0.0]
    if abs(s - 0.5) < 0.01:
        pose[0, 3] = np.nan
    return pose


POSE_START = ARM.fk(Q)


def test_callable_path_checks_what_the_callable_returns():
    with pytest.raises(exc.InvalidParameterError, match=r"(?s)pose\(s=0.0\)=.*must be a finite"):
        srsik.CallablePath(lambda s: np.full((4, 4), np.nan), 0.0, 1.0)
    with pytest.raises(exc.InvalidParameterError, match=r"(?s)pose\(s=0.0\)=.*not a rigid"):
        srsik.CallablePath(lambda s: 2.0 * np.eye(4), 0.0, 1.0)
    with pytest.raises(exc.NonFiniteError, match=r"tangent\(s=0.0\): contains NaN"):
        srsik.CallablePath(lambda s: POSE_START, 0.0, 1.0, tangent=lambda s: np.full(6, np.nan))
    path = srsik.CallablePath(_pose_with_nan_at_half, 0.0, 1.0)  # fine at both ends
    with pytest.raises(exc.InvalidParameterError, match=r"(?s)pose\(s=0.5\)=.*must be a finite"):
        path.pose(0.5)
    # The follower's contact search meets the NaN first: the error names the path's pose.
    solver = srsik.SingularityConsistentSolver(ARM)
    with pytest.raises(exc.InvalidParameterError, match=r"pose\(s=0.5"):
        srsik.PathFollower(solver, path, 0.1, contact_samples=11)


def test_find_boundary_contacts_refuses_a_nan_path():
    with pytest.raises(exc.NonFiniteError, match=r"path\(s=0.0\): contains NaN"):
        srsik.paths.boundary.find_boundary_contacts(
            ARM, lambda s: np.full((len(s), 3), np.nan), 0, 1
        )

    def late_nan(s):
        points = np.column_stack([0.5 + 0 * s, 0 * s, 0.3 + 0 * s])
        points[s > 0.75] = np.nan
        return points

    with pytest.raises(exc.NonFiniteError, match=r"path\(s=0.8\)"):
        srsik.paths.boundary.find_boundary_contacts(ARM, late_nan, 0, 1, samples=11)
    with pytest.raises(exc.ShapeError, match=r"path: expected shape \(11, 3\), got \(11, 2\)"):
        srsik.paths.boundary.find_boundary_contacts(
            ARM, lambda s: np.zeros((len(s), 2)), 0, 1, samples=11
        )


def _solutions():
    arm = srsik.SRSArm.paper()
    for backend in BACKENDS:
        yield srsik.SingularityConsistentSolver(arm, backend=backend).solve(Q, TWIST)
        yield srsik.PositioningSolver(arm, backend=backend).solve(Q[:4], TWIST[:3])
        yield srsik.PseudoinverseSolver(arm, backend=backend).solve(Q, TWIST)
        yield srsik.DampedLeastSquaresSolver(arm, backend=backend).solve(Q, TWIST)


@pytest.mark.parametrize("solution", list(_solutions()), ids=lambda s: type(s).__name__)
def test_every_array_of_a_solution_is_read_only(solution):
    qdot = solution.qdot.copy()
    for name in ("qdot", "command", "q", "achieved", "residual"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(solution, name)[0] = 1.0
    assert np.array_equal(solution.qdot, qdot)
    # The residual still describes the returned rates (Jacobian from the arm, independently).
    jacobian = ARM.jacobian(solution.q) if solution.command.shape[0] == 6 else None
    if jacobian is None:
        achieved = ARM.position_jacobian(solution.q) @ qdot[:4]
    else:
        achieved = jacobian @ qdot
    np.testing.assert_allclose(solution.residual, achieved - solution.scale * solution.command)


def test_the_region_order_is_bounded():
    with pytest.raises(exc.InvalidParameterError, match=r"n=9: must be in \[1, 8\]"):
        srsik.SingularityConsistentSolver(ARM, n=9)
    with pytest.raises(exc.InvalidParameterError, match=r"n=30: must be in \[1, 8\]"):
        srsik.PositioningSolver(ARM, n=30)


@pytest.mark.parametrize("n", range(1, 9))
def test_the_elbow_rate_bound_2_to_the_n(n):
    """Joint 4's rate for a unit radial wrist velocity is at most 2^n r_s / (d3 d5), with r_s
    from the law of cosines, and reaches the bound next to S4 = 0; the achieved wrist velocity
    (Jacobian of the arm) is the scaled command all along."""
    solver = srsik.PositioningSolver(ARM, n=n, limits=None)
    d3, d5 = ARM.d_se, ARM.d_ew
    ratios = []
    for q4 in np.concatenate([np.linspace(-3.0, 3.0, 121), [1e-9, -1e-7, 1e-5]]):
        q = np.array([0.3, 1.0, 0.4, q4])
        radial = srsik.arm_state(ARM, q).singular_direction
        solution = solver.solve(q, radial)
        r_s = math.sqrt(d3 * d3 + d5 * d5 + 2.0 * d3 * d5 * math.cos(q4))
        ratios.append(abs(solution.qdot[3]) / (2**n * r_s / (d3 * d5)))
        achieved = ARM.position_jacobian(q) @ solution.qdot
        np.testing.assert_allclose(achieved, solution.scale * radial, atol=1e-12 * 2**n)
    assert max(ratios) <= 1.0 + 1e-9
    assert max(ratios) >= 1.0 - 1e-6


def test_solve_batch_names_its_own_argument():
    solver = srsik.SingularityConsistentSolver(ARM)
    with pytest.raises(
        exc.InvalidInputError, match="radial_velocities_over_s4: only used by the path-factor"
    ):
        solver.solve_batch(Q[None], TWIST, radial_velocities_over_s4=1.0)
    path_factor = srsik.SingularityConsistentSolver(ARM, rule="path_factor")
    with pytest.raises(exc.InvalidInputError, match="radial_velocities_over_s4: required"):
        path_factor.solve_batch(Q[None], TWIST)


def test_new_exceptions_survive_pickling():
    import pickle

    for error in (
        exc.MagnitudeError("twist", (3,), 1e100),
        exc.TrajectoryFileError("x.npz", "missing ['meta']"),
        exc.ShapeError("q", "(7,)", "ragged"),
    ):
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is type(error) and str(copy) == str(error)
