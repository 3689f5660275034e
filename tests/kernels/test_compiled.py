"""The compiled (numba) step against the numpy reference implementation.

Both backends evaluate the same equations; the kernel in another order and with closed forms
where the reference calls an SVD (see ``srsik/compiled/kernels.py``). They must agree to round-off:
joint rates to 1e-12 relative (1e-10 where a bounded inverse acts, whose 1/threshold amplifies
round-off, plus eps / sigma_min of J-bar_omega, by which round-off turns its null vector), and
everything a Solution reports. Where the joint limits bind at a vertex of two bounds, the
self-motion speed mu there is fixed by the two joints' task rates and null components, so the
1e-12 round-off of the task rates is amplified by the vertex's conditioning in both
implementations; there the scale and binding joints must agree, mu to that amplified round-off,
the rates by no more than the mu difference, and both solutions must respect the bounds. Where
J-bar_omega's kernel is nearly a plane (S6 = 0 next to S2 = 0), round-off turns the null vector
by eps / sigma_min and a near-tie between two binding pairs of the limits may go either way;
there both solutions must respect the bounds and differ only along joint motions the flange
does not see.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import srsik
from conftest import GEOMETRIES, MAPPED, _rigid
from srsik import _kernels as compiled
from srsik._kernels import layout
from srsik.exceptions import InvalidParameterError
from srsik.method.limits import rate_bounds

# These tests solve at random configurations on a fixed elbow branch, on purpose.
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")

ARMS = {
    **GEOMETRIES,
    "mapped": MAPPED,
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    # A tool centre point off axis 7 (the kernel's lever to the TCP).
    "tool": MAPPED.with_tool(_rigid(0.9, [1.0, -2.0, 0.5], [0.1, 0.0, 0.15])),
}
RULES = ("singularity_consistent", "path_factor")


def _special_configurations(arm: srsik.SRSArm, count: int, seed: int) -> np.ndarray:
    """Random robot angles; a share of them on or near every singular set (model angles)."""
    rng = np.random.default_rng(seed)
    model = rng.uniform(-3.0, 3.0, (count, 7))
    for row, q in enumerate(model):
        case = row % 7
        if case == 1:  # the elbow: S4 = 0 and around it, stretched and folded
            q[3] = rng.choice([0.0, math.pi, -math.pi]) + rng.choice([0, 1e-12, 1e-8, 1e-4])
        elif case == 2:  # the wrist singularity exactly
            q[5] = 0.0
        elif case == 3:  # near the internal shoulder singularity (shoulder filter)
            q[1], q[2] = 1e-3 * rng.normal(), math.pi / 2 + 1e-3 * rng.normal()
        elif case == 4:  # near S6 = C5 = 0 (wrist filter)
            q[5], q[4] = 1e-3 * rng.normal(), math.pi / 2 + 1e-3 * rng.normal()
        elif case == 5:  # near the north pole
            q[1], q[3] = 1e-3 * rng.normal(), 1e-3 * rng.normal()
        elif case == 6:  # S6 = 0 next to S2 = 0: J-bar_omega's kernel nearly a plane
            q[1], q[5] = rng.choice([1e-10, -1e-7, 1e-4]), 0.0
    signs, offsets = np.array(arm.joint_signs), np.array(arm.joint_offsets)
    return _inside(arm, (model - offsets) * signs)


def _inside(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    """q clipped into the arm's position limits (outside them the solvers refuse; tested in
    test_limits.py)."""
    if arm.position_limits is None:
        return q
    return np.clip(q, arm.lower_limits, arm.upper_limits)


def _pair(arm, **options):
    return (
        srsik.SingularityConsistentSolver(arm, backend="compiled", **options),
        srsik.SingularityConsistentSolver(arm, backend="numpy", **options),
    )


def _assert_same(fast, reference, arm, solver):
    """The two solutions of one solve agree (see the module docstring for the tolerances)."""
    tolerance = 1e-10 if reference.regularized else 1e-12
    # The unit null vector of J-bar_omega moves by ~eps / sigma_min under round-off (near the
    # sets where its kernel becomes a plane), and the self-motion rate carries that; so does
    # the limits' kappa (part of the scale) where the limits bind.
    tolerance += 1e-15 / max(reference.wrist_sigma_min, 1e-15)
    assert fast.regularized == reference.regularized
    size = max(1.0, float(np.abs(reference.qdot).max()))
    scale_tolerance = 10.0 * tolerance * size if reference.limits.active else 1e-12
    assert fast.scale == pytest.approx(reference.scale, abs=scale_tolerance)
    assert np.allclose(fast.command, reference.command, rtol=0, atol=1e-12)
    assert np.array_equal(fast.q, reference.q)
    assert fast.wrist_sigma_min == pytest.approx(reference.wrist_sigma_min, abs=1e-12)
    for name, value in vars_of(reference.measures).items():
        assert getattr(fast.measures, name) == pytest.approx(value, rel=1e-12, abs=1e-13)
    _assert_same_limited_rates(fast, reference, arm.jacobian(reference.q), solver.limits, tolerance)


def _assert_same_limited_rates(fast, reference, jacobian, policy, tolerance):
    """Same rates to ``tolerance`` (relative to the largest); where the limits bind with a
    self-motion, the looser agreement of the module docstring."""
    limits, expected = fast.limits, reference.limits
    size = max(1.0, float(np.abs(reference.qdot).max()))
    # kappa comes from task rates that agree to `tolerance` relative to their own size; near
    # S6 = 0 they reach 1e5 rad/s and a pair crossing's cancellation turns that into ~1e-12 of
    # the scaled rates: 10 tolerance |qdot| covers it (measured 1.6e-12 at |qdot| = 2.3).
    kappa_tolerance = 10.0 * tolerance * size
    assert limits.velocity_scale == pytest.approx(expected.velocity_scale, abs=kappa_tolerance)
    if limits.limiting_joints != expected.limiting_joints:
        # Only where round-off turns the null vector by more than 1e-10 (its kernel nearly a
        # plane) may a near-tie of two binding pairs go either way: both respect the bounds
        # and differ only along joint motions the flange (nearly) does not see: the right
        # singular vectors of J with sigma <= 1e-6 (the self-motion and, near S6 = 0, the
        # wrist's own).
        assert tolerance > 1e-10, (limits.limiting_joints, expected.limiting_joints)
        lower, upper = rate_bounds(reference.arm, reference.q, policy)
        for qdot in (fast.qdot, reference.qdot):
            assert np.all(qdot <= upper) and np.all(qdot >= lower)
        _, singular_values, right = np.linalg.svd(jacobian)
        seen = right[: len(singular_values)][singular_values > 1e-6]
        assert np.abs(seen @ (fast.qdot - reference.qdot)).max() <= tolerance * size
        return
    degenerate_vertex = expected.active and expected.self_motion_rate != 0.0
    if not degenerate_vertex:
        # The avoidance speed is gradient . null: as round-off sensitive as the null vector.
        mu_tolerance = tolerance * max(1.0, abs(expected.self_motion_rate))
        assert limits.self_motion_rate == pytest.approx(expected.self_motion_rate, abs=mu_tolerance)
        assert np.abs(fast.qdot - reference.qdot).max() <= tolerance * size
        return
    # Both within the bounds, and apart only by the self-motion: the binding joint's task rate,
    # equal to 1e-12 relative in both, fixes mu through its null component, so mu agrees to
    # that round-off over |null_j|.
    lower, upper = rate_bounds(reference.arm, reference.q, policy)
    for qdot in (fast.qdot, reference.qdot):
        assert np.all(qdot <= upper) and np.all(qdot >= lower)
    _, singular_values, right = np.linalg.svd(jacobian)
    if singular_values[-1] > 1e-9:  # one null direction, independent of both backends
        null = right[-1]
        # A binding joint the self-motion does not move (joint 4 of an S-R-S arm: its null
        # component is zero) does not fix mu; the others do.
        fixing = [abs(null[j]) for j in expected.limiting_joints if abs(null[j]) > 1e-9]
        if fixing:
            mu_difference = limits.self_motion_rate - expected.self_motion_rate
            assert abs(mu_difference) <= 10 * tolerance * size / min(fixing)
    # Unit null vector: a mu difference moves no joint by more than itself.
    difference = np.abs(fast.qdot - reference.qdot).max()
    assert difference <= abs(limits.self_motion_rate - expected.self_motion_rate) + tolerance * size


def vars_of(measures) -> dict[str, float]:
    return {k: v for k, v in vars(measures).items() if v is not None}


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("name", sorted(ARMS))
def test_compiled_step_matches_the_reference(name, rule):
    arm = ARMS[name]
    rng = np.random.default_rng(7)
    for n, elbow_sign in ((1, 1), (2, -1), (4, 1)):
        fast_solver, reference_solver = _pair(arm, n=n, elbow_sign=elbow_sign, rule=rule)
        compared = 0
        for q in _special_configurations(arm, 120, seed=n):
            twist = rng.normal(size=6)
            options = {"self_motion_rate": float(rng.normal()) if rng.random() < 0.5 else 0.0}
            if rule == "path_factor":
                options["radial_velocity_over_s4"] = float(rng.normal())
            try:
                reference = reference_solver.solve(q, twist, **options)
            except srsik.exceptions.UnsupportedConfigurationError as error:
                with pytest.raises(type(error), match=error.kind):
                    fast_solver.solve(q, twist, **options)
                continue
            fast = fast_solver.solve(q, twist, **options)
            _assert_same(fast, reference, arm, fast_solver)
            compared += 1
        assert compared > 100


angle = st.floats(-math.pi, math.pi, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    q=st.lists(angle, min_size=7, max_size=7).map(np.array),
    twist=st.lists(st.floats(-1, 1, allow_nan=False), min_size=6, max_size=6).map(np.array),
    self_motion_rate=st.floats(-1, 1, allow_nan=False),
    s4=st.one_of(st.just(None), st.floats(-1e-6, 1e-6)),
)
def test_compiled_step_matches_the_reference_property(q, twist, self_motion_rate, s4):
    arm = srsik.SRSArm.paper()
    if s4 is not None:
        q[3] = math.asin(s4)
    fast_solver, reference_solver = _pair(arm)
    try:
        reference = reference_solver.solve(q, twist, self_motion_rate=self_motion_rate)
    except srsik.exceptions.UnsupportedConfigurationError:
        return
    fast = fast_solver.solve(q, twist, self_motion_rate=self_motion_rate)
    _assert_same(fast, reference, arm, fast_solver)


def test_the_limits_lp_is_compared_on_configurations_where_it_binds():
    """The iiwa comparison above must include steps where the limits scale the motion."""
    arm = ARMS["iiwa14"]
    fast_solver, reference_solver = _pair(arm)
    rng = np.random.default_rng(3)
    active = 0
    for q in rng.uniform(arm.lower_limits, arm.upper_limits, (200, 7)):
        twist = 3.0 * rng.normal(size=6)
        reference = reference_solver.solve(q, twist)
        _assert_same(fast_solver.solve(q, twist), reference, arm, fast_solver)
        active += reference.limits.active
    assert active > 50


@pytest.mark.parametrize(
    "q, twist, error",
    [
        (np.zeros(6), np.ones(6), srsik.exceptions.ShapeError),
        (np.zeros((7, 1)), np.ones(6), srsik.exceptions.ShapeError),
        (np.full(7, np.nan), np.ones(6), srsik.exceptions.NonFiniteError),
        (np.ones(7), [0, 0, np.inf, 0, 0, 0], srsik.exceptions.NonFiniteError),
        ("abc", np.ones(6), srsik.exceptions.DtypeError),
        (np.ones(7, dtype=complex), np.ones(6), srsik.exceptions.DtypeError),
        (np.zeros(7), np.ones(6), srsik.exceptions.UnsupportedConfigurationError),
    ],
)
def test_bad_input_gets_the_reference_error(q, twist, error):
    fast_solver, reference_solver = _pair(srsik.SRSArm.paper())
    with pytest.raises(error) as expected:
        reference_solver.solve(q, twist)
    with pytest.raises(error) as raised:
        fast_solver.solve(q, twist)
    assert str(raised.value) == str(expected.value)


def test_any_real_input_gives_the_same_rates():
    fast_solver, _ = _pair(srsik.SRSArm.paper())
    q = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
    twist = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
    expected = fast_solver.solve(q, twist).qdot
    strided = np.zeros((7, 3))
    strided[:, 1] = q
    read_only = q.copy()
    read_only.flags.writeable = False
    for variant in (list(q), strided[:, 1], read_only, q.astype(np.float32).astype(float)):
        assert np.allclose(fast_solver.solve(variant, list(twist)).qdot, expected, atol=1e-15)
    rates = fast_solver.solve(np.round(q).astype(int), twist).qdot  # integer angles
    reference = srsik.SingularityConsistentSolver(srsik.SRSArm.paper(), backend="numpy")
    expected_int = reference.solve(np.round(q).astype(int), twist).qdot
    assert np.allclose(rates, expected_int, rtol=1e-12, atol=1e-12)
    with pytest.raises(srsik.exceptions.DtypeError):
        fast_solver.solve(q, twist, self_motion_rate=True)


def test_a_solution_owns_its_arrays():
    """Changing the caller's arrays afterwards, or solving again, changes no solution."""
    fast_solver, _ = _pair(srsik.SRSArm.paper())
    q = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
    twist = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
    first = fast_solver.solve(q, twist)
    kept = first.qdot.copy(), first.q.copy(), first.command.copy()
    q[:] = 0.3
    twist[:] = 1.0
    fast_solver.solve(q, twist)
    assert np.array_equal(first.qdot, kept[0])
    assert np.array_equal(first.q, kept[1]) and np.array_equal(first.command, kept[2])
    assert not first.q.flags.writeable and not first.command.flags.writeable
    with pytest.raises(AttributeError):
        first.scale = 0.5  # type: ignore[misc]


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("name", ["paper", "mapped", "iiwa14"])
def test_batch_rows_equal_single_solves(name, rule):
    arm = ARMS[name]
    fast_solver, reference_solver = _pair(arm, rule=rule)
    rng = np.random.default_rng(11)
    q = _special_configurations(arm, 300, seed=5)
    q = q[[_supported(reference_solver, row) for row in q]]
    twists = rng.normal(size=(len(q), 6))
    rates = rng.normal(size=len(q))
    ratios = rng.normal(size=len(q)) if rule == "path_factor" else None
    qdot, scale = fast_solver.solve_batch(
        q, twists, self_motion_rates=rates, radial_velocities_over_s4=ratios
    )
    for i in range(len(q)):  # every row is a start: on its own elbow branch
        extra = {} if ratios is None else {"radial_velocity_over_s4": ratios[i]}
        fast_solver.start(q[i])
        single = fast_solver.solve(q[i], twists[i], self_motion_rate=rates[i], **extra)
        assert np.array_equal(qdot[i], single.qdot) and scale[i] == single.scale
    reference_qdot, reference_scale = reference_solver.solve_batch(
        q[:40],
        twists[:40],
        self_motion_rates=rates[:40],
        radial_velocities_over_s4=None if ratios is None else ratios[:40],
    )
    assert np.allclose(scale[:40], reference_scale, rtol=0, atol=1e-12)
    assert qdot.shape == (len(q), 7) and reference_qdot.shape == (40, 7)
    for i in range(40):  # the batch against the reference, row by row
        extra = {} if ratios is None else {"radial_velocity_over_s4": ratios[i]}
        reference_solver.start(q[i])
        fast_solver.start(q[i])
        expected = reference_solver.solve(q[i], twists[i], self_motion_rate=rates[i], **extra)
        got = fast_solver.solve(q[i], twists[i], self_motion_rate=rates[i], **extra)
        assert np.array_equal(got.qdot, qdot[i])
        _assert_same(got, expected, arm, fast_solver)


