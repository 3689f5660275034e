"""SRSArm: eq. (1), forward kinematics, Jacobians against finite differences, validation."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import srsik
from conftest import MAPPED, PLAIN, angular_velocity_fd, random_configurations
from srsik.exceptions import InvalidParameterError


def wrist_center_eq1(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    """Eq. (1) of the paper, typed in from the transcript, plus the base-shoulder offset."""
    s1, s2, s3, s4 = np.sin(q[:4])
    c1, c2, c3, c4 = np.cos(q[:4])
    d3, d5 = arm.d_se, arm.d_ew
    c = (d3 + d5 * c4) * s2 + d5 * c2 * c3 * s4
    return np.array(
        [
            c1 * c - d5 * s1 * s3 * s4,
            s1 * c + d5 * c1 * s3 * s4,
            (d3 + d5 * c4) * c2 - d5 * s2 * c3 * s4 + arm.d_bs,
        ]
    )


@pytest.mark.parametrize("q", random_configurations(50, seed=1))
def test_wrist_center_equals_eq1(arm, q):
    assert np.allclose(arm.wrist_center(q), wrist_center_eq1(arm, q), atol=1e-14)
    assert np.allclose(arm.wrist_center(q[:4]), wrist_center_eq1(arm, q), atol=1e-14)


def test_fk_at_zero_is_stretched_along_z(arm):
    pose = arm.fk(np.zeros(7))
    assert np.allclose(pose[:3, :3], np.eye(3))
    assert np.allclose(pose[:3, 3], [0, 0, arm.d_bs + arm.d_se + arm.d_ew + arm.d_wf])
    assert np.array_equal(pose[3], [0, 0, 0, 1])


@pytest.mark.parametrize("q", random_configurations(20, seed=2))
def test_link_lengths_are_respected(arm, q):
    elbow, wrist, flange = arm.elbow(q), arm.wrist_center(q), arm.fk(q)[:3, 3]
    assert np.isclose(np.linalg.norm(elbow - arm.shoulder), arm.d_se)
    assert np.isclose(np.linalg.norm(wrist - elbow), arm.d_ew)
    assert np.isclose(np.linalg.norm(flange - wrist), arm.d_wf)
    assert np.isclose(np.linalg.norm(wrist - arm.shoulder), arm.shoulder_wrist_distance(q[3]))
    rotation = arm.fk(q)[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-14)
    assert np.isclose(np.linalg.det(rotation), 1.0)


@pytest.mark.parametrize("q", random_configurations(30, seed=3))
def test_jacobian_matches_central_differences(arm, q):
    h = 1e-6
    jac = arm.jacobian(q)
    for i in range(7):
        e = np.zeros(7)
        e[i] = 1.0
        linear = (arm.fk(q + h * e)[:3, 3] - arm.fk(q - h * e)[:3, 3]) / (2 * h)
        angular = angular_velocity_fd(lambda x: arm.fk(x)[:3, :3], q, e, h)
        assert np.allclose(jac[:3, i], linear, atol=1e-8), f"linear column {i + 1}"
        assert np.allclose(jac[3:, i], angular, atol=1e-8), f"angular column {i + 1}"


@pytest.mark.parametrize("q", random_configurations(30, seed=4))
def test_position_jacobian_matches_central_differences(arm, q):
    h = 1e-6
    jac = arm.position_jacobian(q)
    assert jac.shape == (3, 4)
    for i in range(4):
        e = np.zeros(7)
        e[i] = h
        column = (arm.wrist_center(q + e) - arm.wrist_center(q - e)) / (2 * h)
        assert np.allclose(jac[:, i], column, atol=1e-8)


def test_paper_geometry():
    arm = srsik.SRSArm.paper()
    assert (arm.d_bs, arm.d_se, arm.d_ew, arm.d_wf) == (0.0, 0.45, 0.5, 0.08)
    assert arm == srsik.SRSArm()
    assert arm.outer_reach == pytest.approx(0.95)
    assert arm.inner_reach == pytest.approx(0.05)


def test_arm_is_immutable_and_hashable():
    arm = srsik.SRSArm.paper()
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.d_se = 1.0  # type: ignore[misc]
    assert hash(arm) == hash(srsik.SRSArm(0, 0.45, 0.5, 0.08))


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"d_se": 0.0}, "d_se=0.0: must be > 0 m"),
        ({"d_ew": -0.1}, "d_ew=-0.1: must be > 0 m"),
        ({"d_wf": float("nan")}, "must be finite"),
        ({"d_se": float("inf")}, "must be finite"),
        ({"d_bs": -0.2}, "d_bs=-0.2: must be >= 0 m"),
        ({"d_se": "0.4"}, "real number of metres"),
        ({"d_ew": True}, "real number of metres"),
    ],
)
def test_bad_lengths_are_refused(kwargs, fragment):
    with pytest.raises(InvalidParameterError, match=fragment):
        srsik.SRSArm(**kwargs)


def test_zero_base_offset_is_allowed():
    assert srsik.SRSArm(d_bs=0).d_bs == 0.0


# ------------------------------------------------------------------ the robot convention
@pytest.mark.parametrize("q", random_configurations(30, seed=7))
def test_mapped_arm_jacobians_match_central_differences(q):
    arm, h = MAPPED, 1e-6
    jac, position_jac = arm.jacobian(q), arm.position_jacobian(q)
    for i in range(7):
        e = np.zeros(7)
        e[i] = 1.0
        linear = (arm.fk(q + h * e)[:3, 3] - arm.fk(q - h * e)[:3, 3]) / (2 * h)
        angular = angular_velocity_fd(lambda x: arm.fk(x)[:3, :3], q, e, h)
        assert np.allclose(jac[:3, i], linear, atol=1e-8)
        assert np.allclose(jac[3:, i], angular, atol=1e-8)
        if i < 4:
            wrist = (arm.wrist_center(q + h * e) - arm.wrist_center(q - h * e)) / (2 * h)
            assert np.allclose(position_jac[:, i], wrist, atol=1e-8)


@pytest.mark.parametrize("q", random_configurations(20, seed=8))
def test_mapped_arm_is_the_plain_model_moved(q):
    """FK = base_pose . model FK(signs q + offsets) . tip_rotation; points likewise."""
    model_q = np.array(MAPPED.joint_signs) * q + np.array(MAPPED.joint_offsets)
    base, tip = np.array(MAPPED.base_pose), np.array(MAPPED.tip_rotation)
    expected = base @ PLAIN.fk(model_q)
    expected[:3, :3] = expected[:3, :3] @ tip
    assert np.allclose(MAPPED.fk(q), expected, atol=1e-14)
    assert np.allclose(
        MAPPED.wrist_center(q), base[:3, :3] @ PLAIN.wrist_center(model_q) + base[:3, 3]
    )
    assert np.allclose(MAPPED.elbow(q), base[:3, :3] @ PLAIN.elbow(model_q) + base[:3, 3])
    assert np.allclose(MAPPED.wrist_center_from_flange(MAPPED.fk(q)), MAPPED.wrist_center(q))
    assert np.allclose(MAPPED.shoulder, base[:3, :3] @ PLAIN.shoulder + base[:3, 3])
    assert srsik.singularity_measures(MAPPED, q) == srsik.singularity_measures(PLAIN, model_q)


def test_default_convention_is_skipped_entirely():
    """Bit-for-bit: with the defaults no arithmetic is applied (even -0.0 stays -0.0)."""
    arm = srsik.SRSArm.paper()
    q = np.array([-0.0, 0.1, 0.2, -0.0, 0.3, 0.4, 0.5])
    assert arm.to_model(q) is q
    assert arm.rates_from_model(q) is q
    twist = np.arange(6.0)
    assert arm.vector_to_model(twist) is twist and arm.vector_from_model(twist) is twist


@pytest.mark.parametrize("q", random_configurations(20, seed=9))
def test_solver_on_a_mapped_arm(q):
    """The contract holds in the robot's convention and world frame, and the joint rates are
    the plain model's, mapped."""
    twist = np.array([0.1, -0.3, 0.2, 0.05, 0.2, -0.1])
    solution = srsik.SingularityConsistentSolver(MAPPED).solve(q, twist)
    if solution.exact:
        residual = MAPPED.jacobian(q) @ solution.qdot - solution.scale * twist
        assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(twist)
    model_q = np.array(MAPPED.joint_signs) * q + np.array(MAPPED.joint_offsets)
    rotation = np.array(MAPPED.base_pose)[:3, :3]
    model_twist = np.r_[rotation.T @ twist[:3], rotation.T @ twist[3:]]
    plain = srsik.SingularityConsistentSolver(PLAIN).solve(model_q, model_twist)
    assert np.allclose(solution.qdot, np.array(MAPPED.joint_signs) * plain.qdot, atol=1e-12)
    assert solution.scale == plain.scale


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"joint_signs": (1, 1, 1, 2, 1, 1, 1)}, "joint_signs"),
        ({"joint_signs": (1, 1, 1)}, "one entry per joint"),
        ({"joint_offsets": (0.0,) * 6}, "one entry per joint"),
        ({"position_limits": [(0.0, -1.0)] * 7}, "lower < upper"),
        ({"velocity_limits": (1.0,) * 6 + (-1.0,)}, "velocity_limits"),
        ({"base_pose": np.diag([1.0, 1.0, -1.0, 1.0])}, "rotation"),
        ({"base_pose": np.ones((3, 3))}, "(4, 4)"),
        ({"tip_rotation": 2 * np.eye(3)}, "rotation"),
    ],
)
def test_bad_robot_conventions_are_refused(kwargs, fragment):
    with pytest.raises(InvalidParameterError, match=re.escape(fragment)):
        srsik.SRSArm(**kwargs)


