"""URDF import: a real iiwa URDF against Pinocchio, the preset, and the S-R-S checks.

The iiwa URDF is the one pybullet ships (pybullet_data/kuka_iiwa/model.urdf): an iiwa 14 R820
whose last link frame sits 0.081 m past the wrist centre, with 10 rad/s written as every joint's
velocity limit (a placeholder: KUKA gives 1.31-2.36 rad/s), so the tests pass KUKA's figures.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pickle
import re
import warnings

import numpy as np
import pytest

import srsik
from srsik.exceptions import (
    IdealisationWarning,
    InvalidParameterError,
    NotSRSError,
    PlaceholderVelocityWarning,
    RobotDescriptionError,
    SrsikError,
    ToolOffsetWarning,
)

pybullet_data = pytest.importorskip("pybullet_data")
pin = pytest.importorskip("pinocchio")
pytest.importorskip("yourdfpy")

IIWA_URDF = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")


def iiwa_text() -> str:
    with open(IIWA_URDF) as handle:
        return handle.read()


BASE, TIP = "lbr_iiwa_link_0", "lbr_iiwa_link_7"
KUKA_RATES = srsik.SRSArm.kuka_iiwa14().velocity_limits  # KUKA's figures, rad/s


@pytest.fixture(scope="module")
def iiwa():
    return srsik.from_urdf(IIWA_URDF, BASE, TIP, velocity_limits=KUKA_RATES)


@pytest.fixture(scope="module")
def reference():
    model = pin.buildModelFromUrdf(IIWA_URDF)
    return model, model.createData(), model.getFrameId(TIP)


def random_angles(arm, count, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower_limits, arm.upper_limits, (count, 7))


def pinocchio_differences(arm, urdf: str, tip: str, angles) -> tuple[float, float]:
    """Largest flange position (m) and orientation (rad) difference between ``arm`` and
    Pinocchio's kinematics of the URDF text over ``angles``."""
    model = pin.buildModelFromXML(urdf)
    data, frame = model.createData(), model.getFrameId(tip)
    position = orientation = 0.0
    for q in angles:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pose = arm.fk(q)
        placement = data.oMf[frame]
        position = max(position, float(np.linalg.norm(pose[:3, 3] - placement.translation)))
        turn = pin.log3(pose[:3, :3].T @ placement.rotation)
        orientation = max(orientation, float(np.linalg.norm(turn)))
    return position, orientation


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
        solver.start(q)  # every configuration its own motion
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
    assert "pass a larger tolerance (length_tolerance=)" in str(info.value)
    with pytest.warns(IdealisationWarning, match="differs from the description by up to") as record:
        accepted = srsik.from_urdf(
            urdf, BASE, TIP, length_tolerance=1e-3, angle_tolerance=1e-3, velocity_limits=KUKA_RATES
        )
    (report,) = record
    assert report.filename == __file__  # the warning points at the caller's line
    assert ("shoulder axes 1-3 meet in one point", pytest.approx(3e-4, rel=1e-3), "m") in (
        report.message.conditions
    )
    # The reported FK error is the one Pinocchio measures on the URDF: the idealised arm
    # differs from it by about the offset, no more.
    position, orientation = pinocchio_differences(
        accepted, urdf, TIP, random_angles(accepted, 400, 4)
    )
    assert 2e-4 < position < 1e-3
    assert report.message.position_error == pytest.approx(position, rel=0.2)
    assert report.message.orientation_error == pytest.approx(orientation, rel=0.2)


def test_an_elbow_offset_along_its_axis_is_refused():
    urdf = _shift_joint_origin(iiwa_text(), "lbr_iiwa_joint_5", "0.01 0 0")
    with pytest.raises(NotSRSError, match="fails by"):
        srsik.from_urdf(urdf, BASE, TIP)