def _supported(solver, q) -> bool:
    try:
        solver.solve(
            q,
            np.zeros(6),
            **({"radial_velocity_over_s4": 0.0} if solver.rule == "path_factor" else {}),
        )
    except srsik.exceptions.UnsupportedConfigurationError:
        return False
    return True


def test_batch_broadcasts_one_twist_and_names_the_failing_row():
    fast_solver, reference_solver = _pair(srsik.SRSArm.paper())
    rng = np.random.default_rng(2)
    q = rng.uniform(-1.0, 1.0, (50, 7)) + 0.5
    twist = np.array([0.1, 0.0, 0.2, 0.0, 0.3, 0.0])
    qdot, _ = fast_solver.solve_batch(q, twist)
    assert np.array_equal(qdot[7], fast_solver.solve(q[7], twist).qdot)
    bad = q.copy()
    bad[13, 2] = np.nan
    for solver in (fast_solver, reference_solver):
        with pytest.raises(srsik.exceptions.NonFiniteError, match=r"q\[13\]"):
            solver.solve_batch(bad, twist)
    north_pole = q.copy()
    north_pole[21] = 0.0
    for solver in (fast_solver, reference_solver):
        with pytest.raises(srsik.exceptions.UnsupportedConfigurationError, match="row 21"):
            solver.solve_batch(north_pole, twist)
    with pytest.raises(srsik.exceptions.ShapeError, match="twists"):
        fast_solver.solve_batch(q, np.zeros((3, 6)))
    with pytest.raises(srsik.exceptions.ShapeError, match="self_motion_rates"):
        fast_solver.solve_batch(q, twist, self_motion_rates=np.zeros(3))
    with pytest.raises(srsik.exceptions.InvalidInputError, match="radial_velocities_over_s4: only"):
        fast_solver.solve_batch(q, twist, radial_velocities_over_s4=np.zeros(50))


