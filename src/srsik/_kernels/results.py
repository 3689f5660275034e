"""Read a compiled step's flat result array (``srsik._kernels.layout``) into the public types."""

from __future__ import annotations

import numpy as np

from srsik._kernels import layout
from srsik.method.limits import LimitStatus
from srsik.method.singularity import SingularityMeasures
from srsik.model.arm import SRSArm

_FILTERS = (
    (layout.PLANAR_ACTIVE, "planar"),
    (layout.SHOULDER_ACTIVE, "shoulder"),
    (layout.WRIST_ACTIVE, "wrist"),
)


def measures_from(values: np.ndarray, arm: SRSArm, *, full: bool) -> SingularityMeasures:
    """SingularityMeasures of (s4, r_s, s2, c3, shoulder_index, s6, c5); s6, c5 only if
    ``full`` (all 7 joints)."""
    s4, r_s, s2, c3, shoulder_index, s6, c5 = (float(v) for v in values)
    return SingularityMeasures(
        s4=s4,
        r_s=r_s,
        boundary_distance=arm.outer_reach - r_s,
        inner_boundary_distance=r_s - arm.inner_reach,
        s2=s2,
        c3=c3,
        shoulder_index=shoulder_index,
        s6=s6 if full else None,
        c5=c5 if full else None,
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
