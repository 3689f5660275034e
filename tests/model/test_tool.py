"""A tool centre point (TCP) off axis 7: ``SRSArm.with_tool`` and everything that works at it.

The references are independent of the code under test: Pinocchio with the tool added as an
operational frame (``pin.Model.addFrame``) on the exported chain, central finite differences of
``fk``, the same arm without a tool driven by the flange twist of the rigid tool, and the
forward kinematics of the commanded motion.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, _rigid, random_configurations
from srsik.exceptions import InvalidParameterError, ToolOffsetWarning
from srsik.model.rotations import exp_so3, log_so3
from srsik.motion.following import PathFollower
from srsik.paths.flange import StraightPath, WristPath

#: 0.1 m along x and 0.15 m along z of the flange, turned: a torch-like tool.
TOOL = _rigid(0.9, [1.0, -2.0, 0.5], [0.1, 0.0, 0.15])

BARE = {
    "paper": srsik.SRSArm.paper(),
    "mapped": MAPPED,
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
}
TOOLED = {name: arm.with_tool(TOOL) for name, arm in BARE.items()}


@pytest.fixture(params=list(BARE), ids=list(BARE))
def name(request: pytest.FixtureRequest) -> str:
    return request.param


def _max_error(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def _lever(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    """p_tcp - p_f, world frame, from the two poses."""
    return arm.fk(q)[:3, 3] - arm.flange_pose(q)[:3, 3]


# ------------------------------------------------------------------ the model
def test_with_tool_keeps_the_arm_and_validates_the_transform():
    arm = TOOLED["mapped"]
    assert arm.tool_pose is not None and np.array_equal(np.array(arm.tool_pose), TOOL)
    assert arm.with_tool(None) == MAPPED and MAPPED.tool_pose is None
    assert arm != MAPPED and hash(arm) != hash(MAPPED)
    assert arm.name == MAPPED.name and arm.d_wf == MAPPED.d_wf
    bad = TOOL.copy()
    bad[:3, :3] *= 1.01
    with pytest.raises(InvalidParameterError, match="(?s)^tool_pose=.*must be a rotation"):
        MAPPED.with_tool(bad)
    with pytest.raises(InvalidParameterError, match="(?s)^tool_pose=.*finite"):
        MAPPED.with_tool(np.full((4, 4), np.nan))
    with pytest.raises(InvalidParameterError, match="(?s)^tool_pose=.*finite \\(4, 4\\)"):
        MAPPED.with_tool(np.eye(3))
    for value in ("abc", [[1.0, 2.0], [3.0]], np.eye(4, dtype=complex), np.eye(4, dtype=bool)):
        with pytest.raises(InvalidParameterError, match="(?s)^tool_pose=.*(must be real|ragged)"):
            MAPPED.with_tool(value)
    shear = TOOL.copy()
    shear[3, 0] = 0.5
    with pytest.raises(InvalidParameterError, match="(?s)^tool_pose=.*last row"):
        srsik.SRSArm(tool_pose=shear)


def test_fk_is_the_flange_pose_times_the_tool_and_the_wrist_is_unchanged(name):
    bare, arm = BARE[name], TOOLED[name]
    qs = random_configurations(32, seed=21)
    for q in qs:
        flange = bare.fk(q)
        assert _max_error(arm.flange_pose(q), flange) == 0.0
        assert _max_error(arm.fk(q), flange @ TOOL) < 1e-15
        assert _max_error(arm.flange_from_tcp(arm.fk(q)), flange) < 1e-15
        assert _max_error(arm.wrist_center_from_tcp(arm.fk(q)), bare.wrist_center(q)) < 1e-15
        assert _max_error(arm.wrist_center_from_flange(flange), bare.wrist_center(q)) < 1e-15
        # The singularity analysis is the wrist centre's: the tool does not enter it.
        assert srsik.singularity_measures(arm, q) == srsik.singularity_measures(bare, q)
    assert _max_error(arm.fk_batch(qs), np.array([arm.fk(q) for q in qs])) < 1e-15
    assert _max_error(arm.flange_pose_batch(qs), bare.fk_batch(qs)) == 0.0
    assert _max_error(arm.jacobian_batch(qs), np.array([arm.jacobian(q) for q in qs])) < 1e-15


def _pinocchio_with_tcp(bare: srsik.SRSArm):
    """Pinocchio's model of the exported bare arm, with the tool added as its own frame."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(srsik.to_urdf(bare, unlimited_range=2 * math.pi))
    flange = model.frames[model.getFrameId("flange", pin.FrameType.BODY)]
    placement = flange.placement * pin.SE3(TOOL[:3, :3].copy(), TOOL[:3, 3].copy())
    tcp = model.addFrame(pin.Frame("tcp", flange.parentJoint, placement, pin.FrameType.OP_FRAME))
    return pin, model, model.createData(), tcp


