"""URDF export (``srsik.to_urdf``): read back by srsik and by Pinocchio, it is the
same arm.

The exported chain must reproduce ``arm.fk`` (flange pose, world frame) and ``arm.jacobian``
(6x7, rows [v; omega] of the flange origin, world frame) for the arm's own joint angles: the
joint signs and offsets, the base pose and the tip rotation all go into the URDF.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import GEOMETRIES, MAPPED, _rigid, random_configurations
from srsik.exceptions import InvalidParameterError
from srsik.model.urdf_export import rpy, to_urdf

TOL = 1e-12

ARMS = {
    "paper": srsik.SRSArm.paper(),
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    "iiwa7": srsik.SRSArm.kuka_iiwa7(),
    "lwr4": srsik.SRSArm.kuka_lwr4(),
    "offset": GEOMETRIES["offset"],
    "mapped": MAPPED,
    # Base and tip rotations at pitch +-pi/2, where roll and yaw are not separately defined.
    "gimbal": srsik.SRSArm(
        d_bs=0.2,
        d_se=0.4,
        d_ew=0.3,
        d_wf=0.1,
        joint_offsets=(0.0, 0.3, -1.0, 0.2, 2.0, -0.4, 0.5),
        base_pose=_rigid(math.pi / 2, [0, 1, 0], [0.1, 0.2, 0.3]) @ _rigid(0.3, [0, 0, 1], [0] * 3),
        tip_rotation=_rigid(-math.pi / 2 + 1e-9, [0, 1, 0], [0] * 3)[:3, :3]
        @ _rigid(1.0, [1, 0, 0], [0] * 3)[:3, :3],
    ),
}


def _max_error(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


@pytest.fixture(params=list(ARMS), ids=list(ARMS))
def arm(request: pytest.FixtureRequest) -> srsik.SRSArm:
    return ARMS[request.param]


def test_from_urdf_reads_back_the_same_kinematics(arm):
    pytest.importorskip("yourdfpy")
    back = srsik.from_urdf(to_urdf(arm), "base_link", "flange")
    for q in random_configurations(64, seed=11):
        assert _max_error(back.fk(q), arm.fk(q)) < TOL, q
        assert _max_error(back.jacobian(q), arm.jacobian(q)) < TOL, q
    assert back.name == arm.name
    assert srsik.to_urdf is to_urdf


def test_limits_survive_the_round_trip(arm):
    pytest.importorskip("yourdfpy")
    back = srsik.from_urdf(to_urdf(arm), "base_link", "flange")
    if arm.position_limits is None:
        assert back.position_limits is None  # continuous joints
    else:
        assert np.array_equal(np.array(back.position_limits), np.array(arm.position_limits))
    if arm.velocity_limits is None:
        assert back.velocity_limits is None
    else:
        assert back.velocity_limits == arm.velocity_limits


def test_pinocchio_sees_the_same_flange_pose_and_jacobian(arm):
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(to_urdf(arm, unlimited_range=2 * math.pi))
    assert (model.nq, model.nv) == (7, 7)
    data, frame = model.createData(), model.getFrameId("flange", pin.FrameType.BODY)
    for q in random_configurations(64, seed=12):
        pin.framesForwardKinematics(model, data, q)
        placement = data.oMf[frame]
        pose = arm.fk(q)
        assert _max_error(pose[:3, 3], placement.translation) < TOL, q
        assert _max_error(pose[:3, :3], placement.rotation) < TOL, q
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        assert _max_error(arm.jacobian(q), jacobian) < TOL, q
    if arm.position_limits is not None:
        assert np.array_equal(model.lowerPositionLimit, arm.lower_limits)
        assert np.array_equal(model.upperPositionLimit, arm.upper_limits)
    if arm.velocity_limits is not None:
        assert np.array_equal(model.velocityLimit, arm.max_joint_rates)


def test_pinocchio_reads_the_continuous_joints_of_an_arm_without_limits():
    """The default export of an unlimited arm: Pinocchio's (cos, sin) per continuous joint."""
    pin = pytest.importorskip("pinocchio")
    arm = MAPPED
    model = pin.buildModelFromXML(to_urdf(arm))
    assert (model.nq, model.nv) == (14, 7)
    data, frame = model.createData(), model.getFrameId("flange", pin.FrameType.BODY)
    for q in random_configurations(16, seed=13):
        cos_sin = np.column_stack([np.cos(q), np.sin(q)]).ravel()
        pin.framesForwardKinematics(model, data, cos_sin)
        assert _max_error(arm.fk(q), data.oMf[frame].homogeneous) < TOL, q
        jacobian = pin.computeFrameJacobian(model, data, cos_sin, frame, pin.LOCAL_WORLD_ALIGNED)
        assert _max_error(arm.jacobian(q), jacobian) < TOL, q


