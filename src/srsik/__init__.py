"""srsik: singularity-consistent velocity-level inverse kinematics for 7-DOF S-R-S arms.

The method is that of the paper in ``docs/derivation.md`` (a spherical-prismatic remodelling of
the positioning subchain in a wrist frame {W}, the Singularity-Consistent factor b_z along the
shoulder-wrist direction, and a self-motion column that removes the wrist singularity), with the
transcript's errata corrected.

Typical use::

    import numpy as np
    import srsik

    arm = srsik.SRSArm.paper()
    solver = srsik.SingularityConsistentSolver(arm, n=2)
    solution = solver.solve(q, np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0]))
    solution.qdot, solution.scale
"""

from srsik import boundary, exceptions, flange_paths, following, metrics, paths
from srsik.arm import SRSArm
from srsik.decomposition import Regularization
from srsik.flange_paths import ArcPath, CallablePath, CompositePath, SplinePath, StraightPath
from srsik.following import FollowRun, PathFollower
from srsik.limits import LimitPolicy, LimitStatus
from srsik.mjcf import from_mjcf
from srsik.paths import CircularWristPath, CommandSample, ConstantTwist
from srsik.simulation import Trajectory, simulate
from srsik.singularity import (
    SingularityKind,
    SingularityMeasures,
    SingularityReport,
    classify,
    elbow_singularity_index,
    internal_singularity_index,
    singularity_measures,
    wrist_singularity_index,
)
from srsik.solvers import (
    DampedLeastSquaresSolver,
    PositioningSolver,
    PseudoinverseSolver,
    SingularityConsistentSolver,
    Solution,
    Solver,
)
from srsik.state import ArmState, arm_state
from srsik.urdf import NotSRSError, from_urdf, to_urdf

__all__ = [
    "ArcPath",
    "CallablePath",
    "CompositePath",
    "FollowRun",
    "PathFollower",
    "SplinePath",
    "StraightPath",
    "flange_paths",
    "ArmState",
    "CircularWristPath",
    "CommandSample",
    "NotSRSError",
    "ConstantTwist",
    "DampedLeastSquaresSolver",
    "LimitPolicy",
    "LimitStatus",
    "PositioningSolver",
    "PseudoinverseSolver",
    "Regularization",
    "SRSArm",
    "SingularityConsistentSolver",
    "SingularityKind",
    "SingularityMeasures",
    "SingularityReport",
    "Solution",
    "Solver",
    "Trajectory",
    "arm_state",
    "classify",
    "elbow_singularity_index",
    "exceptions",
    "following",
    "from_mjcf",
    "from_urdf",
    "internal_singularity_index",
    "boundary",
    "metrics",
    "paths",
    "simulate",
    "singularity_measures",
    "to_urdf",
    "wrist_singularity_index",
]
__version__ = "0.1.0"
