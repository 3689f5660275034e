"""The method: the paper's decomposition as the functions the solvers run, the
Singularity-Consistent factor b_z, joint limits, and the singularity measures."""

from srsik.method.decomposition import Regularization
from srsik.method.limits import LimitPolicy, LimitStatus
from srsik.method.singularity import (
    SingularityKind,
    SingularityMeasures,
    SingularityReport,
    classify,
    elbow_singularity_index,
    internal_singularity_index,
    singularity_measures,
    wrist_singularity_index,
)

__all__ = [
    "LimitPolicy",
    "LimitStatus",
    "Regularization",
    "SingularityKind",
    "SingularityMeasures",
    "SingularityReport",
    "classify",
    "elbow_singularity_index",
    "internal_singularity_index",
    "singularity_measures",
    "wrist_singularity_index",
]