def test_fk_and_jacobian_match_pinocchio_at_the_tcp(name):
    bare, arm = BARE[name], TOOLED[name]
    pin, model, data, tcp = _pinocchio_with_tcp(bare)
    for q in random_configurations(64, seed=22):
        pin.framesForwardKinematics(model, data, q)
        assert _max_error(arm.fk(q), data.oMf[tcp].homogeneous) < 1e-12, q
        pin.computeJointJacobians(model, data, q)
        jacobian = pin.getFrameJacobian(model, data, tcp, pin.LOCAL_WORLD_ALIGNED)
        assert _max_error(arm.jacobian(q), jacobian) < 1e-12, q


def test_the_jacobian_is_the_derivative_of_fk(name):
    """Central differences of the TCP pose: position rows and the angular velocity of R."""
    arm = TOOLED[name]
    step = 1e-6
    for q in random_configurations(16, seed=23):
        pose, numeric = arm.fk(q), np.empty((6, 7))
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = step
            ahead, behind = arm.fk(q + dq), arm.fk(q - dq)
            numeric[:3, i] = (ahead[:3, 3] - behind[:3, 3]) / (2 * step)
            numeric[3:, i] = log_so3(ahead[:3, :3] @ behind[:3, :3].T) / (2 * step)
        assert _max_error(arm.jacobian(q), numeric) < 1e-8
        # The linear rows are those of the TCP point, not of the flange.
        lever = _lever(arm, q)
        assert np.linalg.norm(lever) == pytest.approx(np.linalg.norm(TOOL[:3, 3]), rel=1e-12)
        flange_rows = BARE[name].jacobian(q)
        expected = flange_rows[:3] + np.cross(flange_rows[3:].T, lever).T
        assert _max_error(arm.jacobian(q)[:3], expected) < 1e-14
        assert np.abs(pose[:3, 3] - arm.flange_pose(q)[:3, 3]).max() > 0.05


def test_compiled_kinematics_have_the_tool():
    """flange_pose_function (the follower's FK) and flange_jacobians (the baselines') with a
    tool, against the arm."""
    from srsik import _kernels as compiled  # numba is a dependency: the kernels are always there

    arm = TOOLED["mapped"]
    kernels, parameters = compiled.load(), compiled.arm_parameters(arm)
    pose_of = compiled.flange_pose_function(arm)
    for q in random_configurations(32, seed=24):
        assert _max_error(pose_of(q), arm.fk(q)) < 1e-15
        jacobian, wrist_jacobian = np.empty((6, 7)), np.empty((3, 4))
        kernels.flange_jacobians(q, parameters, jacobian, wrist_jacobian)
        assert _max_error(jacobian, arm.jacobian(q)) < 1e-15
        assert _max_error(wrist_jacobian, MAPPED.position_jacobian(q)) < 1e-15