def test_batch_rows_the_kernel_does_not_solve_are_decided_by_the_reference(monkeypatch):
    """Rows the kernel reports as not solved (here: forced) are each solved by the reference;
    none keeps another row's values."""
    fast_solver, reference_solver = _pair(ARMS["iiwa14"])
    kernels = compiled.load()
    q = _special_configurations(ARMS["iiwa14"], 60, seed=9)
    q = q[[_supported(reference_solver, row) for row in q]]
    twists = np.random.default_rng(4).normal(size=(len(q), 6))
    forced = np.zeros(len(q), dtype=bool)
    forced[[1, 2, 7, len(q) - 1]] = True
    solve_batch = kernels.solve_batch

    def batch_refusing_some_rows(q_, twists_, rates, ratios, p, qdot, scale, status):
        solve_batch(q_, twists_, rates, ratios, p, qdot, scale, status)
        # The rows of this call (the batch runs each elbow branch's rows in one call).
        mine = (q_[:, None, :] == q[forced][None, :, :]).all(axis=2).any(axis=1)
        status[mine] = layout.SELF_MOTION_UNDEFINED
        qdot[mine], scale[mine] = np.nan, np.nan  # what the kernel writes for such rows

    monkeypatch.setattr(kernels, "solve_batch", batch_refusing_some_rows)
    monkeypatch.setattr(kernels, "solve_batch_serial", batch_refusing_some_rows)
    qdot, scale = fast_solver.solve_batch(q, twists)
    reference_qdot, reference_scale = reference_solver.solve_batch(q, twists)
    assert np.isfinite(qdot).all()
    assert np.array_equal(qdot[forced], reference_qdot[forced])  # the reference itself
    assert np.array_equal(scale[forced], reference_scale[forced])


