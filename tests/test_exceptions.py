"""Bad inputs raise the documented exceptions, with the argument named in the message."""

from __future__ import annotations

import numpy as np
import pytest

import srsik
from srsik import decomposition as dec
from srsik import exceptions as exc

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
                srsik.arm_state(ARM, Q), [0.1, 0.2], sc_factor_over_s4=1.0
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