@pytest.mark.parametrize(
    "preset, flange_height",
    [
        (srsik.SRSArm.kuka_iiwa14, 1.306),  # KUKA Fig. 4-4: 1306 mm to the flange, stretched
        (srsik.SRSArm.kuka_iiwa7, 1.266),  # KUKA Fig. 4-1: 1266 mm
        (srsik.SRSArm.kuka_lwr4, 1.1785),
    ],
)
def test_presets(preset, flange_height):
    arm = preset()
    assert arm.fk(np.zeros(7))[:3, 3] == pytest.approx([0.0, 0.0, flange_height])
    assert len(arm.position_limits) == 7 and len(arm.velocity_limits) == 7
    assert np.all(arm.max_joint_rates > 1.0) and np.all(arm.upper_limits > 1.5)
    assert preset(base_pose=np.eye(4)).name == arm.name


@pytest.mark.parametrize(
    "arm", [PLAIN, MAPPED, srsik.SRSArm.kuka_iiwa14()], ids=["plain", "mapped", "iiwa14"]
)
def test_batch_kinematics_equal_the_per_configuration_methods(arm):
    """fk/jacobian/position_jacobian/wrist_center_batch: row i is the single-configuration
    method's result."""
    q = random_configurations(40, seed=5)
    poses, jacobians = arm.fk_batch(q), arm.jacobian_batch(q)
    centres, centres_of_four = arm.wrist_center_batch(q), arm.wrist_center_batch(q[:, :4])
    wrist_jacobians = arm.position_jacobian_batch(q)
    assert np.array_equal(arm.position_jacobian_batch(q[:, :4]), wrist_jacobians)
    assert poses.shape == (40, 4, 4) and jacobians.shape == (40, 6, 7) and centres.shape == (40, 3)
    for i, row in enumerate(q):
        assert np.allclose(poses[i], arm.fk(row), rtol=0, atol=1e-15)
        assert np.allclose(jacobians[i], arm.jacobian(row), rtol=0, atol=1e-15)
        assert np.allclose(centres[i], arm.wrist_center(row), rtol=0, atol=1e-15)
        assert np.allclose(centres_of_four[i], arm.wrist_center(row[:4]), rtol=0, atol=1e-15)
        assert np.allclose(wrist_jacobians[i], arm.position_jacobian(row), rtol=0, atol=1e-15)