def test_batch_rows_the_kernel_refuses_are_nan_in_the_kernel_output():
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper())
    q = np.full((3, 7), 0.4)
    q[1] = 0.0  # the north pole
    qdot, scale, status = np.empty((3, 7)), np.empty(3), np.empty(3, dtype=np.int64)
    compiled.load().solve_batch(
        q,
        np.ones((3, 6)),
        np.zeros(3),
        np.zeros(3),
        solver._batch_parameter_sets[1],
        qdot,
        scale,
        status,
    )
    assert list(status) == [layout.OK, layout.SELF_MOTION_UNDEFINED, layout.OK]
    assert np.isnan(qdot[1]).all() and np.isnan(scale[1]) and np.isfinite(qdot[[0, 2]]).all()


def test_backend_choice():
    arm = srsik.SRSArm.paper()
    assert srsik.SingularityConsistentSolver(arm).backend == "compiled"  # numba is a dependency
    assert srsik.SingularityConsistentSolver(arm, backend="numpy").backend == "numpy"
    with pytest.raises(InvalidParameterError, match="backend"):
        srsik.SingularityConsistentSolver(arm, backend="gpu")


def test_without_numba_auto_falls_back_and_compiled_is_refused(monkeypatch):
    monkeypatch.setattr(compiled, "available", lambda: False)
    arm = srsik.SRSArm.paper()
    assert srsik.SingularityConsistentSolver(arm).backend == "numpy"
    with pytest.raises(InvalidParameterError, match="needs numba"):
        srsik.SingularityConsistentSolver(arm, backend="compiled")


