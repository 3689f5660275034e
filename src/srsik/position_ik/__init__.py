"""Position-level IK of S-R-S arms: the arm angle, the eight branches, the closed form, the
exact feasible arm-angle intervals (``docs/position_ik.md``) and the joint-limit policy that keeps
the arm angle inside them (:class:`ArmAngleInterval`).

Joint angles are in the robot's convention and poses in the world frame, as everywhere in
srsik; a pose is what :meth:`srsik.SRSArm.fk` returns (the TCP with a tool).
"""

from srsik.position_ik.arm_angle import arm_angle, branch
from srsik.position_ik.batch import (
    FeasibleBatch,
    IKAllBatch,
    IKBatch,
    feasible_arm_angles_batch,
    ik_all_batch,
    ik_batch,
)
from srsik.position_ik.closed_form import BRANCHES, ik, ik_all
from srsik.position_ik.intervals import feasible_arm_angles
from srsik.position_ik.path import IKPath, ik_path
from srsik.position_ik.policy import ArmAngleCommand, ArmAngleInterval

__all__ = [
    "BRANCHES",
    "ArmAngleCommand",
    "ArmAngleInterval",
    "FeasibleBatch",
    "IKAllBatch",
    "IKBatch",
    "IKPath",
    "arm_angle",
    "branch",
    "feasible_arm_angles",
    "feasible_arm_angles_batch",
    "ik",
    "ik_all",
    "ik_all_batch",
    "ik_batch",
    "ik_path",
]