def test_too_few_joints_and_bad_links_are_refused():
    with pytest.raises(InvalidParameterError, match="holds 6 revolute joints; an S-R-S arm has 7"):
        srsik.from_urdf(IIWA_URDF, BASE, "lbr_iiwa_link_6")
    with pytest.raises(InvalidParameterError, match="tip_link"):
        srsik.from_urdf(IIWA_URDF, BASE, "no_such_link")
    for keyword in ("length_tolerance", "angle_tolerance"):
        for bad in (0.0, -1e-3, math.nan, math.inf, True, "1e-3"):
            with pytest.raises(InvalidParameterError, match=keyword):
                srsik.from_urdf(IIWA_URDF, BASE, TIP, **{keyword: bad})


def _bent_urdf() -> str:
    """An S-R-S chain whose zero has the elbow bent 30 deg, a yawed base and a turned tip."""
    joint = (
        '<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>'
        '<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="{rate}"/></joint>'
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
        joint.format(i=i + 1, p=i, xyz=xyz, rpy=rpy, axis=axis, rate=1.5 + 0.1 * i)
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
    assert record[0].filename == __file__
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
    arm = srsik.from_urdf(urdf, BASE, TIP, velocity_limits=KUKA_RATES)
    assert arm.position_limits[6] == (-math.inf, math.inf)
    assert arm.position_limits[0] == pytest.approx((-2.96705972839, 2.96705972839))
    solution = srsik.SingularityConsistentSolver(arm).solve(np.full(7, 0.3), np.ones(6))
    assert np.all(np.isfinite(solution.qdot))


# ----------------------------------------------------------------- tolerances and limits
def test_pi_over_two_written_as_1_5708_is_accepted_and_its_fk_error_reported():
    """Hand-written and xacro files round pi/2 to 1.5708 (3.7e-6 rad off): accepted at the
    default tolerances, with the FK error that Pinocchio measures on the same file."""
    urdf = iiwa_text().replace("1.57079632679", "1.5708")
    assert urdf.count("1.5708") == 6
    with pytest.warns(IdealisationWarning) as record:
        arm = srsik.from_urdf(urdf, BASE, TIP, velocity_limits=KUKA_RATES)
    (report,) = record
    position, orientation = pinocchio_differences(arm, urdf, TIP, random_angles(arm, 400, 6))
    assert 1e-6 < position < 1e-5 and 3e-6 < orientation < 1e-4
    assert report.message.position_error == pytest.approx(position, rel=0.3)
    assert report.message.orientation_error == pytest.approx(orientation, rel=0.3)
    assert report.message.samples > 200
    units = {unit for _, _, unit in report.message.conditions}
    assert units == {"m", "rad"}


def test_an_exact_chain_is_not_reported_as_idealised(iiwa):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        srsik.from_urdf(IIWA_URDF, BASE, TIP, velocity_limits=KUKA_RATES)


def test_lengths_and_angles_have_separate_tolerances():
    """A large angle tolerance no longer admits lengths: the 0.3 mm joint-3 offset is still
    refused at angle_tolerance=0.2, and the 0.081 m flange is not taken for d_wf = 0."""
    urdf = _shift_joint_origin(iiwa_text(), "lbr_iiwa_joint_3", "0.0003 0 0")
    with pytest.raises(NotSRSError, match=r"shoulder axes 1-3 .* \(tolerance 1e-05\)"):
        srsik.from_urdf(urdf, BASE, TIP, angle_tolerance=0.2)
    arm = srsik.from_urdf(IIWA_URDF, BASE, TIP, angle_tolerance=0.2, velocity_limits=KUKA_RATES)
    assert arm.d_wf == pytest.approx(0.081)
    tilted = iiwa_text().replace(
        '<origin rpy="1.57079632679 0 0" xyz="0 0 0.2155"/>',
        '<origin rpy="1.58079632679 0 0" xyz="0 0 0.2155"/>',
    )  # joint 4 tilted by 0.01 rad
    with pytest.raises(NotSRSError, match=r"fails by 0\.01 rad .*angle_tolerance="):
        srsik.from_urdf(tilted, BASE, TIP, length_tolerance=0.01)


def test_the_single_tolerance_is_a_deprecated_alias():
    with pytest.warns(DeprecationWarning, match="length_tolerance= .* angle_tolerance=") as w:
        arm = srsik.from_urdf(IIWA_URDF, BASE, TIP, tolerance=1e-6, velocity_limits=KUKA_RATES)
    assert w[0].filename == __file__
    assert arm == srsik.from_urdf(IIWA_URDF, BASE, TIP, velocity_limits=KUKA_RATES)


def test_placeholder_velocity_limits_are_named_and_can_be_replaced():
    with pytest.warns(PlaceholderVelocityWarning, match="lbr_iiwa_joint_4: 10") as record:
        arm = srsik.from_urdf(IIWA_URDF, BASE, TIP)
    (report,) = record
    assert report.message.velocities == (10.0,) * 7
    assert report.filename == __file__
    assert report.message.joints[0] == "lbr_iiwa_joint_1"
    assert "velocity_limits=" in str(report.message)
    assert arm.velocity_limits == (10.0,) * 7  # kept as written, not guessed
    replaced = srsik.from_urdf(IIWA_URDF, BASE, TIP, velocity_limits=KUKA_RATES)
    assert replaced.velocity_limits == KUKA_RATES
    assert dataclasses.replace(arm, velocity_limits=KUKA_RATES) == replaced
    assert np.array_equal(replaced.max_joint_rates, np.array(KUKA_RATES))
    # Seven equal, plausible rates are also flagged; differing plausible ones are not.
    equal = re.sub(r'velocity="10"', 'velocity="1.5"', iiwa_text())
    with pytest.warns(PlaceholderVelocityWarning, match="all seven equal"):
        srsik.from_urdf(equal, BASE, TIP)
    for bad in ((1.0,) * 6, (1.0,) * 6 + (0.0,), (1.0,) * 6 + (math.nan,), "fast", [True] * 7):
        with pytest.raises(InvalidParameterError, match="velocity_limits"):
            srsik.from_urdf(IIWA_URDF, BASE, TIP, velocity_limits=bad)


# ------------------------------------------------------------- malformed descriptions
def _chain_urdf(joints: str, links: int = 8, extra_links: str = "") -> str:
    names = "".join(f'<link name="l{i}"/>' for i in range(links)) + extra_links
    return f'<robot name="r">{names}{joints}</robot>'


def _revolute(name: str, parent: str, child: str, axis: str = "0 0 1", more: str = "") -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="{axis}"/>'
        f'<limit lower="-1" upper="1" effort="1" velocity="1"/>{more}</joint>'
    )


