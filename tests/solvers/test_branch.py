"""The elbow branch is physical, and by default the one the arm starts on.

Evidence: the sign of the robot's own joint-4 angle, the flange's forward kinematics along the
commanded motion, and the same robot built two ways (a preset and its URDF, whose model is the
mirror image: joint 4 turns the other way in the model and the base is turned by pi) giving the
same joint rates.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

import srsik
from srsik.exceptions import ReversalWarning

PRESETS = {
    "paper": srsik.SRSArm.paper,
    "iiwa14": srsik.SRSArm.kuka_iiwa14,
    "iiwa7": srsik.SRSArm.kuka_iiwa7,
    "lwr4": srsik.SRSArm.kuka_lwr4,
    "med7": srsik.SRSArm.kuka_med7,
    "med14": srsik.SRSArm.kuka_med14,
}
BACKENDS = ("compiled", "numpy")


def _pybullet_iiwa() -> srsik.SRSArm:
    pybullet_data = pytest.importorskip("pybullet_data")
    pytest.importorskip("yourdfpy")
    path = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")
    # KUKA's rates instead of the file's placeholders (10 rad/s on every joint).
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits
    return srsik.from_urdf(path, "lbr_iiwa_link_0", "lbr_iiwa_link_7", velocity_limits=rates)


def _arms() -> dict[str, srsik.SRSArm]:
    arms = {name: make() for name, make in PRESETS.items()}
    arms["lwr4 from its URDF"] = srsik.from_urdf(srsik.to_urdf(arms["lwr4"]), "base_link", "flange")
    return arms


def _starts(arm: srsik.SRSArm, count: int, seed: int) -> np.ndarray:
    """Random robot angles inside 0.9 of the joint ranges (+-pi without limits), |S4| > 0.3."""
    rng = np.random.default_rng(seed)
    low = -np.pi * np.ones(7) if arm.lower_limits is None else 0.9 * arm.lower_limits
    high = np.pi * np.ones(7) if arm.upper_limits is None else 0.9 * arm.upper_limits
    rows = []
    while len(rows) < count:
        q = rng.uniform(low, high)
        s4 = np.sin(arm.to_model(q)[3])
        if abs(s4) > 0.3 and np.linalg.norm(arm.wrist_center(q) - arm.shoulder) > 0.05:
            rows.append(q)
    return np.array(rows)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", [*PRESETS, "lwr4 from its URDF", "pybullet iiwa"])
def test_the_first_step_goes_forwards_from_any_start(name, backend):
    arm = _pybullet_iiwa() if name == "pybullet iiwa" else _arms()[name]
    rng = np.random.default_rng(3)
    solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    for q in _starts(arm, 200, seed=1):
        twist = rng.normal(size=6)
        solver.start(q)
        solution = solver.solve(q, twist)
        assert solution.scale > 0.0 and not solution.unexpected_reversal
        assert solver.elbow_sign == arm.elbow_branch(q)
        # The flange moves with scale * twist: forwards, measured by the arm's Jacobian.
        achieved = arm.jacobian(q) @ solution.qdot
        assert achieved @ twist > 0.0


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_fresh_solver_takes_the_branch_of_its_first_configuration(name):
    arm = PRESETS[name]()
    q = _starts(arm, 40, seed=2)
    for row in q:
        solver = srsik.SingularityConsistentSolver(arm)
        assert solver.elbow_sign is None and solver.follows_start
        assert solver.solve(row, np.ones(6)).scale > 0.0
        assert solver.elbow_sign == arm.elbow_branch(row)


def test_the_branch_is_the_sign_of_the_robots_own_joint_4_angle():
    for arm in _arms().values():
        for q in _starts(arm, 50, seed=4):
            expected = int(np.sign(q[3]))  # every preset has joint 4 at zero when stretched
            assert arm.elbow_branch(q) == expected
            assert arm.elbow_branch(q[:4]) == expected
    stretched = np.zeros(7)
    assert srsik.SRSArm.kuka_iiwa14().elbow_branch(stretched) == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_preset_and_its_urdf_give_the_same_rates(backend):
    """The LWR 4+ preset and the arm imported from its URDF (mirrored model: opposite model
    S4 for the same robot angles) give the same joint rates, limits included."""
    arms = _arms()
    preset, imported = arms["lwr4"], arms["lwr4 from its URDF"]
    assert imported.joint_signs[3] == -preset.joint_signs[3]  # the mirror image
    rng = np.random.default_rng(5)
    for q in _starts(preset, 200, seed=6):
        twist = rng.normal(size=6)
        s4 = np.sin(preset.to_model(q)[3]), np.sin(imported.to_model(q)[3])
        assert s4[0] == pytest.approx(-s4[1], abs=1e-12)
        a = srsik.SingularityConsistentSolver(preset, backend=backend).solve(q, twist)
        b = srsik.SingularityConsistentSolver(imported, backend=backend).solve(q, twist)
        assert np.allclose(a.qdot, b.qdot, rtol=0, atol=1e-10 * max(1.0, abs(a.qdot).max()))
        assert a.scale == pytest.approx(b.scale, abs=1e-12)


def test_the_pybullet_iiwa_and_the_preset_give_the_same_rates():
    imported = _pybullet_iiwa()
    preset = srsik.SRSArm.kuka_iiwa14(d_wf=imported.d_wf)
    rng = np.random.default_rng(7)
    q = _starts(preset, 200, seed=8)
    twists = rng.normal(size=(len(q), 6))
    for solver_a, solver_b in [
        (srsik.SingularityConsistentSolver(preset), srsik.SingularityConsistentSolver(imported)),
        (
            srsik.SingularityConsistentSolver(preset, elbow_sign=-1),
            srsik.SingularityConsistentSolver(imported, elbow_sign=-1),
        ),
    ]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ReversalWarning)  # elbow_sign=-1 on +1 starts
            qdot_a, scale_a = solver_a.solve_batch(q, twists)
            qdot_b, scale_b = solver_b.solve_batch(q, twists)
        assert np.allclose(qdot_a, qdot_b, rtol=0, atol=1e-9)
        assert np.allclose(scale_a, scale_b, rtol=0, atol=1e-12)


def test_the_iiwa_runs_radially_outwards_from_a_positive_a4():
    """The iiwa 14 at A4 = +60 deg, 0.2 m/s radially out: the flange moves away from the
    shoulder (it moved 0.31 m towards it when the branch was fixed in the model's terms)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    q0 = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    flange = arm.fk(q0)[:3, 3]
    radial = (flange - arm.shoulder) / np.linalg.norm(flange - arm.shoulder)
    twist = np.concatenate([0.2 * radial, np.zeros(3)])
    for backend in BACKENDS:
        solver = srsik.SingularityConsistentSolver(arm, backend=backend)
        run = srsik.simulate(solver, q0, srsik.ConstantTwist(twist), 0.2, 2e-3, progress=False)
        positions = arm.fk_batch(run.q)[:, :3, 3]
        distance = np.linalg.norm(positions - arm.shoulder, axis=1)
        assert distance[-1] - distance[0] > 0.9 * 0.2 * 0.2  # at >= 90 % of full speed
        assert np.all(run.scale > 0.0)
        # The motion is along the command: the flange stays on the radial line.
        offsets = positions - flange
        off_line = np.linalg.norm(offsets - np.outer(offsets @ radial, radial), axis=1)
        assert off_line.max() < 1e-9


def test_simulate_takes_the_branch_of_each_start():
    arm = srsik.SRSArm.kuka_iiwa14()
    solver = srsik.SingularityConsistentSolver(arm)
    command = srsik.ConstantTwist([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    for a4 in (50.0, -50.0, 50.0):
        q0 = np.radians([10.0, 30.0, 0.0, a4, 0.0, -30.0, 0.0])
        run = srsik.simulate(solver, q0, command, 0.05, 1e-2, progress=False)
        assert solver.elbow_sign == np.sign(a4) and np.all(run.scale > 0.0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_explicit_branch_is_kept_and_a_reversal_without_passage_reported(backend):
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])  # branch +1
    twist = np.array([0.1, 0.0, 0.1, 0.0, 0.0, 0.0])
    kept = srsik.SingularityConsistentSolver(arm, elbow_sign=+1, backend=backend)
    assert kept.solve(q, twist).scale > 0.0
    solver = srsik.SingularityConsistentSolver(arm, elbow_sign=-1, backend=backend)
    with pytest.warns(
        ReversalWarning, match=r"started on elbow branch \+1 and the solver follows -1"
    ):
        first = solver.solve(q, twist)
    assert first.scale == -1.0 and first.unexpected_reversal
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # warned once per start, reported on every step
        assert solver.solve(q, twist).unexpected_reversal
    solver.start(q)
    assert solver.elbow_sign == -1  # start() keeps an explicit branch
    with pytest.warns(ReversalWarning):
        solver.solve(q, twist)


def test_a_reflection_after_a_passage_is_not_reported():
    """Through S4 = 0 the scale turns negative (the paper's reflection): no report."""
    arm = srsik.SRSArm.paper()
    q = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
    twist = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
    solver = srsik.SingularityConsistentSolver(arm)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReversalWarning)
        run = srsik.simulate(solver, q, srsik.ConstantTwist(twist), 2.0, 4e-3, progress=False)
    assert run.scale.min() < -0.5  # reflected after the crossing
    for q_row in run.q[run.scale < 0.0][:20]:
        assert not solver.solve(q_row, twist).unexpected_reversal


def test_a_start_on_the_boundary_takes_the_branch_the_arm_moves_onto():
    arm = srsik.SRSArm.paper()
    q = np.radians([70.0, 20.0, 20.0, 0.0, 50.0, 20.0, 0.0])  # stretched: S4 = 0
    solver = srsik.SingularityConsistentSolver(arm)
    at = solver.solve(q, np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0]))
    assert at.scale == 0.0 and solver.elbow_sign is None
    moved = q + 1e-3 * at.qdot / np.abs(at.qdot).max()
    after = solver.solve(moved, np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0]))
    assert solver.elbow_sign == arm.elbow_branch(moved) and after.scale >= 0.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_rows_each_start_on_their_own_branch(backend):
    arm = srsik.SRSArm.kuka_iiwa14()
    q = _starts(arm, 300, seed=9)
    twists = np.random.default_rng(10).normal(size=(len(q), 6))
    solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    qdot, scale = solver.solve_batch(q, twists)
    assert np.all(scale > 0.0)
    fixed = srsik.SingularityConsistentSolver(arm, elbow_sign=+1, backend=backend)
    with pytest.warns(ReversalWarning, match="rows move against their command"):
        _, fixed_scale = fixed.solve_batch(q, twists)
    branches = np.array([arm.elbow_branch(row) for row in q])
    assert np.all((fixed_scale < 0.0) == (branches < 0))
    assert np.allclose(fixed_scale[branches > 0], scale[branches > 0], rtol=0, atol=0)


