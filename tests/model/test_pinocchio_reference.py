"""Cross-check srsik's kinematics against Pinocchio, used as an independent reference.

We write a URDF for the S-R-S arm straight from the kinematic convention (not from
srsik's code), load it with ``pinocchio.buildModelFromXML`` and compare, at seeded
random configurations and for two geometries:

* the flange pose ``SRSArm.fk`` (position and rotation) with the ``flange`` frame;
* the 6x7 geometric Jacobian ``SRSArm.jacobian`` with Pinocchio's
  ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` at the flange
  (rows ``[linear; angular]``, both in the base frame, about the flange origin);
* ``SRSArm.wrist_center`` and ``SRSArm.elbow`` with fixed frames at those points;
* ``SRSArm.position_jacobian`` (3x4) with the linear rows and first four columns of
  the LOCAL_WORLD_ALIGNED Jacobian of the wrist-centre frame.

Convention (d_bs, d_se, d_ew, d_wf): the shoulder is at [0, 0, d_bs];
R(q) = Rz(q1) Ry(q2) Rz(q3) Ry(q4) Rz(q5) Ry(q6) Rz(q7); shoulder -> elbow is d_se
along local z after joint 3, elbow -> wrist centre is d_ew along local z after
joint 4, wrist centre -> flange is d_wf along local z after joint 7.

Two small self-checks make sure the URDF itself encodes that convention, so a
disagreement points at srsik rather than at the reference.
"""

from __future__ import annotations

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from srsik import SRSArm  # noqa: E402

TOL = 1e-12
N_CONFIGS = 64
SEED = 20240611

GEOMETRIES = {
    "paper": dict(d_bs=0.0, d_se=0.45, d_ew=0.5, d_wf=0.08),
    "offset_base": dict(d_bs=0.36, d_se=0.42, d_ew=0.40, d_wf=0.126),
}

# Rotation axes of joints 1..7 in their own link frames (z, y, z, y, z, y, z).
_JOINT_AXES = ("0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1")

_INERTIAL = """
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>"""


def _link(name: str) -> str:
    return f'  <link name="{name}">{_INERTIAL}\n  </link>\n'


def _joint(name: str, kind: str, parent: str, child: str, z: float, axis: str | None) -> str:
    axis_xml = f'\n    <axis xyz="{axis}"/>' if axis else ""
    limit_xml = (
        '\n    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="10"/>'
        if kind == "revolute"
        else ""
    )
    return (
        f'  <joint name="{name}" type="{kind}">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="0 0 {z!r}" rpy="0 0 0"/>{axis_xml}{limit_xml}\n'
        "  </joint>\n"
    )


def srs_urdf(d_bs: float, d_se: float, d_ew: float, d_wf: float) -> str:
    """URDF string of the S-R-S arm, with fixed frames ``elbow``, ``wrist``, ``flange``."""
    # Origin of joint i along link i-1's z: joints 1-3 meet at the shoulder,
    # joint 4 sits at the elbow and joints 5-7 at the wrist centre.
    offsets = (d_bs, 0.0, 0.0, d_se, d_ew, 0.0, 0.0)
    parts = ['<?xml version="1.0"?>\n<robot name="srs_arm">\n', _link("link0")]
    for i, (axis, z) in enumerate(zip(_JOINT_AXES, offsets, strict=True), start=1):
        parts.append(_link(f"link{i}"))
        parts.append(_joint(f"joint{i}", "revolute", f"link{i - 1}", f"link{i}", z, axis))
    for name, parent, z in (
        ("elbow", "link3", d_se),
        ("wrist", "link4", d_ew),
        ("flange", "link7", d_wf),
    ):
        parts.append(_link(name))
        parts.append(_joint(f"{name}_joint", "fixed", parent, name, z, None))
    parts.append("</robot>\n")
    return "".join(parts)