def test_a_link_with_two_parent_joints_is_refused():
    urdf = _chain_urdf(
        _revolute("j1", "l0", "l1") + _revolute("j2", "l1", "l2") + _revolute("j3", "l0", "l2")
    )
    with pytest.raises(RobotDescriptionError, match="'l2' is the child of two joints"):
        srsik.from_urdf(urdf, "l0", "l2")


def test_a_loop_of_joints_is_refused():
    """l1 -> l2 -> l3 -> l1: walking up from l3 never reaches the base (no link is the child
    of two joints, so only the walk can find it)."""
    urdf = _chain_urdf(
        _revolute("a", "l1", "l2") + _revolute("b", "l2", "l3") + _revolute("c", "l3", "l1")
    )
    with pytest.raises(RobotDescriptionError, match="form a loop through link") as info:
        srsik.from_urdf(urdf, "l0", "l3")
    copy = pickle.loads(pickle.dumps(info.value))  # raised in worker processes too
    assert type(copy) is RobotDescriptionError and str(copy) == str(info.value)


def test_a_mimic_joint_in_the_chain_is_refused():
    text = iiwa_text()
    start = text.index('<joint name="lbr_iiwa_joint_6"')
    end = text.index("</joint>", start)
    urdf = text[:end] + '<mimic joint="lbr_iiwa_joint_5" multiplier="1"/>' + text[end:]
    with pytest.raises(RobotDescriptionError, match="'lbr_iiwa_joint_6' mimics joint"):
        srsik.from_urdf(urdf, BASE, TIP, velocity_limits=KUKA_RATES)


def _joint_4(text: str, old: str, new: str) -> str:
    start = text.index('<joint name="lbr_iiwa_joint_4"')
    end = text.index("</joint>", start)
    block = text[start:end]
    assert old in block
    return text[:start] + block.replace(old, new, 1) + text[end:]