def test_the_positioning_solver_takes_the_start_branch_too():
    arm = srsik.SRSArm.kuka_iiwa14()
    for q in _starts(arm, 50, seed=11):
        solver = srsik.PositioningSolver(arm)
        solution = solver.solve(q[:4], np.array([0.05, -0.02, 0.03]))
        assert solution.scale > 0.0 and solver.elbow_sign == arm.elbow_branch(q)


def test_bad_elbow_signs_are_refused():
    arm = srsik.SRSArm.paper()
    for bad in (0, 2, True, 1.0, "+1"):
        with pytest.raises(srsik.exceptions.InvalidParameterError, match="elbow_sign"):
            srsik.SingularityConsistentSolver(arm, elbow_sign=bad)  # type: ignore[arg-type]


def _outwards(arm: srsik.SRSArm, q: np.ndarray, speed: float = 0.2) -> np.ndarray:
    flange = arm.fk(q)[:3, 3] - arm.shoulder
    return np.concatenate([speed * flange / np.linalg.norm(flange), np.zeros(3)])


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_jump_to_the_other_branch_is_reported(backend):
    """A solver reused for a new motion without start(): the arm is on the other branch
    without having passed the boundary (a jump of 120 deg in A4 between two solves)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    plus = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    minus = np.radians([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    assert solver.solve(plus, _outwards(arm, plus)).scale == 1.0
    with pytest.warns(ReversalWarning, match=r"on elbow branch -1 .*solver.start\(q\)"):
        jumped = solver.solve(minus, _outwards(arm, minus))
    assert jumped.scale == -1.0 and jumped.unexpected_reversal
    solver.start(minus)  # what the warning asks for: a new motion, forwards again
    assert solver.solve(minus, _outwards(arm, minus)).scale == 1.0


def test_the_warning_names_the_callers_line():
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    for twist in (_outwards(arm, q), list(_outwards(arm, q))):  # the short and general paths
        solver = srsik.SingularityConsistentSolver(arm, elbow_sign=-1)
        with pytest.warns(ReversalWarning) as caught:
            solver.solve(q, twist)
        assert caught[0].filename == __file__


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_refused_first_call_chooses_no_branch(backend):
    arm = srsik.SRSArm.kuka_iiwa14()
    plus = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    outside = np.radians([230.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])  # joint 1 beyond 170 deg
    solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    with pytest.raises(srsik.exceptions.JointLimitError, match="joint 1"):
        solver.solve(outside, _outwards(arm, plus))
    assert solver.elbow_sign is None
    assert solver.solve(plus, _outwards(arm, plus)).scale == 1.0 and solver.elbow_sign == 1
    positioning = srsik.PositioningSolver(arm, backend=backend)
    with pytest.raises(srsik.exceptions.JointLimitError):
        positioning.solve(outside[:4], np.array([0.1, 0.0, 0.0]))
    assert positioning.elbow_sign is None


def test_a_warning_through_simulate_names_the_callers_line_every_time():
    """Through simulate the warning names this file (not srsik's), so the default filter
    shows it for each call site rather than once per process."""
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    solver = srsik.SingularityConsistentSolver(arm, elbow_sign=-1)
    command = srsik.ConstantTwist(_outwards(arm, q))
    with pytest.warns(ReversalWarning) as caught:
        srsik.simulate(solver, q, command, 0.02, 1e-2, progress=False)
    assert [w.filename for w in caught] == [__file__]


def test_a_jump_from_near_the_boundary_is_a_jump():
    """From A4 = +22 deg (inside the slowed region) to -60 deg in one call: not a passage."""
    arm = srsik.SRSArm.kuka_iiwa14()
    near = np.radians([0.0, 30.0, 0.0, 22.0, 0.0, -60.0, 0.0])
    far = np.radians([0.0, 30.0, 0.0, -60.0, 0.0, 60.0, 0.0])
    solver = srsik.SingularityConsistentSolver(arm)
    solver.solve(near, _outwards(arm, near))
    with pytest.warns(ReversalWarning):
        assert solver.solve(far, _outwards(arm, far)).unexpected_reversal


def test_start_takes_the_solvers_own_length_of_q():
    arm = srsik.SRSArm.paper()
    with pytest.raises(srsik.exceptions.ShapeError, match="q"):
        srsik.SingularityConsistentSolver(arm).start(np.zeros(4))
    srsik.PositioningSolver(arm).start(np.full(4, 0.4))