def test_importing_srsik_does_not_import_numba():
    code = (
        "import sys, srsik; srsik.SRSArm.paper().jacobian([0.1] * 7); print('numba' in sys.modules)"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert output.stdout.strip() == "False"


def test_the_batch_parameters_skip_only_the_diagnostics():
    solver = srsik.SingularityConsistentSolver(ARMS["iiwa14"])
    for sign in (1, -1):
        step, batch = solver._parameter_sets[sign], solver._batch_parameter_sets[sign]
        differs = np.flatnonzero(step != batch)
        assert differs.tolist() == [compiled.layout.DIAGNOSTICS]
        assert not step.flags.writeable and not batch.flags.writeable
        assert step[compiled.layout.ELBOW_SIGN] == sign
    other = np.flatnonzero(solver._parameter_sets[1] != solver._parameter_sets[-1])
    assert other.tolist() == [compiled.layout.ELBOW_SIGN]


@pytest.mark.parametrize("name", sorted(ARMS))
def test_compiled_jacobians_and_measures_match_the_arm(name):
    """flange_jacobians (the baselines' compiled path) against SRSArm and singularity_measures."""
    arm = ARMS[name]
    kernels, parameters = compiled.load(), compiled.arm_parameters(arm)
    for q in _special_configurations(arm, 60, seed=3):
        jacobian, wrist_jacobian = np.empty((6, 7)), np.empty((3, 4))
        values = kernels.flange_jacobians(q, parameters, jacobian, wrist_jacobian)
        assert np.allclose(jacobian, arm.jacobian(q), rtol=0, atol=1e-15)
        assert np.allclose(wrist_jacobian, arm.position_jacobian(q), rtol=0, atol=1e-15)
        expected = srsik.singularity_measures(arm, q)
        for name_, value in vars_of(expected).items():
            got = getattr(compiled.results.measures_from(values, arm, full=True), name_)
            assert got == pytest.approx(value, rel=1e-14, abs=1e-15)
        four = kernels.flange_jacobians(q[:4], parameters, jacobian, wrist_jacobian)
        assert np.allclose(wrist_jacobian, arm.position_jacobian(q[:4]), rtol=0, atol=1e-15)
        assert np.array_equal(four[:5], values[:5]) and np.isnan(four[5:]).all()


@pytest.mark.parametrize("name", sorted(ARMS))
def test_the_compiled_flange_pose_is_the_arm_s_fk(name):
    """compiled.flange_pose_function (the path follower's FK) against SRSArm.fk, with the
    mapped arm's joint map, base pose and tip rotation."""
    arm = ARMS[name]
    flange_pose = compiled.flange_pose_function(arm)
    assert compiled.flange_pose_function(arm, "numpy") == arm.fk
    for q in _special_configurations(arm, 60, seed=4):
        assert np.allclose(flange_pose(q), arm.fk(q), rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "make",
    [
        lambda arm, backend: srsik.PseudoinverseSolver(arm, backend=backend),
        lambda arm, backend: srsik.DampedLeastSquaresSolver(arm, backend=backend),
        lambda arm, backend: srsik.DampedLeastSquaresSolver(arm, adaptive=True, backend=backend),
        lambda arm, backend: srsik.PseudoinverseSolver(arm, "positioning", backend=backend),
        lambda arm, backend: srsik.DampedLeastSquaresSolver(
            arm, adaptive=True, subchain="positioning", backend=backend
        ),
    ],
    ids=["pinv", "dls", "dls-adaptive", "pinv-positioning", "dls-positioning"],
)
def test_compiled_baselines_match_their_numpy_backend(make):
    """Same Jacobian (to 1e-16, above), so the same solutions: everywhere for DLS (the damping
    bounds the amplification), where J is well conditioned for the plain pseudoinverse."""
    for name in ("iiwa14", "mapped"):
        arm = ARMS[name]
        fast, reference = make(arm, "compiled"), make(arm, "numpy")
        rng = np.random.default_rng(11)
        width = 6 if fast.subchain == "full" else 3
        compared = 0
        special = _special_configurations(arm, 60, seed=4)
        for q in np.vstack([special, _inside(arm, rng.uniform(-3.0, 3.0, (40, 7)))]):
            twist = rng.normal(size=width)
            jacobian = arm.jacobian(q) if width == 6 else arm.position_jacobian(q)
            conditioning = np.linalg.svd(jacobian, compute_uv=False)[-1]
            if isinstance(fast, srsik.PseudoinverseSolver) and conditioning < 1e-3:
                continue  # a plain pseudoinverse amplifies the 1e-16 Jacobian differences
            a, b = fast.solve(q, twist), reference.solve(q, twist)
            assert np.allclose(a.qdot, b.qdot, rtol=1e-9, atol=1e-12)
            assert a.regularized == b.regularized and a.limits == b.limits
            for name_, value in vars_of(b.measures).items():
                assert getattr(a.measures, name_) == pytest.approx(value, rel=1e-14, abs=1e-15)
            compared += 1
        assert compared >= 20


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("name", sorted(ARMS))
def test_compiled_positioning_step_matches_the_reference(name, rule):
    """PositioningSolver: the compiled step against the numpy reference, (4,) and (7,) q."""
    arm = ARMS[name]
    rng = np.random.default_rng(3)
    compared = 0
    for n, elbow_sign in ((1, 1), (2, -1)):
        options = {"rule": rule, "n": n, "elbow_sign": elbow_sign}
        fast = srsik.PositioningSolver(arm, backend="compiled", **options)
        reference_solver = srsik.PositioningSolver(arm, backend="numpy", **options)
        for q in _special_configurations(arm, 80, seed=5):
            velocity = rng.normal(size=3)
            extra = {"self_motion_coefficient": float(rng.normal())}
            if rule == "path_factor":
                extra["radial_velocity_over_s4"] = float(rng.normal())
            q = q if rng.random() < 0.5 else q[:4]
            try:
                expected = reference_solver.solve(q, velocity, **extra)
            except srsik.exceptions.UnsupportedConfigurationError as error:
                with pytest.raises(type(error), match=error.kind):
                    fast.solve(q, velocity, **extra)
                continue
            got = fast.solve(q, velocity, **extra)
            tolerance = 1e-10 if expected.regularized else 1e-12
            assert got.qdot.shape == expected.qdot.shape and np.array_equal(got.q, expected.q)
            jacobian = arm.position_jacobian(q)  # joints 5-7 neither move nor bind
            _assert_same_limited_rates(got, expected, jacobian, fast.limits, tolerance)
            assert got.scale == pytest.approx(expected.scale, abs=1e-12)
            assert np.allclose(got.command, expected.command, rtol=0, atol=1e-12)
            assert got.regularized == expected.regularized
            for field, value in vars_of(expected.measures).items():
                assert getattr(got.measures, field) == pytest.approx(value, rel=1e-12, abs=1e-13)
            assert (got.measures.s6 is None) == (q.shape[0] == 4) and got.wrist_sigma_min is None
            compared += 1
    assert compared > 120


def test_compiled_positioning_step_refuses_what_the_reference_refuses():
    solver = srsik.PositioningSolver(srsik.SRSArm.paper(), backend="compiled")
    with pytest.raises(srsik.exceptions.NonFiniteError):
        solver.solve([0.1, 0.2, np.nan, 1.0], [0.1, 0.0, 0.0])
    with pytest.raises(srsik.exceptions.ShapeError):
        solver.solve(np.zeros(5), [0.1, 0.0, 0.0])
    with pytest.raises(srsik.exceptions.InvalidInputError, match="path-factor"):
        solver.solve(np.array([0.1, 0.2, 0.3, 1.0]), [0.1, 0.0, 0.0], radial_velocity_over_s4=1.0)


def test_compiled_baselines_refuse_what_the_reference_refuses():
    for solver in (
        srsik.PseudoinverseSolver(srsik.SRSArm.paper(), backend="compiled"),
        srsik.DampedLeastSquaresSolver(srsik.SRSArm.paper(), backend="compiled"),
    ):
        with pytest.raises(srsik.exceptions.NonFiniteError, match="twist"):
            solver.solve(np.zeros(7), [0.1, 0.0, np.inf, 0.0, 0.0, 0.0])
        with pytest.raises(srsik.exceptions.ShapeError, match="q"):
            solver.solve(np.zeros(4), np.zeros(6))


def test_compiled_limits_with_an_unlimited_joint_match_the_reference():
    """A joint without a position range takes no part in the avoidance gradient (the kernel's
    precomputed weights are zero there, the reference skips it)."""
    import dataclasses

    iiwa = ARMS["iiwa14"]
    ranges = list(iiwa.position_limits)
    ranges[6] = (-math.inf, math.inf)
    arm = dataclasses.replace(iiwa, position_limits=tuple(ranges))
    fast_solver, reference_solver = _pair(arm)
    rng = np.random.default_rng(12)
    moved = 0
    for q in _special_configurations(arm, 150, seed=8):
        twist = rng.normal(size=6)
        try:
            reference = reference_solver.solve(q, twist)
        except srsik.exceptions.UnsupportedConfigurationError:
            continue
        fast = fast_solver.solve(q, twist)
        _assert_same(fast, reference, arm, fast_solver)
        moved += reference.limits.self_motion_rate != 0.0
    assert moved > 50  # the avoidance acted, so the weights were used


@pytest.mark.parametrize("offset", [1e-7, 1e-8, 1e-9])
def test_wrist_sigma_min_is_the_svd_value_where_two_singular_values_nearly_coincide(offset):
    """Near q6 = pi/2 with q5 = 0 two singular values of J-bar_omega nearly coincide, where a
    closed-form eigenvalue loses ~sqrt(eps); the value must be the SVD's (the reference's)."""
    arm = srsik.SRSArm.paper()
    fast_solver, reference_solver = _pair(arm)
    q = np.radians([10.0, 30.0, 20.0, 60.0, 0.0, 90.0, 0.0])
    q[5] += offset
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.2, 0.0])
    fast, reference = fast_solver.solve(q, twist), reference_solver.solve(q, twist)
    assert fast.wrist_sigma_min == pytest.approx(reference.wrist_sigma_min, rel=0, abs=1e-14)


