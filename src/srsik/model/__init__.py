"""The arm model: the immutable S-R-S geometry, per-configuration state, rotations, the arm
angle and its gradient, and the URDF / MJCF import and export that map a real robot description
onto it."""

from srsik.model.arm import SRSArm
from srsik.model.arm_angle import arm_angle, arm_angle_feedback, arm_angle_jacobian
from srsik.model.mjcf import from_mjcf
from srsik.model.state import ArmState, arm_state
from srsik.model.urdf import from_urdf, to_urdf

__all__ = [
    "ArmState",
    "SRSArm",
    "arm_angle",
    "arm_angle_feedback",
    "arm_angle_jacobian",
    "arm_state",
    "from_mjcf",
    "from_urdf",
    "to_urdf",
]