# ------------------------------------------------------------------ the solvers
BACKENDS = ("numpy", "compiled")


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_tcp_twist_is_followed_exactly_by_the_tcp(name, backend):
    """J_tcp qdot = scale * twist; the rates are those of the bare arm for the flange twist
    of the rigid tool, v_f = v - omega x (p_tcp - p_f); command and residual are the TCP's."""
    bare, arm = BARE[name], TOOLED[name]
    rng = np.random.default_rng(25)
    branch_q = random_configurations(40, seed=26)
    tooled_solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    bare_solver = srsik.SingularityConsistentSolver(bare, backend=backend)
    for q in branch_q:
        if arm.lower_limits is not None:  # solvers refuse angles outside the limits
            q = np.clip(q, 0.95 * arm.lower_limits, 0.95 * arm.upper_limits)
        twist = rng.normal(size=6)
        tooled_solver.start(q)  # every configuration a new start (on its own branch)
        bare_solver.start(q)
        solution = tooled_solver.solve(q, twist)
        assert np.array_equal(solution.command, twist)
        if solution.exact:  # round-off grows with the rates (up to ~1e3 rad/s here)
            bound = 1e-13 * max(1.0, float(np.abs(solution.qdot).max()))
            achieved = arm.jacobian(q) @ solution.qdot
            assert _max_error(achieved, solution.scale * twist) < bound
            assert _max_error(solution.achieved, achieved) == 0.0
            assert np.abs(solution.residual).max() < bound
        flange_twist = twist.copy()
        flange_twist[:3] -= np.cross(twist[3:], _lever(arm, q))
        expected = bare_solver.solve(q, flange_twist)
        assert _max_error(solution.qdot, expected.qdot) < 1e-11
        assert solution.scale == pytest.approx(expected.scale, abs=1e-13)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_path_factor_rule_sets_the_wrist_s_radial_speed_at_a_tool(backend):
    """With a tool the path-factor rule still sets the wrist centre's radial speed to S4 times
    the ratio (from the wrist Jacobian), and its command is the TCP twist it followed."""
    arm = TOOLED["mapped"]
    solver = srsik.SingularityConsistentSolver(arm, rule="path_factor", backend=backend)
    rng = np.random.default_rng(27)
    for q in random_configurations(30, seed=28):
        twist, ratio = rng.normal(size=6), float(rng.normal())
        solution = solver.solve(q, twist, radial_velocity_over_s4=ratio)
        wrist_velocity = arm.position_jacobian(q) @ solution.qdot[:4]
        radial = arm.wrist_center(q) - arm.shoulder
        s4 = math.sin(float(arm.to_model(q)[3]))
        assert wrist_velocity @ radial / np.linalg.norm(radial) == pytest.approx(
            s4 * ratio, abs=1e-13 * max(1.0, float(np.abs(solution.qdot).max()))
        )
        if solution.exact:
            bound = 1e-13 * max(1.0, float(np.abs(solution.qdot).max()))
            assert np.abs(solution.residual).max() < bound
            # Only the twist's component along the singular direction e_z was changed.
            change = solution.command - twist
            assert np.abs(change[3:]).max() < 1e-15
            assert np.linalg.norm(np.cross(change[:3], radial)) < 1e-12


@pytest.mark.parametrize("rule", ("singularity_consistent", "path_factor"))
def test_both_backends_agree_at_a_tool(rule):
    arm = TOOLED["mapped"]
    fast = srsik.SingularityConsistentSolver(arm, rule=rule, backend="compiled")
    reference = srsik.SingularityConsistentSolver(arm, rule=rule, backend="numpy")
    rng = np.random.default_rng(29)
    qs, twists = random_configurations(60, seed=30), rng.normal(size=(60, 6))
    ratios = rng.normal(size=60) if rule == "path_factor" else None
    for k, (q, twist) in enumerate(zip(qs, twists, strict=True)):
        options = {} if ratios is None else {"radial_velocity_over_s4": float(ratios[k])}
        fast.start(q)  # every configuration its own motion
        reference.start(q)
        a, b = fast.solve(q, twist, **options), reference.solve(q, twist, **options)
        tolerance = 1e-12 + 1e-15 / max(b.wrist_sigma_min, 1e-15)
        assert a.regularized == b.regularized
        assert _max_error(a.qdot, b.qdot) <= tolerance * max(1.0, np.abs(b.qdot).max())
        assert _max_error(a.command, b.command) < 1e-12
    options = {} if ratios is None else {"radial_velocities_over_s4": ratios}
    batch_fast = fast.solve_batch(qs, twists, **options)
    batch_reference = reference.solve_batch(qs, twists, **options)
    assert _max_error(batch_fast[0], batch_reference[0]) < 1e-9
    assert _max_error(batch_fast[1], batch_reference[1]) < 1e-12


