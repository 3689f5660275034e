"""Read a compiled step's flat result array (``srsik._kernels.layout``) into the public types.

The solvers read a step's results only through these functions (and the status codes and sizes
of ``layout``): which slot holds what is this module's business and the kernels'. The one
exception is the joint rates, slots ``[0, width)``, sliced directly on the solve's short path.
"""

from __future__ import annotations

import math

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


def read_only(results: np.ndarray, start: int, length: int) -> np.ndarray:
    """A read-only view of ``results[start : start + length]``."""
    view = results[start : start + length]
    view.flags.writeable = False
    return view


def scale(results: np.ndarray) -> float:
    """The applied scale b of an SC or positioning step."""
    return float(results[layout.SCALE])


def command(results: np.ndarray, size: int) -> np.ndarray:
    """The command the step followed (read-only, ``size`` 6 or 3)."""
    return read_only(results, layout.COMMAND, size)


def configuration(results: np.ndarray, width: int) -> np.ndarray:
    """The step's copy of q (read-only, ``width`` 7 or 4)."""
    return read_only(results, layout.Q_COPY, width)


def measures(results: np.ndarray, arm: SRSArm, width: int) -> SingularityMeasures:
    """The step's singularity measures (the wrist's only with all 7 joints)."""
    return measures_from(results[layout.S4 : layout.C5 + 1], arm, full=width == 7)


def wrist_sigma_min(results: np.ndarray) -> float:
    """sigma_min of the wrist Jacobian with the self-motion column: the kernel's SVD value, or,
    where its closed form solved the wrist, an SVD of the stored matrix (stored back)."""
    value = float(results[layout.WRIST_SIGMA_MIN])
    if math.isnan(value):
        matrix = results[layout.WRIST_MATRIX : layout.WRIST_MATRIX + 12].reshape(3, 4)
        value = float(np.linalg.svd(matrix, compute_uv=False)[-1])
        results[layout.WRIST_SIGMA_MIN] = value
    return value


def baseline_clipped(out: np.ndarray) -> tuple[int, ...]:
    """The joints a baseline step clipped to their rate bounds."""
    mask = int(out[layout.CLIPPED_MASK])
    return tuple(j for j in range(7) if mask >> j & 1)


def baseline_regularized(out: np.ndarray, clipped: tuple[int, ...]) -> tuple[str, ...]:
    """A baseline step's flags, in the reference's order."""
    return (
        (("damping",) if out[layout.DAMPED] else ())
        + (("clipped",) if clipped else ())
        + (("inexact",) if out[layout.INEXACT] else ())
    )


def baseline_measures(out: np.ndarray, arm: SRSArm, width: int) -> SingularityMeasures:
    """A baseline step's singularity measures."""
    values = out[layout.BASELINE_MEASURES : layout.BASELINE_MEASURES + 7]
    return measures_from(values, arm, full=width == 7)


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


def exact(results: np.ndarray) -> bool:
    """No bounded inverse acted (``regularized`` is empty), without building the names."""
    return (
        results[layout.PLANAR_ACTIVE] == 0.0
        and results[layout.SHOULDER_ACTIVE] == 0.0
        and results[layout.WRIST_ACTIVE] == 0.0
    )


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