def test_auto_falls_back_with_a_warning_when_numba_does_not_import(monkeypatch):
    monkeypatch.setattr(compiled, "_numba_problem", lambda: "numba does not import (test)")
    arm = srsik.SRSArm.paper()
    with pytest.warns(RuntimeWarning, match="numpy backend: numba does not import"):
        solver = srsik.SingularityConsistentSolver(arm)
    assert solver.backend == "numpy"
    with pytest.raises(InvalidParameterError, match="numba does not import"):
        srsik.DampedLeastSquaresSolver(arm, backend="compiled")


@pytest.mark.parametrize(
    "q",
    [
        [0.0, 1.0, 0.0, 2.8079198943746666e-07, 1.0, 0.0, 0.0],  # kernel a near-plane, S6 = 0
        [0.0, 1.0, 0.0, 4.462652425988488e-07, 1.0, 0.0, 0.0],
        [0.0, 1.0607955247981135e-61, 0.0, 1.0, 1.875, 0.0, 0.0],  # a plane: S6 = S2 = 0
        [0.0, 2.220446049250313e-16, 0.0, 1.0, 0.0, 0.0, 0.0],
        [-1.18083102, -0.27901266, -2.19574982, 0.58132208, -1.77926856, 0.0, 1.50218804],
    ],
)
def test_self_motion_is_the_same_where_round_off_could_decide_it(q):
    """Cases hypothesis and the iiwa comparison found (derivation section 16, items 1-3): the
    self-motion direction is the same in both backends."""
    for arm in (srsik.SRSArm.paper(), ARMS["iiwa14"]):
        fast_solver, reference_solver = _pair(arm)
        reference = reference_solver.solve(np.array(q), np.zeros(6), self_motion_rate=1.0)
        fast = fast_solver.solve(np.array(q), np.zeros(6), self_motion_rate=1.0)
        _assert_same(fast, reference, arm, fast_solver)


def test_the_kernels_report_configurations_outside_the_limits():
    """The compiled steps return OUTSIDE_LIMITS (the reference then raises or recovers), the
    batch per row; a configuration within the tolerance is solved."""
    arm = ARMS["iiwa14"]
    solver = srsik.SingularityConsistentSolver(arm, backend="compiled")
    kernels = compiled.load()
    q = np.radians([10.0, 40.0, -20.0, -60.0, 30.0, 50.0, 10.0])
    outside = q.copy()
    outside[4] = arm.lower_limits[4] - 1e-3
    out = np.empty(layout.OUTPUT_SIZE)
    assert kernels.solve_step(outside, np.ones(6), 0.0, 0.0, solver._parameters, out) == (
        layout.OUTSIDE_LIMITS
    )
    assert kernels.solve_step(q, np.ones(6), 0.0, 0.0, solver._parameters, out) == layout.OK
    rows = np.array([q, outside, q])
    qdot, scale, status = np.empty((3, 7)), np.empty(3), np.empty(3, dtype=np.int64)
    kernels.solve_batch(
        rows,
        np.ones((3, 6)),
        np.zeros(3),
        np.zeros(3),
        solver._batch_parameter_sets[1],
        qdot,
        scale,
        status,
    )
    assert list(status) == [layout.OK, layout.OUTSIDE_LIMITS, layout.OK]
    recovering = srsik.LimitPolicy(outside="recover")
    fast, reference = _pair(arm, limits=recovering)
    a, b = fast.solve(outside, np.ones(6)), reference.solve(outside, np.ones(6))
    assert (
        np.array_equal(a.qdot, b.qdot) and a.limits == b.limits and a.regularized == b.regularized
    )


