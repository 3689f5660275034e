"""Shared fixtures: the paper's arm, a second geometry, seeded random configurations."""

from __future__ import annotations

import numpy as np
import pytest

import srsik

GEOMETRIES = {
    "paper": srsik.SRSArm.paper(),
    # iiwa-like proportions with a base offset and d_se > d_ew (beta can exceed alpha).
    "offset": srsik.SRSArm(d_bs=0.36, d_se=0.42, d_ew=0.40, d_wf=0.126),
}


def _rigid(angle: float, axis, translation) -> np.ndarray:
    from srsik.model.rotations import exp_so3

    pose = np.eye(4)
    axis = np.asarray(axis, float)
    pose[:3, :3] = exp_so3(angle * axis / np.linalg.norm(axis))
    pose[:3, 3] = translation
    return pose


#: An arm with every part of the robot convention set: mixed signs, offsets, a base pose and a
#: tip rotation. Its kinematics must equal the plain model's, mapped.
MAPPED = srsik.SRSArm(
    d_bs=0.3,
    d_se=0.4,
    d_ew=0.35,
    d_wf=0.1,
    joint_signs=(1, -1, 1, -1, -1, 1, -1),
    joint_offsets=(0.1, -0.2, 0.3, 0.4, -0.5, 0.6, -0.7),
    base_pose=_rigid(0.7, [1, 2, 3], [0.5, -0.2, 0.1]),
    tip_rotation=_rigid(1.1, [-2, 1, 0.5], [0, 0, 0])[:3, :3],
)
PLAIN = srsik.SRSArm(d_bs=0.3, d_se=0.4, d_ew=0.35, d_wf=0.1)

#: The arm presets by their constructor's name.
PRESETS = {
    name: getattr(srsik.SRSArm, name)()
    for name in ("paper", "kuka_iiwa7", "kuka_iiwa14", "kuka_med7", "kuka_med14", "kuka_lwr4")
}


@pytest.fixture(params=list(GEOMETRIES), ids=list(GEOMETRIES))
def arm(request: pytest.FixtureRequest) -> srsik.SRSArm:
    return GEOMETRIES[request.param]


@pytest.fixture
def paper_arm() -> srsik.SRSArm:
    return srsik.SRSArm.paper()


def random_configurations(count: int, seed: int = 0) -> np.ndarray:
    """(count, 7) joint angles uniform in [-pi, pi]."""
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, 7))


def skew_to_vector(skew: np.ndarray) -> np.ndarray:
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def angular_velocity_fd(rotation_of, q: np.ndarray, qdot: np.ndarray, h: float = 1e-6):
    """Angular velocity (base frame) of rotation_of(q) moving along qdot, central differences."""
    plus, minus = rotation_of(q + h * qdot), rotation_of(q - h * qdot)
    return skew_to_vector((plus - minus) / (2 * h) @ rotation_of(q).T)