@pytest.mark.parametrize(
    "make",
    [
        lambda arm, backend: srsik.PseudoinverseSolver(arm, backend=backend),
        lambda arm, backend: srsik.DampedLeastSquaresSolver(arm, backend=backend),
    ],
    ids=["pinv", "dls"],
)
def test_the_baselines_work_at_the_tcp(make):
    arm = TOOLED["iiwa14"]
    rng = np.random.default_rng(31)
    for q in random_configurations(20, seed=32):
        q = np.clip(q, 0.95 * arm.lower_limits, 0.95 * arm.upper_limits)  # inside the limits
        twist = rng.normal(size=6)
        a, b = make(arm, "compiled"), make(arm, "numpy")
        fast, reference = a.solve(q, twist), b.solve(q, twist)
        assert np.allclose(fast.qdot, reference.qdot, rtol=1e-9, atol=1e-12)
        if isinstance(a, srsik.PseudoinverseSolver) and not fast.regularized:
            assert _max_error(arm.jacobian(q) @ fast.qdot, twist) < 1e-10


# ------------------------------------------------------------------ runs
PAPER = TOOLED["paper"]


def test_simulate_keeps_the_tcp_on_its_line_through_full_extension():
    """A straight TCP line (constant orientation, off-axis tool) that leaves the workspace: the
    SC solver slows, the elbow passes full extension (S4 = 0) and the motion runs back along
    the line; the TCP's FK stays on the commanded line throughout."""
    q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
    start = PAPER.fk(q0)
    outward = PAPER.wrist_center(q0) - PAPER.shoulder
    direction = outward / np.linalg.norm(outward) + np.array([0.0, 0.4, 0.0])
    twist = np.concatenate([0.3 * direction / np.linalg.norm(direction), np.zeros(3)])
    command = srsik.ConstantTwist(twist)
    run = srsik.simulate(srsik.SingularityConsistentSolver(PAPER), q0, command, 3.0, dt=2e-3)
    assert run.completed
    assert run.scale.min() < -0.99 and run.scale.max() == 1.0  # out, then reflected back
    s4 = run.measures["s4"]
    assert s4.min() < 0.0 < s4.max()  # through full extension
    assert _max_error(run.flange_pose, PAPER.fk_batch(run.q)) == 0.0
    position, orientation = command.deviations(start, run.flange_pose)
    assert position.max() < 1e-9 and orientation.max() < 1e-9
    assert _max_error(run.achieved, run.scale[:, None] * run.command) < 1e-11
    # The flange is not on a line: the tool is what is kept straight.
    flange = PAPER.flange_pose_batch(run.q)
    assert (
        _max_error(flange[:, :3, 3] - run.flange_pose[:, :3, 3], flange[0, :3, 3] - start[:3, 3])
        < 1e-9
    )
    # The commanded wrist path (ConstantTwist.wrist_centers, through the tool) is the run's.
    s = np.array([command.path_parameter(start, pose[:3, 3]) for pose in run.flange_pose])
    assert _max_error(command.wrist_centers(PAPER, start, s), run.wrist_center) < 1e-9