@pytest.mark.parametrize(
    "change, fragment",
    [
        (('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'), "not a finite non-zero 3-vector"),
        (('<axis xyz="0 0 1"/>', '<axis xyz="nan 0 1"/>'), "not a finite non-zero 3-vector"),
        (('<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>'), "not a finite non-zero 3-vector"),
        (('<axis xyz="0 0 1"/>', '<axis xyz="inf 0 1"/>'), "not a finite non-zero 3-vector"),
        (('xyz="0 0 0.2155"', 'xyz="0 nan 0.2155"'), "origin is not a finite"),
        (('xyz="0 0 0.2155"', 'xyz="0 0 abc"'), "not a readable URDF"),
        (('lower="-2.09439510239"', 'lower="nan"'), "lower=nan.* is not a finite number"),
        (('lower="-2.09439510239"', 'lower="3"'), "lower=3.0 >= upper"),
        (('velocity="10"', 'velocity="-1"'), "velocity limit -1.0 is negative"),
        (('velocity="10"', 'velocity="fast"'), "not a readable URDF"),
        (('type="revolute"', 'type="prismatic"'), "'prismatic' is not revolute or fixed"),
        (('type="revolute"', 'type="floating"'), "'floating' is not revolute or fixed"),
        (('<parent link="lbr_iiwa_link_3"/>', ""), "not a readable URDF|without a parent"),
    ],
)
def test_malformed_joints_are_refused(change, fragment):
    urdf = _joint_4(iiwa_text(), *change)
    with pytest.raises(RobotDescriptionError, match=fragment) as info:
        srsik.from_urdf(urdf, BASE, TIP, velocity_limits=KUKA_RATES)
    assert info.value.parameter == "source"


@pytest.mark.parametrize(
    "source, fragment",
    [
        ("", "no such URDF file"),
        ("<robot", "not well-formed XML"),
        ("<robot name='x'><link name='a'/>", "not well-formed XML"),
        ("<notrobot/>", "its root element is <notrobot>, not <robot>"),
        ("<robot/>", "not a readable URDF"),
        ("  \n<robot name='x'><link name='a'/><joint/></robot>", "not a readable URDF"),
        ("<?xml version='1.0'?><robot name='x'>&bogus;</robot>", "not well-formed XML"),
        (42, "must be a URDF file path or the URDF XML text"),
        (None, "must be a URDF file path or the URDF XML text"),
        (b"<robot/>", "must be a URDF file path or the URDF XML text"),
    ],
)
def test_unreadable_sources_are_refused(source, fragment):
    with pytest.raises(RobotDescriptionError, match=fragment):
        srsik.from_urdf(source, "a", "b")


def test_an_unexpanded_xacro_file_is_refused_with_a_hint():
    assert 'xmlns:xacro="http://www.ros.org/wiki/xacro"' in iiwa_text()
    xacro = iiwa_text().replace('velocity="10"', 'velocity="${rate}"', 1)
    xacro = xacro.replace("</robot>", '<xacro:property name="rate" value="1.0"/></robot>')
    with pytest.raises(RobotDescriptionError, match="a xacro file must be expanded first"):
        srsik.from_urdf(xacro, BASE, TIP)


def test_a_missing_file_and_a_path_containing_robot_are_paths(tmp_path):
    with pytest.raises(RobotDescriptionError, match="no such URDF file") as info:
        srsik.from_urdf(tmp_path / "missing.urdf", BASE, TIP)
    assert info.value.value == str(tmp_path / "missing.urdf")
    odd = tmp_path / "<robot> copy.urdf"  # a file name holding "<robot" is still a path
    with pytest.raises(RobotDescriptionError, match="no such URDF file"):
        srsik.from_urdf(str(odd), BASE, TIP)
    odd.write_text(iiwa_text())
    arm = srsik.from_urdf(str(odd), BASE, TIP, velocity_limits=KUKA_RATES)
    assert arm.d_se == pytest.approx(0.42)
    with pytest.raises(RobotDescriptionError, match="no such URDF file"):
        srsik.from_urdf(str(tmp_path), BASE, TIP)  # a directory