class Reference:
    """Pinocchio model + data for one geometry, with small query helpers."""

    def __init__(self, geometry: dict[str, float]) -> None:
        self.model = pin.buildModelFromXML(srs_urdf(**geometry))
        self.data = self.model.createData()
        assert self.model.nq == 7
        self.frame = {
            name: self.model.getFrameId(name, pin.FrameType.BODY)
            for name in ("elbow", "wrist", "flange")
        }

    def placement(self, q: np.ndarray, name: str):
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame[name]]

    def jacobian(self, q: np.ndarray, name: str) -> np.ndarray:
        return pin.computeFrameJacobian(
            self.model, self.data, q, self.frame[name], pin.LOCAL_WORLD_ALIGNED
        )


def _configs() -> np.ndarray:
    return np.random.default_rng(SEED).uniform(-np.pi, np.pi, size=(N_CONFIGS, 7))


@pytest.fixture(scope="module", params=list(GEOMETRIES), ids=list(GEOMETRIES))
def case(request):
    geometry = GEOMETRIES[request.param]
    return SRSArm(**geometry), Reference(geometry), geometry


def _max_err(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


# --- self-checks of the reference model against the written convention ---------------


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_reference_rotation_is_rz_ry_product(case):
    _, ref, _ = case
    for q in _configs():
        expected = np.eye(3)
        for i, t in enumerate(q):
            expected = expected @ (_rz(t) if i % 2 == 0 else _ry(t))
        assert _max_err(ref.placement(q, "flange").rotation, expected) < TOL


def test_reference_wrist_matches_closed_form(case):
    _, ref, g = case
    d3, d5 = g["d_se"], g["d_ew"]
    for q in _configs():
        s1, s2, s3, s4 = np.sin(q[:4])
        c1, c2, c3, c4 = np.cos(q[:4])
        c = (d3 + d5 * c4) * s2 + d5 * c2 * c3 * s4
        expected = np.array(
            [
                c1 * c - d5 * s1 * s3 * s4,
                s1 * c + d5 * c1 * s3 * s4,
                (d3 + d5 * c4) * c2 - d5 * s2 * c3 * s4 + g["d_bs"],
            ]
        )
        assert _max_err(ref.placement(q, "wrist").translation, expected) < TOL


# --- srsik versus Pinocchio -----------------------------------------------------------


def test_stretched_configuration_points_along_z(case):
    arm, _, g = case
    pose = arm.fk(np.zeros(7))
    length = g["d_bs"] + g["d_se"] + g["d_ew"] + g["d_wf"]
    np.testing.assert_allclose(pose[:3, 3], [0.0, 0.0, length], atol=TOL)
    np.testing.assert_allclose(pose[:3, :3], np.eye(3), atol=TOL)


def test_flange_pose_matches_pinocchio(case):
    arm, ref, _ = case
    for q in _configs():
        pose = arm.fk(q)
        expected = ref.placement(q, "flange")
        assert pose.shape == (4, 4)
        assert _max_err(pose[:3, 3], expected.translation) < TOL, q
        assert _max_err(pose[:3, :3], expected.rotation) < TOL, q
        np.testing.assert_array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])


def test_geometric_jacobian_matches_pinocchio(case):
    arm, ref, _ = case
    for q in _configs():
        jac = arm.jacobian(q)
        assert jac.shape == (6, 7)
        assert _max_err(jac, ref.jacobian(q, "flange")) < TOL, q


@pytest.mark.parametrize("point", ["wrist", "elbow"])
def test_wrist_and_elbow_positions_match_pinocchio(case, point):
    arm, ref, _ = case
    method = arm.wrist_center if point == "wrist" else arm.elbow
    for q in _configs():
        position = method(q)
        assert position.shape == (3,)
        assert _max_err(position, ref.placement(q, point).translation) < TOL, q


def test_position_jacobian_matches_wrist_frame_jacobian(case):
    arm, ref, _ = case
    for q in _configs():
        jac = arm.position_jacobian(q)
        assert jac.shape == (3, 4)
        expected = ref.jacobian(q, "wrist")
        assert _max_err(jac, expected[:3, :4]) < TOL, q
        # Joints 5-7 pass through the wrist centre, so they cannot move it.
        assert _max_err(expected[:3, 4:], 0.0) < TOL, q
