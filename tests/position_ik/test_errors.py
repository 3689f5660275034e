"""Refusals of ik, ik_all and feasible_arm_angles: each an SrsikError naming the argument,
with the reason for an unreachable pose."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, SrsikError, UnreachableError
from srsik.position_ik import arm_angle, feasible_arm_angles, ik, ik_all

ARM = srsik.SRSArm.paper()  # shoulder at the origin, d_se 0.45, d_ew 0.5, d_wf 0.08
Q = np.array([0.1, 0.5, 0.3, 1.0, -0.2, 0.7, 0.0])


def wrist_pose(x: float, y: float, z: float) -> np.ndarray:
    """A pose (rotation I) whose wrist centre is at (x, y, z)."""
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z + ARM.d_wf]
    return pose


UNREACHABLE = {
    "out_of_reach": wrist_pose(0.9, 0.0, 0.4),
    "inside_inner_boundary": wrist_pose(0.01, 0.02, 0.0),
    "elbow_straight": wrist_pose(0.95, 0.0, 0.0),  # exactly d_se + d_ew
    "reference_plane_undefined": wrist_pose(0.0, 0.0, 0.6),  # on the joint-1 axis
    "wrist_at_shoulder": wrist_pose(0.0, 0.0, 0.0),
}


@pytest.mark.parametrize("reason", list(UNREACHABLE))
def test_unreachable_poses(reason):
    pose = UNREACHABLE[reason]
    calls = (
        lambda: ik(ARM, pose, 0.3, (1, 1, 1)),
        lambda: ik_all(ARM, pose, 0.3),
        lambda: feasible_arm_angles(ARM, pose, (1, -1, 1)),
    )
    for call in calls:
        with pytest.raises(UnreachableError) as info:
            call()
        assert info.value.reason == reason
        assert info.value.argument == "pose"
        assert isinstance(info.value, SrsikError)
        assert dict(info.value.values)  # the figures behind it


def test_distances_in_the_message():
    with pytest.raises(UnreachableError, match=r"0\.98488578 m from the shoulder, beyond 0\.95 m"):
        ik(ARM, UNREACHABLE["out_of_reach"], 0.0, (1, 1, 1))


def test_shoulder_singular_arm_angle():
    """Model q2 = 0: at its arm angle the elbow is on the joint-1 axis and no shoulder sign is
    defined; ik refuses, ik_all leaves those branches out, the neighbours are fine."""
    q = np.array([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0])
    pose, psi = ARM.fk(q), arm_angle(ARM, q)
    with pytest.raises(UnreachableError) as info:
        ik(ARM, pose, psi, (1, 1, 1))
    assert (info.value.argument, info.value.reason) == ("branch", "shoulder_singular")
    assert ik_all(ARM, pose, psi) == []
    assert len(ik_all(ARM, pose, psi + 1e-3)) == 8


def test_pickles():
    error = UnreachableError("pose", "out_of_reach", "far", (("r", 2.0),))
    copy = pickle.loads(pickle.dumps(error))
    assert (copy.argument, copy.reason, copy.values, str(copy)) == (
        error.argument,
        error.reason,
        error.values,
        str(error),
    )


@pytest.mark.parametrize(
    "signs", [(1, 1), (0, 1, 1), (True, 1, 1), (1.0, 1, 1), "abc", None, (1, 1, 2), 1]
)
def test_bad_branch(signs):
    pose = ARM.fk(Q)
    for call in (lambda: ik(ARM, pose, 0.0, signs), lambda: feasible_arm_angles(ARM, pose, signs)):
        with pytest.raises(InvalidInputError) as info:
            call()
        assert info.value.argument == "branch"


@pytest.mark.parametrize("psi", [math.nan, math.inf, "a", [0.1, 0.2], None, 1e200])
def test_bad_arm_angle(psi):
    for call in (lambda: ik(ARM, ARM.fk(Q), psi, (1, 1, 1)), lambda: ik_all(ARM, ARM.fk(Q), psi)):
        with pytest.raises(InvalidInputError) as info:
            call()
        assert info.value.argument == "arm_angle"


@pytest.mark.parametrize(
    "pose",
    [np.eye(3), np.full((4, 4), np.nan), np.diag([2.0, 1.0, 1.0, 1.0]), "pose", None],
)
def test_bad_pose(pose):
    calls = (
        lambda: ik(ARM, pose, 0.0, (1, 1, 1)),
        lambda: ik_all(ARM, pose, 0.0),
        lambda: feasible_arm_angles(ARM, pose, (1, 1, 1)),
    )
    for call in calls:
        with pytest.raises(InvalidInputError) as info:
            call()
        assert info.value.argument == "pose"


def test_bad_arm():
    for call in (
        lambda: ik("arm", np.eye(4), 0.0, (1, 1, 1)),
        lambda: ik_all(None, np.eye(4), 0.0),
        lambda: feasible_arm_angles(3, np.eye(4), (1, 1, 1)),
    ):
        with pytest.raises(srsik.exceptions.InvalidParameterError, match="arm"):
            call()


def test_arm_angle_used_modulo_two_pi():
    pose = ARM.fk(Q)
    psi = arm_angle(ARM, Q)
    assert np.allclose(ik(ARM, pose, psi + 4 * math.pi, (1, 1, 1)), ik(ARM, pose, psi, (1, 1, 1)))