# ------------------------------------------------------------------------------ threads
def _kernel_outputs(kernel, q, twists, rates, ratios, p):
    count = q.shape[0]
    qdot, scale, status = np.empty((count, 7)), np.empty(count), np.empty(count, dtype=np.int64)
    kernel(q, twists, rates, ratios, p, qdot, scale, status)
    return qdot, scale, status


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("name", ["mapped", "iiwa14"])
def test_the_batch_is_the_same_bits_on_any_number_of_threads(name, rule):
    """Serial kernel, parallel kernel on 1..pool threads, and solve_batch with every threads=
    give identical bits, on rows near every singular set (refused rows: NaN in the same
    places), with a last task shorter than the others."""
    import numba

    arm = ARMS[name]
    solver = srsik.SingularityConsistentSolver(arm, rule=rule)
    kernels = compiled.load()
    count = 3 * compiled.ROWS_PER_TASK * compiled.pool_size() + 37
    q = _special_configurations(arm, count, seed=21)
    # every 97th row on the north pole (the kernel refuses it): model angles all zero
    q[5::97] = -np.array(arm.joint_offsets) * np.array(arm.joint_signs)
    rng = np.random.default_rng(3)
    twists, rates = rng.normal(size=(count, 6)), rng.normal(size=count)
    ratios = rng.normal(size=count) if rule == "path_factor" else np.zeros(count)
    p = solver._batch_parameter_sets[1]
    serial = _kernel_outputs(kernels.solve_batch_serial, q, twists, rates, ratios, p)
    assert (serial[2] == layout.OK).sum() > count // 2 and (serial[2] != layout.OK).any()
    previous = numba.get_num_threads()
    for threads in range(1, compiled.pool_size() + 1):
        numba.set_num_threads(threads)
        try:
            parallel = _kernel_outputs(kernels.solve_batch, q, twists, rates, ratios, p)
        finally:
            numba.set_num_threads(previous)
        for got, expected in zip(parallel, serial, strict=True):
            assert np.array_equal(got, expected, equal_nan=True)
    q, twists, rates, ratios = (a[serial[2] == layout.OK] for a in (q, twists, rates, ratios))
    extra = {"radial_velocities_over_s4": ratios} if rule == "path_factor" else {}
    results = [
        solver.solve_batch(q, twists, self_motion_rates=rates, threads=threads, **extra)
        for threads in (None, *range(1, compiled.pool_size() + 1))
    ]
    for qdot, scale in results[1:]:
        assert np.array_equal(qdot, results[0][0]) and np.array_equal(scale, results[0][1])
    assert numba.get_num_threads() == previous  # solve_batch restores the thread count


def test_the_batch_under_the_workqueue_layer_is_the_same_bits(tmp_path):
    """Under numba's workqueue layer (which hands every task to a pool thread) one thread
    means the serial kernel; the bits are those of the OpenMP run in this process."""
    arm = ARMS["iiwa14"]
    solver = srsik.SingularityConsistentSolver(arm, elbow_sign=+1)  # one call: one branch
    q = _special_configurations(arm, 3000, seed=8)
    q = q[[_supported(solver, row) for row in q]]
    twists = np.random.default_rng(6).normal(size=(len(q), 6))
    expected = solver.solve_batch(q, twists, threads=1)
    code = (
        "import sys, numpy as np, numba, srsik\n"
        "from srsik import _kernels as compiled\n"
        "data = np.load(sys.argv[1])\n"
        "solver = srsik.SingularityConsistentSolver(srsik.SRSArm.kuka_iiwa14(), elbow_sign=1)\n"
        "import warnings; warnings.simplefilter('ignore')\n"
        "calls = []\n"
        "kernels = compiled.load()\n"
        "serial = kernels.solve_batch_serial\n"
        "kernels.solve_batch_serial = lambda *a: (calls.append(1), serial(*a))\n"
        "one = solver.solve_batch(data['q'], data['twists'], threads=1)\n"
        "pool = numba.config.NUMBA_NUM_THREADS\n"
        "two = solver.solve_batch(data['q'], data['twists'], threads=pool)\n"
        "np.savez(sys.argv[1], qdot1=one[0], scale1=one[1], qdot2=two[0], scale2=two[1])\n"
        "print(numba.threading_layer(), len(calls))\n"
    )  # fmt: skip
    path = tmp_path / "batch.npz"
    np.savez(path, q=q, twists=twists)
    environment = {**os.environ, "NUMBA_THREADING_LAYER": "workqueue"}
    output = subprocess.run(
        [sys.executable, "-c", code, str(path)],
        capture_output=True,
        text=True,
        check=True,
        env=environment,
        timeout=300,
    )
    assert output.stdout.split() == ["workqueue", "1"]
    with np.load(path) as got:
        for suffix in ("1", "2"):
            assert np.array_equal(got["qdot" + suffix], expected[0])
            assert np.array_equal(got["scale" + suffix], expected[1])


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize("threads", [0, -2, 2.0, True, "2", 10**6])
def test_a_bad_thread_count_is_refused(backend, threads):
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper(), backend=backend)
    q = np.full((3, 7), 0.4)
    with pytest.raises(InvalidParameterError, match=r"threads=.*must be (an integer|in \[1, )"):
        solver.solve_batch(q, np.ones(6), threads=threads)


