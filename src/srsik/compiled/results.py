"""Read a compiled step's flat result array (``srsik.compiled.layout``) into the public types."""

from __future__ import annotations

import numpy as np

from srsik.arm import SRSArm
from srsik.compiled import layout
from srsik.limits import LimitStatus
from srsik.singularity import SingularityMeasures

_FILTERS = (
    (layout.PLANAR_ACTIVE, "planar"),
    (layout.SHOULDER_ACTIVE, "shoulder"),
    (layout.WRIST_ACTIVE, "wrist"),
)


def measures(results: np.ndarray, arm: SRSArm) -> SingularityMeasures:
    """The singularity measures of the configuration solved at."""
    r_s = float(results[layout.R_S])
    return SingularityMeasures(
        s4=float(results[layout.S4]),
        r_s=r_s,
        boundary_distance=arm.outer_reach - r_s,
        inner_boundary_distance=r_s - arm.inner_reach,
        s2=float(results[layout.S2]),
        c3=float(results[layout.C3]),
        shoulder_index=float(results[layout.SHOULDER_INDEX]),
        s6=float(results[layout.S6]),
        c5=float(results[layout.C5]),
    )


def regularized(results: np.ndarray) -> tuple[str, ...]:
    """Names of the bounded inverses that acted, in the reference's order."""
    return tuple(name for index, name in _FILTERS if results[index] != 0.0)


def limit_status(results: np.ndarray) -> LimitStatus:
    """What the joint-limit handling did."""
    joints = tuple(
        int(j) for j in results[layout.LIMITING_JOINTS : layout.LIMITING_JOINTS + 2] if j >= 0.0
    )
    return LimitStatus(
        velocity_scale=float(results[layout.VELOCITY_SCALE]),
        limiting_joints=joints,
        self_motion_rate=float(results[layout.AVOIDANCE_RATE]),
    )