def test_the_preset_export_names_joints_in_order_with_the_iiwa_signs():
    text = to_urdf(srsik.SRSArm.kuka_iiwa14())
    names = [f'<joint name="joint{i}" type="revolute">' for i in range(1, 8)]
    positions = [text.index(name) for name in names]
    assert positions == sorted(positions)
    axes = [line.strip() for line in text.splitlines() if line.strip().startswith("<axis")]
    assert axes[3] == '<axis xyz="0.0 -1.0 0.0"/>'  # joint 4 turns against the model's y
    assert "<mesh" not in text and "<inertial" not in text


def test_unlimited_joints_are_continuous_unless_a_range_is_given():
    arm = srsik.SRSArm.paper()
    assert to_urdf(arm).count('type="continuous"') == 7
    bounded = to_urdf(arm, unlimited_range=4.0)
    assert 'type="continuous"' not in bounded and bounded.count('lower="-4.0" upper="4.0"') == 7


def test_a_one_sided_limit_needs_a_range():
    limits = ((-1.0, math.inf),) + ((-2.0, 2.0),) * 6
    arm = srsik.SRSArm(position_limits=limits)
    with pytest.raises(InvalidParameterError, match="one-sided"):
        to_urdf(arm)
    assert 'lower="-1.0" upper="3.0"' in to_urdf(arm, unlimited_range=3.0)
    with pytest.raises(InvalidParameterError, match="unlimited_range"):
        to_urdf(arm, unlimited_range=-1.0)
    with pytest.raises(InvalidParameterError, match="unlimited_range"):
        to_urdf(arm, unlimited_range=True)
    above = srsik.SRSArm(position_limits=((1.0, math.inf),) + limits[1:])
    with pytest.raises(InvalidParameterError, match="reach past joint1's one-sided limit"):
        to_urdf(above, unlimited_range=0.5)  # would write lower 1.0 > upper 0.5


def test_names_are_escaped():
    pytest.importorskip("yourdfpy")
    arm = srsik.SRSArm(name='arm "A" & <B>')
    back = srsik.from_urdf(
        to_urdf(arm, base_link="world_link", tip_link="tool"), "world_link", "tool"
    )
    assert back.name == 'arm "A" & <B>'


def test_rpy_reproduces_rotations_near_gimbal_lock():
    from srsik.model.rotations import exp_so3, rot_y, rot_z

    def rot_x(angle: float) -> np.ndarray:
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])

    rng = np.random.default_rng(0)
    for k in range(400):
        if k % 2:
            rotation = exp_so3(rng.normal(size=3))
        else:  # pitch within 1e-15 ... 1 rad of +-pi/2
            pitch = math.copysign(math.pi / 2 - 10.0 ** -rng.uniform(0, 15), rng.normal())
            rotation = rot_z(rng.uniform(-3, 3)) @ rot_y(pitch) @ rot_x(rng.uniform(-3, 3))
        roll, pitch, yaw = rpy(rotation)
        assert _max_error(rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), rotation) < 4e-15
