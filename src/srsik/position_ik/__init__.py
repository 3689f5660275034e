"""Position-level IK of S-R-S arms: the arm angle, the eight branches, the closed form and the
exact feasible arm-angle intervals (``docs/notes/ik.md``).

Joint angles are in the robot's convention and poses in the world frame, as everywhere in
srsik; a pose is what :meth:`srsik.SRSArm.fk` returns (the TCP with a tool).
"""

from srsik.position_ik.arm_angle import arm_angle, branch
from srsik.position_ik.batch import IKBatch, ik_batch
from srsik.position_ik.closed_form import BRANCHES, ik, ik_all
from srsik.position_ik.intervals import feasible_arm_angles
from srsik.position_ik.path import IKPath, ik_path

__all__ = [
    "BRANCHES",
    "IKBatch",
    "IKPath",
    "arm_angle",
    "branch",
    "feasible_arm_angles",
    "ik",
    "ik_all",
    "ik_batch",
    "ik_path",
]