@pytest.mark.parametrize(
    "base, tip, error, fragment",
    [
        ("no_such_link", TIP, InvalidParameterError, "base_link='no_such_link': not a link"),
        (BASE, None, InvalidParameterError, "tip_link=None: must be a link name"),
        (3, TIP, InvalidParameterError, "base_link=3: must be a link name"),
        (TIP, BASE, InvalidParameterError, "no chain of joints"),
        (BASE, BASE, InvalidParameterError, "holds 0 revolute joints"),
    ],
)
def test_wrong_link_names_are_refused(base, tip, error, fragment):
    with pytest.raises(error, match=fragment):
        srsik.from_urdf(IIWA_URDF, base, tip, velocity_limits=KUKA_RATES)


def test_fuzzed_urdfs_raise_only_srsik_errors():
    """Random single-character edits of the iiwa URDF: each import either succeeds (possibly
    with a warning) or raises an SrsikError, never a KeyError/TypeError/LinAlgError."""
    text = iiwa_text()
    start = text.index('<joint name="lbr_iiwa_joint_1"')
    rng = np.random.default_rng(11)
    alphabet = list('0123456789.-e "<>/=nax') + ["nan", "inf", "", "1e309"]
    outcomes = {"ok": 0, "refused": 0}
    for _ in range(120):
        spot = int(rng.integers(start, len(text)))
        edited = text[:spot] + str(rng.choice(alphabet)) + text[spot + 1 :]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                srsik.from_urdf(edited, BASE, TIP, velocity_limits=KUKA_RATES)
                outcomes["ok"] += 1
            except SrsikError:
                outcomes["refused"] += 1
    assert outcomes["refused"] > 10 and outcomes["ok"] > 10


# ------------------------------------------------------------------- LBR Med presets
# Joint origins (xyz, m; all rpy 0), axes and velocity limits (deg/s) of lbr-stack's
# lbr_description med7/med14 xacro descriptions and joint_limits.yaml (Apache-2.0),
# transcribed as numbers; the last entry is the fixed joint to link_ee.
LBR_MED = {
    "med7": (
        [
            ("0 0 0.1475", "0 0 1", 98),
            ("0 -0.0105 0.1925", "0 1 0", 98),
            ("0 0.0105 0.2075", "0 0 1", 100),
            ("0 0.0105 0.1925", "0 -1 0", 130),
            ("0 -0.0105 0.2075", "0 0 1", 140),
            ("0 -0.0707 0.1925", "0 1 0", 180),
            ("0 0.0707 0.091", "0 0 1", 180),
        ],
        "0 0 0.035",
    ),
    "med14": (
        [
            ("0 0 0.147", "0 0 1", 85),
            ("0 -0.01 0.2125", "0 1 0", 85),
            ("0 0.01 0.228", "0 0 1", 100),
            ("0 0.0105 0.192", "0 -1 0", 75),
            ("0 -0.0105 0.2075", "0 0 1", 130),
            ("0 -0.0707 0.1925", "0 1 0", 135),
            ("0 0.0707 0.091", "0 0 1", 135),
        ],
        "0 0 0.035",
    ),
}


def _lbr_med_urdf(key: str) -> str:
    joints, flange = LBR_MED[key]
    links = "".join(f'<link name="link_{i}"/>' for i in range(8)) + '<link name="link_ee"/>'
    body = "".join(
        f'<joint name="A{i + 1}" type="revolute"><parent link="link_{i}"/>'
        f'<child link="link_{i + 1}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
        f'<limit lower="-2.9" upper="2.9" effort="200" velocity="{math.radians(rate)!r}"/>'
        "</joint>"
        for i, (xyz, axis, rate) in enumerate(joints)
    )
    body += (
        '<joint name="joint_ee" type="fixed"><parent link="link_7"/><child link="link_ee"/>'
        f'<origin xyz="{flange}" rpy="0 0 0"/></joint>'
    )
    return f'<robot name="{key}">{links}{body}</robot>'


