"""URDF import: a real iiwa URDF against Pinocchio, the preset, and the S-R-S checks.

The iiwa URDF is the one pybullet ships (pybullet_data/kuka_iiwa/model.urdf): an iiwa 14 R820
whose last link frame sits 0.081 m past the wrist centre.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError, ToolOffsetWarning
from srsik.urdf import NotSRSError

pybullet_data = pytest.importorskip("pybullet_data")
pin = pytest.importorskip("pinocchio")
pytest.importorskip("yourdfpy")

IIWA_URDF = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")


def iiwa_text() -> str:
    with open(IIWA_URDF) as handle:
        return handle.read()


BASE, TIP = "lbr_iiwa_link_0", "lbr_iiwa_link_7"


@pytest.fixture(scope="module")
def iiwa():
    return srsik.from_urdf(IIWA_URDF, BASE, TIP)


@pytest.fixture(scope="module")
def reference():
    model = pin.buildModelFromUrdf(IIWA_URDF)
    return model, model.createData(), model.getFrameId(TIP)


def random_angles(arm, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower_limits, arm.upper_limits, (count, 7))


def test_geometry_and_convention_of_the_iiwa_urdf(iiwa):
    assert (iiwa.d_bs, iiwa.d_se, iiwa.d_ew, iiwa.d_wf) == pytest.approx((0.36, 0.42, 0.40, 0.081))
    assert iiwa.joint_signs == (1, 1, 1, -1, 1, 1, 1)
    assert np.allclose(iiwa.joint_offsets, 0.0, atol=1e-9)
    assert iiwa.position_limits[6] == pytest.approx((-math.radians(175), math.radians(175)))


def test_fk_and_jacobian_agree_with_pinocchio(iiwa, reference):
    model, data, frame = reference
    for q in random_angles(iiwa, 100, seed=1):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        pose = iiwa.fk(q)
        assert np.abs(pose[:3, 3] - placement.translation).max() < 1e-10
        assert np.abs(pose[:3, :3] - placement.rotation).max() < 1e-10
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(iiwa.jacobian(q) - jac).max() < 1e-10


def test_the_preset_agrees_with_the_urdf_import(iiwa):
    preset = srsik.SRSArm.kuka_iiwa14(d_wf=0.081)
    for q in random_angles(iiwa, 50, seed=2):
        assert np.abs(preset.fk(q) - iiwa.fk(q)).max() < 1e-10
        assert np.abs(preset.jacobian(q) - iiwa.jacobian(q)).max() < 1e-10
    assert preset.joint_signs == iiwa.joint_signs
    assert np.allclose(np.array(preset.position_limits), np.array(iiwa.position_limits), atol=1e-9)


def test_the_solver_contract_on_the_imported_arm(iiwa):
    solver = srsik.SingularityConsistentSolver(iiwa)
    twist = np.array([0.1, -0.2, 0.05, 0.1, 0.0, -0.2])
    for q in random_angles(iiwa, 30, seed=3):
        solution = solver.solve(q, twist)
        if solution.exact:
            residual = iiwa.jacobian(q) @ solution.qdot - solution.scale * twist
            assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(twist)


def _shift_joint_origin(urdf: str, joint: str, offset: str) -> str:
    pattern = rf'(<joint name="{joint}"[^>]*>.*?<origin[^>]*xyz=")([^"]*)(")'

    def shift(match: re.Match) -> str:
        values = [float(v) for v in match.group(2).split()]
        values = [v + float(o) for v, o in zip(values, offset.split(), strict=True)]
        return match.group(1) + " ".join(repr(v) for v in values) + match.group(3)

    changed, count = re.subn(pattern, shift, urdf, count=1, flags=re.S)
    assert count == 1
    return changed


def test_a_nearly_srs_chain_is_refused_with_the_measured_offset(reference):
    """Like some published iiwa descriptions: joint 3 a fraction of a millimetre off axis."""
    urdf = _shift_joint_origin(iiwa_text(), "lbr_iiwa_joint_3", "0.0003 0 0")
    with pytest.raises(NotSRSError, match="shoulder axes 1-3 meet in one point") as info:
        srsik.from_urdf(urdf, BASE, TIP)
    assert info.value.measured == pytest.approx(3e-4, rel=1e-3)  # axes 2 and 3 miss by 0.3 mm
    assert "pass a larger tolerance" in str(info.value)
    accepted = srsik.from_urdf(urdf, BASE, TIP, tolerance=1e-3)
    # The idealised arm then differs from the URDF by about the offset, no more.
    model = pin.buildModelFromXML(urdf)
    data, frame = model.createData(), model.getFrameId(TIP)
    for q in random_angles(accepted, 20, seed=4):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        assert np.linalg.norm(accepted.fk(q)[:3, 3] - data.oMf[frame].translation) < 1e-3


def test_an_elbow_offset_along_its_axis_is_refused():
    urdf = _shift_joint_origin(iiwa_text(), "lbr_iiwa_joint_5", "0.01 0 0")
    with pytest.raises(NotSRSError, match="fails by"):
        srsik.from_urdf(urdf, BASE, TIP)


def test_too_few_joints_and_bad_links_are_refused():
    with pytest.raises(InvalidParameterError, match="holds 6 revolute joints; an S-R-S arm has 7"):
        srsik.from_urdf(IIWA_URDF, BASE, "lbr_iiwa_link_6")
    with pytest.raises(InvalidParameterError, match="tip_link"):
        srsik.from_urdf(IIWA_URDF, BASE, "no_such_link")
    with pytest.raises(InvalidParameterError, match="tolerance"):
        srsik.from_urdf(IIWA_URDF, BASE, TIP, tolerance=0.0)


def _bent_urdf() -> str:
    """An S-R-S chain whose zero has the elbow bent 30 deg, a yawed base and a turned tip."""
    joint = (
        '<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>'
        '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="2"/></joint>'
    )
    specs = [
        ("0 0 0.2", "0 0 0.4", "0 0 1"),
        ("0 0 0.1", "0 0 0", "0 1 0"),
        ("0 0 0", "0 0 0", "0 0 1"),
        ("0 0 0.4", "0 0.5236 0", "0 -1 0"),  # the elbow bent by 30 deg at zero
        ("0 0 0.35", "0 0 0", "0 0 1"),
        ("0 0 0", "0 0 0", "0 1 0"),
        ("0 0 0", "0 0 0.7", "0 0 -1"),
    ]
    links = "".join(f'<link name="l{i}"/>' for i in range(8)) + '<link name="tool"/>'
    joints = "".join(
        joint.format(i=i + 1, p=i, xyz=xyz, rpy=rpy, axis=axis)
        for i, (xyz, rpy, axis) in enumerate(specs)
    )
    tool = (
        '<joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 1.2"/></joint>'
    )
    return f'<robot name="bent">{links}{joints}{tool}</robot>'


def test_offsets_base_pose_and_tip_rotation_are_derived():
    urdf = _bent_urdf()
    arm = srsik.from_urdf(urdf, "l0", "tool")
    assert arm.joint_offsets[3] == pytest.approx(0.5236, abs=1e-12)
    assert arm.joint_signs[3] == -1 and arm.joint_signs[6] == -1
    assert (arm.d_bs, arm.d_se, arm.d_ew, arm.d_wf) == pytest.approx((0.3, 0.4, 0.35, 0.1))
    model = pin.buildModelFromXML(urdf)
    data, frame = model.createData(), model.getFrameId("tool")
    for q in np.random.default_rng(5).uniform(-3, 3, (40, 7)):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        assert np.abs(arm.fk(q)[:3, 3] - data.oMf[frame].translation).max() < 1e-12
        assert np.abs(arm.fk(q)[:3, :3] - data.oMf[frame].rotation).max() < 1e-12
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(arm.jacobian(q) - jac).max() < 1e-12


def test_a_tool_point_off_the_last_axis_becomes_the_tool():
    """A lateral tool offset is not silently dropped: it becomes the arm's tool, and says so."""
    urdf = _bent_urdf().replace('xyz="0 0 0.1" rpy="0 0 1.2"', 'xyz="0.02 0 0.1" rpy="0 0 1.2"')
    with pytest.warns(ToolOffsetWarning, match="0.02 m off the last joint axis") as record:
        arm = srsik.from_urdf(urdf, "l0", "tool")
    assert record[0].message.distance == pytest.approx(0.02, rel=1e-9)
    assert arm.d_wf == pytest.approx(0.1, abs=1e-12)
    assert np.linalg.norm(np.array(arm.tool_pose)[:3, 3]) == pytest.approx(0.02, rel=1e-9)
    model = pin.buildModelFromXML(urdf)
    data, frame = model.createData(), model.getFrameId("tool")
    for q in np.random.default_rng(6).uniform(-3, 3, (20, 7)):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        assert np.abs(arm.fk(q) - data.oMf[frame].homogeneous).max() < 1e-12


def test_a_joint_without_limits_keeps_the_others():
    urdf = iiwa_text().replace(
        '<joint name="lbr_iiwa_joint_7" type="revolute">',
        '<joint name="lbr_iiwa_joint_7" type="continuous">',
    )
    arm = srsik.from_urdf(urdf, BASE, TIP)
    assert arm.position_limits[6] == (-math.inf, math.inf)
    assert arm.position_limits[0] == pytest.approx((-2.96705972839, 2.96705972839))
    solution = srsik.SingularityConsistentSolver(arm).solve(np.full(7, 0.3), np.ones(6))
    assert np.all(np.isfinite(solution.qdot))