def test_the_thread_count_override_is_capped_by_the_pool():
    pool = compiled.pool_size()
    with pytest.raises(
        InvalidParameterError, match=rf"threads={pool + 1}: must be in \[1, {pool}\]"
    ):
        compiled.batch_threads(10**6, pool + 1)
    assert compiled.batch_threads(10**6, np.int64(1)) == 1
    assert compiled.batch_threads(10**6, pool) == pool
    # at most one thread per task: one task of ROWS_PER_TASK rows runs on one thread
    assert compiled.batch_threads(compiled.ROWS_PER_TASK, pool) == 1


def test_the_automatic_thread_count_follows_the_rows_and_the_free_cores(monkeypatch):
    import numba

    busy = {"threads": 0}
    clock = {"now": 1000.0}
    monkeypatch.setattr(compiled, "_busy_samples", compiled.deque(maxlen=64))
    monkeypatch.setattr(compiled, "_clock", lambda: clock["now"])
    monkeypatch.setattr(compiled, "usable_cores", lambda: 8)
    monkeypatch.setattr(compiled, "busy_elsewhere", lambda: busy["threads"])
    monkeypatch.setattr(numba, "get_num_threads", lambda: 6)
    large = 100 * compiled.ROWS_PER_TASK
    assert compiled.batch_threads(compiled.SERIAL_ROWS - 1) == 1  # small: the calling thread
    assert compiled.batch_threads(large) == 6  # idle: the calling thread's numba cap
    for others, expected in ((1, 6), (3, 5), (7, 1), (8, 1), (20, 1)):
        busy["threads"] = others
        clock["now"] += 1.0  # past the memory of the previous count
        assert compiled.batch_threads(large) == expected, others
    # a busy count is remembered for BUSY_MEMORY_SECONDS (the mean, rounded half up), then
    # forgotten
    busy["threads"] = 0
    clock["now"] += 0.5 * compiled.BUSY_MEMORY_SECONDS
    assert compiled.batch_threads(large) == 1  # mean of 20 a moment ago and 0 now: 10
    clock["now"] += 0.6 * compiled.BUSY_MEMORY_SECONDS
    assert compiled.batch_threads(large) == 6
    # on 2 cores: a blip of one busy thread among idle samples does not count (mean 0.25);
    # one busy thread half of the time does (mean 0.5, rounded up)
    monkeypatch.setattr(compiled, "usable_cores", lambda: 2)
    monkeypatch.setattr(compiled.os, "cpu_count", lambda: 2)
    for pattern, expected in (((0, 0, 1, 0), 2), ((1, 0, 1, 0), 1), ((0, 1, 0, 0, 0, 0), 2)):
        clock["now"] += 1.0
        for others in pattern:
            busy["threads"] = others
            clock["now"] += 0.01
            threads = compiled.batch_threads(large)
        assert threads == expected, pattern
    # pinned to 2 of 8 CPUs: the share of the machine's busy threads on them, rounded up
    monkeypatch.setattr(compiled, "usable_cores", lambda: 2)
    monkeypatch.setattr(compiled.os, "cpu_count", lambda: 8)
    for others, expected in ((0, 2), (1, 1), (4, 1), (20, 1)):
        busy["threads"] = others
        clock["now"] += 1.0
        assert compiled.batch_threads(large) == expected, others
    monkeypatch.setattr(compiled, "usable_cores", lambda: 8)
    busy["threads"] = 0
    clock["now"] += 1.0
    rows = 3 * compiled.ROWS_PER_TASK + 1  # 4 tasks
    monkeypatch.setattr(compiled, "SERIAL_ROWS", 0)
    assert compiled.batch_threads(rows) == 4


def test_busy_elsewhere_sees_busy_processes_and_not_this_ones_threads(monkeypatch):
    """Two busy-loop processes (bounded to 60 s, killed at the end) are counted as at least
    two runnable threads elsewhere, and a large automatic batch leaves them their cores."""
    assert compiled.busy_elsewhere() >= 0
    loop = "import time\nend = time.monotonic() + 60\nwhile time.monotonic() < end: pass"
    workers = [subprocess.Popen([sys.executable, "-c", loop]) for _ in range(2)]
    try:
        deadline = time.monotonic() + 20
        seen = 0
        while time.monotonic() < deadline and seen < 2:
            seen = max(seen, compiled.busy_elsewhere())
            time.sleep(0.05)
        assert seen >= 2
        # the automatic choice leaves their cores to them (no earlier samples in its memory)
        monkeypatch.setattr(compiled, "_busy_samples", compiled.deque(maxlen=64))
        assert compiled.batch_threads(10**5) <= max(1, compiled.usable_cores() - 2)
    finally:
        for worker in workers:
            worker.kill()
            worker.wait()
    # only this process's runnable threads: at least the calling one
    assert compiled._own_running() >= 1


def test_the_busy_count_is_the_machine_running_count_less_this_process(monkeypatch):
    monkeypatch.setattr(compiled, "_running_now", lambda: 5)
    monkeypatch.setattr(compiled, "_own_running", lambda: 2)
    assert compiled.busy_elsewhere() == 3
    # a worker of this process that stops spinning between the reads is not another's thread
    readings = iter([2, 1])
    monkeypatch.setattr(compiled, "_running_now", lambda: next(readings))
    assert compiled.busy_elsewhere() == 0
    monkeypatch.setattr(compiled, "_running_now", lambda: 5)
    monkeypatch.setattr(compiled, "_own_running", lambda: 7)
    assert compiled.busy_elsewhere() == 0
    monkeypatch.setattr(compiled, "_running_now", lambda: None)  # no /proc: assume idle
    assert compiled.busy_elsewhere() == 0