@pytest.mark.parametrize(
    "key, preset, base_offset",
    [
        ("med7", srsik.SRSArm.kuka_med7(), 0.0),
        # The description puts A2 0.5 mm lower than the iiwa 14 figure the preset uses.
        ("med14", srsik.SRSArm.kuka_med14(), -0.0005),
    ],
)
def test_the_lbr_med_presets_agree_with_lbr_stacks_descriptions(key, preset, base_offset):
    urdf = _lbr_med_urdf(key)
    model = pin.buildModelFromXML(urdf)
    data, frame = model.createData(), model.getFrameId("link_ee")
    for q in random_angles(preset, 50, seed=7):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pose = preset.fk(q)
        expected = data.oMf[frame].translation - np.array([0.0, 0.0, base_offset])
        assert np.abs(pose[:3, 3] - expected).max() < 1e-12
        assert np.abs(pose[:3, :3] - data.oMf[frame].rotation).max() < 1e-12
    imported = srsik.from_urdf(urdf, "link_0", "link_ee")
    assert imported.velocity_limits == pytest.approx(preset.velocity_limits, rel=1e-12)
    assert imported.joint_signs == preset.joint_signs


# Kinova Gen3 7-DOF: joint origins (xyz m, roll rad; pitch and yaw are round-off there),
# limits and velocities of Kinovarobotics ros2_kortex ``gen3_macro.xacro`` (BSD-3-Clause),
# transcribed as numbers; its continuous joints are written here with +-pi limits, so that
# Pinocchio reads them with one coordinate. Not S-R-S: the shoulder axes miss by 1.2 cm.
KINOVA_GEN3 = [
    ("0 0 0.15643", "3.1416", "-3.14159 3.14159", 1.3963),
    ("0 0.005375 -0.12838", "1.5708", "-1.4 1.4", 1.3963),
    ("0 -0.21038 -0.006375", "-1.5708", "-3.14159 3.14159", 1.3963),
    ("0 0.006375 -0.21038", "1.5708", "-2.66 2.66", 1.3963),
    ("0 -0.20843 -0.006375", "-1.5708", "-3.14159 3.14159", 1.2218),
    ("0 0.00017505 -0.10593", "1.5708", "-2.23 2.23", 1.2218),
    ("0 -0.10593 -0.00017505", "-1.5708", "-3.14159 3.14159", 1.2218),
]


def _kinova_gen3_urdf() -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(8)) + '<link name="end_effector"/>'
    body = ""
    for i, (xyz, roll, limits, rate) in enumerate(KINOVA_GEN3):
        lower, upper = limits.split()
        body += (
            f'<joint name="joint_{i + 1}" type="revolute"><parent link="l{i}"/>'
            f'<child link="l{i + 1}"/><origin xyz="{xyz}" rpy="{roll} 0 0"/><axis xyz="0 0 1"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="1" velocity="{rate}"/></joint>'
        )
    body += (
        '<joint name="ee" type="fixed"><parent link="l7"/><child link="end_effector"/>'
        '<origin xyz="0 0 -0.061525" rpy="3.14159265358979 0 0"/><axis xyz="0 0 0"/></joint>'
    )
    return f'<robot name="gen3">{links}{body}</robot>'


def test_a_large_tolerance_on_the_kinova_gen3_reports_its_centimetres():
    urdf = _kinova_gen3_urdf()
    with pytest.raises(NotSRSError, match="shoulder axes 1-3 meet in one point fails by 0.0118 m"):
        srsik.from_urdf(urdf, "l0", "end_effector", length_tolerance=0.01, angle_tolerance=0.06)
    with pytest.warns(IdealisationWarning) as record:
        arm = srsik.from_urdf(
            urdf, "l0", "end_effector", length_tolerance=0.06, angle_tolerance=0.06
        )
    (report,) = record
    position, orientation = pinocchio_differences(
        arm, urdf, "end_effector", random_angles(arm, 400, seed=8)
    )
    assert 0.015 < position < 0.035  # centimetres, where the tolerance read as "small"
    assert report.message.position_error == pytest.approx(position, rel=0.2)
    assert report.message.position_error > 0.02
