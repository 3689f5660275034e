"""srsik: singularity-consistent velocity-level inverse kinematics for 7-DOF S-R-S arms.

The method is that of the paper "A Novel Singularity-Consistent Inverse Kinematics Decomposition
for S-R-S Type Manipulators" (a spherical-prismatic remodelling of the positioning subchain in a
wrist frame {W}, the Singularity-Consistent factor b_z along the shoulder-wrist direction, and a
self-motion column that removes the wrist singularity), with the corrections derived in
``docs/derivation.md``. ``docs/architecture.md`` shows the layers: :mod:`srsik.model`,
:mod:`srsik.method`, :mod:`srsik.solvers`, :mod:`srsik.paths`, :mod:`srsik.motion`,
:mod:`srsik.position_ik` (the closed-form IK with the arm angle: :func:`srsik.ik` and its
siblings are that package's functions).

Typical use::

    import numpy as np
    import srsik

    arm = srsik.SRSArm.paper()
    solver = srsik.SingularityConsistentSolver(arm, n=2)
    solution = solver.solve(q, np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0]))
    solution.qdot, solution.scale
"""

from types import ModuleType

from srsik import _compat, exceptions, method, model, motion, paths, position_ik, servo, solvers
from srsik.exceptions import NotSRSError, SrsikError
from srsik.method import (
    LimitPolicy,
    LimitStatus,
    Regularization,
    SingularityKind,
    SingularityMeasures,
    SingularityReport,
    classify,
    elbow_singularity_index,
    internal_singularity_index,
    singularity_measures,
    wrist_singularity_index,
)
from srsik.model import (
    ArmState,
    SRSArm,
    arm_angle_feedback,
    arm_angle_jacobian,
    arm_state,
    from_mjcf,
    from_urdf,
    to_urdf,
)
from srsik.motion import FollowRun, PathFollower, Trajectory, simulate
from srsik.paths import (
    ArcPath,
    CallablePath,
    CircularWristPath,
    CommandSample,
    CompositePath,
    ConstantTwist,
    SplinePath,
    StraightPath,
)
from srsik.position_ik import (
    ArmAngleCommand,
    ArmAngleInterval,
    FeasibleBatch,
    IKAllBatch,
    IKBatch,
    IKPath,
    arm_angle,
    branch,
    feasible_arm_angles,
    feasible_arm_angles_batch,
    ik,
    ik_all,
    ik_all_batch,
    ik_batch,
    ik_path,
)
from srsik.servo import Servo, ServoStatus, ServoStep
from srsik.solvers import (
    DampedLeastSquaresSolver,
    PositioningSolver,
    PseudoinverseSolver,
    SingularityConsistentSolver,
    Solution,
    Solver,
)

__all__ = [
    "ArcPath",
    "ArmAngleCommand",
    "ArmAngleInterval",
    "ArmState",
    "CallablePath",
    "CircularWristPath",
    "CommandSample",
    "CompositePath",
    "ConstantTwist",
    "DampedLeastSquaresSolver",
    "FeasibleBatch",
    "FollowRun",
    "IKAllBatch",
    "IKBatch",
    "IKPath",
    "LimitPolicy",
    "LimitStatus",
    "NotSRSError",
    "PathFollower",
    "PositioningSolver",
    "PseudoinverseSolver",
    "Regularization",
    "SRSArm",
    "Servo",
    "ServoStatus",
    "ServoStep",
    "SingularityConsistentSolver",
    "SingularityKind",
    "SingularityMeasures",
    "SingularityReport",
    "Solution",
    "Solver",
    "SplinePath",
    "SrsikError",
    "StraightPath",
    "Trajectory",
    "arm_angle",
    "arm_angle_feedback",
    "arm_angle_jacobian",
    "arm_state",
    "branch",
    "classify",
    "elbow_singularity_index",
    "exceptions",
    "feasible_arm_angles",
    "feasible_arm_angles_batch",
    "from_mjcf",
    "from_urdf",
    "ik",
    "ik_all",
    "ik_all_batch",
    "ik_batch",
    "ik_path",
    "internal_singularity_index",
    "method",
    "model",
    "motion",
    "paths",
    "position_ik",
    "servo",
    "simulate",
    "singularity_measures",
    "solvers",
    "to_urdf",
    "wrist_singularity_index",
]
__version__ = "0.1.0"

_compat.install()


def __getattr__(name: str) -> ModuleType:
    """``srsik.maps`` (workspace maps, imported on first use) and ``srsik.boundary``,
    ``srsik.metrics``, ...: the old flat module names, as aliases."""
    if name == "maps":
        import srsik.maps

        return srsik.maps
    if f"srsik.{name}" in _compat.MOVED:
        return _compat.moved(f"srsik.{name}")
    raise AttributeError(f"module 'srsik' has no attribute {name!r}")