def test_batch_kinematics_refuse_bad_rows():
    arm = PLAIN
    with pytest.raises(srsik.exceptions.ShapeError, match=r"\(N, 7\)"):
        arm.fk_batch(np.zeros(7))
    with pytest.raises(srsik.exceptions.ShapeError):
        arm.jacobian_batch(np.zeros((3, 4)))
    q = np.zeros((3, 7))
    q[2, 1] = np.nan
    with pytest.raises(srsik.exceptions.NonFiniteError, match=r"q\[2\]"):
        arm.wrist_center_batch(q)


@pytest.mark.parametrize(
    "arm", [PLAIN, MAPPED, srsik.SRSArm.kuka_iiwa14()], ids=["plain", "mapped", "iiwa14"]
)
def test_wrist_position_ik_puts_the_wrist_there_on_the_asked_branch(arm):
    for q in random_configurations(60, seed=8):
        point = arm.wrist_center(q)
        for elbow_sign in (1, -1):
            joints = arm.wrist_position_ik(point, elbow_sign)
            assert np.allclose(arm.wrist_center(joints), point, rtol=0, atol=1e-14)
            model = arm.to_model(np.concatenate([joints, np.zeros(3)]))
            assert arm.elbow_branch(joints) == elbow_sign
            # The branch is the robot's joint 4 bent from the stretched arm: joint_signs[3]
            # times the sign of the model's S4.
            assert arm.joint_signs[3] * np.sign(np.sin(model[3])) == elbow_sign
            assert model[2] == pytest.approx(0.0)
            try:
                turned = arm.wrist_position_ik(point, elbow_sign, q3=0.4)
            except InvalidParameterError:
                continue  # too close to the base axis for that q3
            assert np.allclose(arm.wrist_center(turned), point, rtol=0, atol=1e-14)


def test_wrist_position_ik_refuses_points_out_of_reach():
    arm = PLAIN
    with pytest.raises(InvalidParameterError, match="outside"):
        arm.wrist_position_ik(arm.shoulder + [arm.outer_reach * 1.01, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="elbow_sign"):
        arm.wrist_position_ik(arm.shoulder + [0.5, 0.0, 0.0], elbow_sign=0)
    with pytest.raises(InvalidParameterError, match="q3"):
        arm.wrist_position_ik(arm.shoulder + [0.0, 0.0, 0.5], q3=1.0)  # on the base axis
