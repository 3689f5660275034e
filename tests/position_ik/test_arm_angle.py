"""The arm angle and the configuration signs against the geometry they are defined by, and
their refusals where they are undefined."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, PLAIN, random_configurations
from srsik.exceptions import InvalidInputError
from srsik.position_ik import arm_angle, branch


def test_virtual_arm_with_joint_3_zero_is_the_reference_plane():
    """With model q3 = 0 the elbow is in the reference plane: psi is 0 when the elbow is on the
    +z side of the shoulder-wrist line, pi on the other (Shimizu et al.'s virtual arm)."""
    arm = PLAIN
    seen = set()
    for q in random_configurations(200, seed=21):
        q[2] = 0.0
        psi = arm_angle(arm, q)
        shoulder, elbow, wrist = arm.shoulder, arm.elbow(q), arm.wrist_center(q)
        axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        offset = (elbow - shoulder) - ((elbow - shoulder) @ axis) * axis  # elbow off the line
        up = offset[2] > 0.0
        assert math.isclose(abs(psi), 0.0 if up else math.pi, abs_tol=1e-9)
        seen.add(up)
    assert seen == {True, False}


def test_sign_convention_right_handed_about_shoulder_to_wrist():
    """The elbow's offset from the shoulder-wrist line is cos psi v + sin psi (u x v), u the
    shoulder-wrist direction and v the in-plane normal towards +z (measured from the FK)."""
    arm = PLAIN
    for q in random_configurations(100, seed=22):
        psi = arm_angle(arm, q)
        shoulder, elbow, wrist = arm.shoulder, arm.elbow(q), arm.wrist_center(q)
        u = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        v = np.array([0.0, 0.0, 1.0]) - u[2] * u
        v /= np.linalg.norm(v)
        offset = (elbow - shoulder) - ((elbow - shoulder) @ u) * u
        expected = math.cos(psi) * v + math.sin(psi) * np.cross(u, v)
        assert np.allclose(offset / np.linalg.norm(offset), expected, atol=1e-9)
        assert -math.pi < psi <= math.pi


def test_independent_of_the_joint_convention():
    """The same physical configuration of PLAIN and MAPPED (signs, offsets, base pose, tip)
    has the same arm angle and the same configuration signs up to the joint signs."""
    signs, offsets = np.array(MAPPED.joint_signs), np.array(MAPPED.joint_offsets)
    for model in random_configurations(50, seed=23):
        robot = signs * (model - offsets)
        assert math.isclose(arm_angle(MAPPED, robot), arm_angle(PLAIN, model), abs_tol=1e-12)
        mapped, plain = branch(MAPPED, robot), branch(PLAIN, model)
        assert mapped == tuple(s * p for s, p in zip(signs[[1, 3, 5]], plain, strict=True))


def test_branch_signs_and_elbow_branch():
    for arm in (srsik.SRSArm.kuka_iiwa14(), srsik.SRSArm.kuka_lwr4(), MAPPED):
        for q in random_configurations(100, seed=24):
            signs = branch(arm, q)
            assert signs[1] == arm.elbow_branch(q)
            model = np.array(arm.joint_signs) * q + np.array(arm.joint_offsets)
            assert signs[0] == arm.joint_signs[1] * np.sign(np.sin(model[1]))
            assert signs[2] == arm.joint_signs[5] * np.sign(np.sin(model[5]))
    iiwa = srsik.SRSArm.kuka_iiwa14()  # every preset: the signs of the robot's joints 2, 4, 6
    q = np.array([0.1, -0.5, 0.3, 1.0, -0.2, 0.7, 0.0])
    assert branch(iiwa, q) == (-1, 1, 1)


@pytest.mark.parametrize(
    "q, fragment",
    [
        ([0.3, 0.5, 0.4, 0.0, 0.1, 0.2, 0.3], "straight or folded"),  # stretched
        ([0.3, -0.4, 0.0, 0.8, 0.1, 0.2, 0.3], "joint-1 axis"),  # wrist above the shoulder
        ([0.3, 0.7, 0.0, math.pi, 0.1, 0.2, 0.3], "at the shoulder"),  # folded, d_se = d_ew
    ],
)
def test_arm_angle_undefined(q, fragment):
    arm = srsik.SRSArm(d_bs=0.3, d_se=0.4, d_ew=0.4, d_wf=0.1)
    with pytest.raises(InvalidInputError, match=fragment) as info:
        arm_angle(arm, q)
    assert info.value.argument == "q"


@pytest.mark.parametrize("joint, name", [(1, "shoulder"), (3, "elbow"), (5, "wrist")])
def test_branch_undefined(joint, name):
    q = np.array([0.1, 0.5, 0.3, 1.0, -0.2, 0.7, 0.0])
    q[joint] = 0.0
    with pytest.raises(InvalidInputError, match=f"the {name} sign is undefined"):
        branch(PLAIN, q)


@pytest.mark.parametrize("function", [arm_angle, branch])
@pytest.mark.parametrize("q", [np.zeros(6), [np.nan] * 7, ["a"] * 7, None])
def test_bad_q(function, q):
    with pytest.raises(InvalidInputError) as info:
        function(PLAIN, q)
    assert info.value.argument == "q"


@pytest.mark.parametrize("function", [arm_angle, branch])
def test_bad_arm(function):
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="arm"):
        function("iiwa", np.zeros(7))
