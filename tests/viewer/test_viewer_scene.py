"""The viewer's arm geometry against independent kinematics: Pinocchio on the iiwa URDF that
pybullet ships, the closed-form IK for the elbow circle, scipy for quaternions, and the
divergence theorem for the capsule mesh."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.viewer.scene import (
    arm_capsules,
    arm_points,
    branch_fins,
    capsule_mesh,
    joint_frames,
    matrix_from_wxyz,
    rotate,
    segment_pose,
    wxyz_from_matrix,
)
from srsik.viewer.stage import elbow_circle


def _random_q(arm: srsik.SRSArm, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower_limits, arm.upper_limits, (count, 7))


def test_capsule_ends_are_the_joint_origins_of_pinocchio_on_the_real_iiwa_urdf() -> None:
    pybullet_data = pytest.importorskip("pybullet_data")
    pin = pytest.importorskip("pinocchio")
    pytest.importorskip("yourdfpy")
    path = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits  # the URDF's are placeholders
    arm = srsik.from_urdf(path, "lbr_iiwa_link_0", "lbr_iiwa_link_7", velocity_limits=rates)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    tip = model.getFrameId("lbr_iiwa_link_7")
    # Joints 2, 4 and 6 of this URDF sit on the shoulder, elbow and wrist centres.
    origin = {
        name: model.getJointId(f"lbr_iiwa_joint_{k}")
        for name, k in (("shoulder", 2), ("elbow", 4), ("wrist", 6))
    }
    for q in _random_q(arm, 20, seed=3):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        expected = {name: data.oMi[j].translation for name, j in origin.items()}
        expected["flange"] = data.oMf[tip].translation
        capsules = {c.name: c for c in arm_capsules(arm, q)}
        assert np.allclose(capsules["upper_arm"].start, expected["shoulder"], atol=1e-9)
        assert np.allclose(capsules["upper_arm"].end, expected["elbow"], atol=1e-9)
        assert np.allclose(capsules["forearm"].end, expected["wrist"], atol=1e-9)
        assert np.allclose(capsules["hand"].end, expected["flange"], atol=1e-9)
        assert capsules["base"].length == pytest.approx(arm.d_bs)


def test_links_join_end_to_start_and_the_tool_ends_at_the_tcp() -> None:
    tool = np.eye(4)
    tool[:3, 3] = [0.02, 0.0, 0.11]
    arm = srsik.SRSArm.kuka_iiwa14().with_tool(tool)
    for q in _random_q(arm, 10, seed=5):
        capsules = arm_capsules(arm, q)
        assert [c.name for c in capsules] == ["base", "upper_arm", "forearm", "hand", "tool"]
        for first, second in zip(capsules[:-1], capsules[1:], strict=True):
            assert np.array_equal(first.end, second.start)
        assert np.allclose(capsules[-1].end, arm.fk(q)[:3, 3], atol=1e-12)
        lengths = [c.length for c in capsules[:4]]
        assert np.allclose(lengths, [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wf], atol=1e-12)


def test_an_arm_without_base_offset_or_tool_has_three_links() -> None:
    arm = srsik.SRSArm.paper()
    q = np.radians([70, 20, 20, 50, 50, 20, 0])
    assert [c.name for c in arm_capsules(arm, q)] == ["upper_arm", "forearm", "hand"]
    assert np.allclose(arm_points(arm, q)["tcp"], arm.fk(q)[:3, 3])


def test_segment_pose_points_z_along_the_segment() -> None:
    rng = np.random.default_rng(0)
    directions = [*rng.normal(size=(50, 3)), np.array([0, 0, -2.0]), np.array([0, 0, 3.0])]
    for direction in directions:
        start = rng.normal(size=3)
        wxyz, position = segment_pose(start, start + direction)
        length = np.linalg.norm(direction)
        assert np.linalg.norm(wxyz) == pytest.approx(1.0)
        assert np.allclose(position, start)
        assert np.allclose(rotate(wxyz, [0, 0, length]), direction, atol=1e-12)
        assert np.allclose(matrix_from_wxyz(wxyz) @ [0, 0, length], direction, atol=1e-12)


def test_quaternions_agree_with_scipy() -> None:
    rotations = Rotation.random(200, random_state=1)
    special = Rotation.from_rotvec([[math.pi, 0, 0], [0, math.pi, 0], [0, 0, math.pi], [0, 0, 0]])
    for rotation in [*rotations, *special]:
        matrix = rotation.as_matrix()
        x, y, z, w = rotation.as_quat()
        ours = wxyz_from_matrix(matrix)
        assert np.allclose(matrix_from_wxyz(ours), matrix, atol=1e-12)
        assert min(np.abs(ours - [w, x, y, z]).max(), np.abs(ours + [w, x, y, z]).max()) < 1e-12
        assert np.allclose(matrix_from_wxyz([w, x, y, z]), matrix, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="wxyz"):
        matrix_from_wxyz([0, 0, 0, 0])


@pytest.mark.parametrize(("length", "radius"), [(0.42, 0.05), (0.0, 0.1), (1.0, 0.01)])
def test_capsule_mesh_is_a_closed_outward_capsule(length: float, radius: float) -> None:
    vertices, faces = capsule_mesh(length, radius, segments=48, rings=12)
    v = vertices.astype(float)
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # > 0: normals outwards
    exact = math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3
    assert volume == pytest.approx(exact, rel=0.02)
    # Every vertex at the radius from the segment, so the surface is the capsule's.
    along = np.clip(v[:, 2], 0.0, length)
    distance = np.linalg.norm(v - np.column_stack([0 * along, 0 * along, along]), axis=1)
    assert np.allclose(distance, radius, rtol=0.0, atol=1e-6)  # float32
    # Closed: every edge is shared by two faces with opposite directions.
    edges = {
        (int(p), int(q))
        for f in faces
        for p, q in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))
        if p != q
    }
    assert all((q, p) in edges for p, q in edges)


def test_capsule_mesh_refuses_a_bad_radius() -> None:
    with pytest.raises(InvalidParameterError, match="radius"):
        capsule_mesh(0.3, 0.0)
    with pytest.raises(InvalidParameterError, match="length"):
        capsule_mesh(-0.1, 0.05)


def test_the_elbow_circle_is_where_the_closed_form_ik_puts_the_elbow() -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([20, 40, -30, 70, 10, -50, 30])
    pose, own = arm.fk(q), srsik.branch(arm, q)
    angles = np.linspace(-3.0, 3.0, 13)
    circle = elbow_circle(arm, q, angles)
    for psi, point in zip(angles, circle, strict=True):
        joints = srsik.ik(arm, pose, float(psi), own)
        assert np.allclose(arm.elbow(joints), point, atol=1e-9)


def test_joint_frames_turn_about_the_jacobians_axes() -> None:
    base = np.eye(4)
    base[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    arm = dataclasses.replace(srsik.SRSArm.kuka_iiwa14(), base_pose=base)
    for q in _random_q(arm, 10, seed=8):
        frames = joint_frames(arm, q)
        axes = arm.jacobian(q)[3:]  # world axis of each joint (robot sign included)
        previous = [base[:3, :3], *frames[:-1]]
        for i in range(7):
            column = previous[i][:, 2] if i % 2 == 0 else previous[i][:, 1]
            assert np.allclose(arm.joint_signs[i] * column, axes[:, i], atol=1e-12)
        tip = arm.flange_pose(q)[:3, :3]
        assert np.allclose(frames[6][:, 2], tip[:, 2], atol=1e-12)  # the flange's z axis


def test_all_eight_branches_share_the_links_and_differ_in_their_fins() -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([20, 40, -30, 70, 10, -50, 30])
    branches = srsik.ik_all(arm, arm.fk(q), srsik.arm_angle(arm, q))
    assert len(branches) == 8
    points = [arm_points(arm, joints) for _, joints in branches]
    for other in points[1:]:
        assert all(np.allclose(other[name], points[0][name], atol=1e-9) for name in other)
    fins = [branch_fins(arm, joints) for _, joints in branches]
    directions = {tuple(np.round(f[:, 1] - f[:, 0], 6).ravel()) for f in fins}
    assert len(directions) == 8  # each branch has its own fins
    # A shoulder or wrist flip (the other Euler decomposition) turns its fin half a turn.
    by_signs = {signs: fin for (signs, _), fin in zip(branches, fins, strict=True)}
    for signs, fin in by_signs.items():
        for k in (0, 2):
            flipped = tuple(-s if j == k else s for j, s in enumerate(signs))
            other = by_signs[flipped]
            assert np.allclose(fin[k, 1] - fin[k, 0], -(other[k, 1] - other[k, 0]), atol=1e-9)