def _pose_ik(arm: srsik.SRSArm, target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint angles with ``arm.fk(q) == target`` (Newton steps on the pose error)."""
    for _ in range(50):
        pose = arm.fk(q)
        error = np.concatenate(
            [target[:3, 3] - pose[:3, 3], log_so3(target[:3, :3] @ pose[:3, :3].T)]
        )
        if np.abs(error).max() < 1e-14:
            return q
        q = q + np.linalg.pinv(arm.jacobian(q)) @ error
    raise AssertionError("no inverse kinematics")  # pragma: no cover


def _unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def _farthest(arm: srsik.SRSArm, wrist: WristPath, s_end: float) -> np.ndarray:
    """The wrist path's point farthest from the shoulder over s in [0, s_end]: a grid, then a
    bounded scalar search around its best point."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(0.0, s_end, 2001)
    k = int(np.argmax(np.linalg.norm(wrist(grid) - arm.shoulder, axis=1)))
    found = minimize_scalar(
        lambda s: -float(np.linalg.norm(wrist(np.array([s]))[0] - arm.shoulder)),
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return wrist(np.array([found.x]))[0]


def _tangent_tcp_line(arm: srsik.SRSArm) -> tuple[StraightPath, np.ndarray]:
    """A straight TCP segment, 0.3 m, the tool turning at 5 rad/m, whose wrist path touches the
    outer boundary from inside at its middle.

    At the middle the wrist sits at p_S + r u with the TCP folded back towards the shoulder
    (lever l = p_tcp - w with l . u < 0). The tool turns about a, the unit part of l normal to
    u, while the TCP moves along d = u x a: then (w - p_S) . w' = 0 there, and the distance
    has a maximum if |w'|^2 + r kappa^2 (l . u) < 0 (here 2 < 5.5 per m^2). The segment is
    shifted radially until that maximum is on the boundary."""
    u = _unit([0.6, 0.3, 0.74])
    wrist = arm.shoulder + 0.98 * arm.outer_reach * u
    q_mid = np.concatenate([arm.wrist_position_ik(wrist, 1), (0.4, 2.3, 0.5)])
    middle = arm.fk(q_mid)
    lever = middle[:3, 3] - wrist
    assert lever @ u < -0.2
    a = _unit(lever - (lever @ u) * u)
    d = np.cross(u, a)
    kappa, half = 5.0, 0.15

    def pose(s: float, shift: np.ndarray) -> np.ndarray:
        result = np.eye(4)
        result[:3, :3] = exp_so3(a * kappa * s) @ middle[:3, :3]
        result[:3, 3] = middle[:3, 3] + shift + d * s
        return result

    shift, q0 = np.zeros(3), q_mid
    for _ in range(20):
        path = StraightPath(pose(-half, shift), pose(half, shift))
        q0 = _pose_ik(arm, path.start, q0)
        farthest = _farthest(arm, WristPath(arm, path), path.s_end)
        radial = farthest - arm.shoulder
        step = arm.outer_reach - float(np.linalg.norm(radial))
        shift = shift + step * radial / np.linalg.norm(radial)
        if abs(step) < 1e-13:
            return path, q0
    raise AssertionError("no tangent line")  # pragma: no cover


def test_the_follower_takes_a_tcp_line_through_full_extension():
    """A straight TCP line with the tool turning: its wrist path (through the tool) touches the
    outer boundary; the follower passes it at full speed (b = 1, S4 changes sign) and the
    TCP's FK stays on the line, the orientation on its turn."""
    path, q0 = _tangent_tcp_line(PAPER)
    wrist = WristPath(PAPER, path)
    grid = np.linspace(path.s_start, path.s_end, 2001)
    distance = np.linalg.norm(wrist(grid) - PAPER.shoulder, axis=1)
    contact = int(np.argmax(distance))
    assert contact == 1000  # in the middle: a tangent contact
    assert distance.max() == pytest.approx(PAPER.outer_reach, abs=1e-12)
    # The wrist path is that of the flange poses T_tcp T_tool^-1 (independent evaluation).
    for s in grid[::200]:
        flange = path.pose(float(s)) @ np.linalg.inv(TOOL)
        expected = flange[:3, 3] - PAPER.d_wf * flange[:3, 2]
        assert _max_error(wrist(np.array([s]))[0], expected) < 1e-14
    speed = 0.1
    follower = PathFollower(srsik.SingularityConsistentSolver(PAPER), path, speed)
    assert [c.kind for c in follower.contacts] == ["tangent"]
    run = follower.run(q0, path.s_end / speed + 0.1, dt=4e-3)
    assert np.all(run.scale == 1.0) and np.any(run.path_factor)
    assert np.sign(run.elbow_index[0]) == -np.sign(run.elbow_index[-1]) != 0.0
    assert run.s[-1] == pytest.approx(path.s_end, abs=1e-12)
    # Independently of the run's own error record: FK of the TCP against the line.
    poses = PAPER.fk_batch(run.q)
    offsets = poses[:, :3, 3] - path.start[:3, 3]
    along = offsets @ path.direction
    assert np.linalg.norm(offsets - np.outer(along, path.direction), axis=1).max() < 1e-9
    for pose, s in zip(poses[::10], run.s[::10], strict=True):
        turn = log_so3(pose[:3, :3] @ path.pose(float(s))[:3, :3].T)
        assert np.linalg.norm(turn) < 1e-9
    assert np.abs(along - run.s).max() < 1e-9


# ------------------------------------------------------------------ URDF
def _iiwa_with_torch() -> tuple[str, str]:
    """The pybullet iiwa URDF with a fixed ``torch`` link off the flange axis."""
    pybullet_data = pytest.importorskip("pybullet_data")
    import os

    path = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")
    with open(path) as handle:
        text = handle.read()
    torch = (
        '<link name="torch"/><joint name="torch_joint" type="fixed">'
        '<parent link="lbr_iiwa_link_7"/><child link="torch"/>'
        '<origin xyz="0.1 0.02 0.15" rpy="0.4 -0.9 0.3"/></joint></robot>'
    )
    return text.replace("</robot>", torch), "lbr_iiwa_link_0"


def test_from_urdf_takes_an_off_axis_tip_as_the_tool():
    pin = pytest.importorskip("pinocchio")
    pytest.importorskip("yourdfpy")
    text, base = _iiwa_with_torch()
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits  # not the file's placeholders
    with pytest.warns(ToolOffsetWarning, match="'torch' lies 0.10198 m off the last joint"):
        arm = srsik.from_urdf(text, base, "torch", velocity_limits=rates)
    assert arm.tool_pose is not None
    flange_only = srsik.from_urdf(text, base, "lbr_iiwa_link_7", velocity_limits=rates)
    assert flange_only.tool_pose is None
    # The flange is the torch's foot on axis 7: 0.15 m past the last link frame.
    assert arm.d_wf == pytest.approx(flange_only.d_wf + 0.15, abs=1e-12)
    model = pin.buildModelFromXML(text)
    data, frame = model.createData(), model.getFrameId("torch")
    for q in random_configurations(40, seed=33):
        q = np.clip(q, arm.lower_limits, arm.upper_limits)
        pin.framesForwardKinematics(model, data, q)
        # The URDF's numbers are rounded (its chain is S-R-S to ~1e-13 m): 1e-10 as for iiwa.
        assert _max_error(arm.fk(q), data.oMf[frame].homogeneous) < 1e-10, q
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert _max_error(arm.jacobian(q), jacobian) < 1e-10, q
        assert _max_error(arm.wrist_center(q), flange_only.wrist_center(q)) < 1e-12


def test_to_urdf_writes_the_tool_as_a_tcp_link():
    pin = pytest.importorskip("pinocchio")
    arm = TOOLED["mapped"]
    text = srsik.to_urdf(arm, unlimited_range=2 * math.pi)
    assert 'name="tcp_joint" type="fixed"' in text
    assert "tcp_joint" not in srsik.to_urdf(MAPPED, unlimited_range=2 * math.pi)
    with pytest.raises(InvalidParameterError, match="tcp_link='link3': must differ"):
        srsik.to_urdf(arm, tcp_link="link3")
    model = pin.buildModelFromXML(text)
    data = model.createData()
    tcp, flange = model.getFrameId("tcp"), model.getFrameId("flange")
    for q in random_configurations(16, seed=34):
        pin.framesForwardKinematics(model, data, q)
        assert _max_error(arm.fk(q), data.oMf[tcp].homogeneous) < 1e-12
        assert _max_error(arm.flange_pose(q), data.oMf[flange].homogeneous) < 1e-12
    pytest.importorskip("yourdfpy")
    back = srsik.from_urdf(text, "base_link", "flange")
    assert back.tool_pose is None
    with pytest.warns(ToolOffsetWarning):
        tooled = srsik.from_urdf(text, "base_link", "tcp")
    for q in random_configurations(8, seed=35):
        assert _max_error(back.fk(q), MAPPED.fk(q)) < 1e-12
        assert _max_error(tooled.fk(q), arm.fk(q)) < 1e-12
        assert _max_error(tooled.jacobian(q), arm.jacobian(q)) < 1e-12
