"""Compiled kernels (numba) of the singularity-consistent step, loaded on first use.

``import srsik`` does not import numba: the kernels module is imported, and compiled or read from
numba's on-disk cache, the first time a solver with the compiled backend solves. The numpy
implementation stays the reference (``backend="numpy"``); ``tests/test_compiled.py`` compares
the two.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from functools import lru_cache
from importlib.util import find_spec
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from srsik.compiled import layout
from srsik.exceptions import InvalidParameterError
from srsik.scaling import region_threshold

if TYPE_CHECKING:
    from srsik.arm import SRSArm
    from srsik.decomposition import Regularization
    from srsik.limits import LimitPolicy

#: ``"auto"``: compiled when numba is installed, else numpy; ``"compiled"``: numba required.
BACKENDS = ("auto", "compiled", "numpy")


def available() -> bool:
    """Whether numba is installed and imports (the import is tried once per process, when the
    first solver is built, not by ``import srsik``)."""
    return _numba_problem() is None


@lru_cache(maxsize=1)
def _numba_problem() -> str | None:
    """Why numba cannot be used here, or None."""
    if find_spec("numba") is None:
        return "numba is not installed (pip install numba)"
    try:
        import numba  # noqa: F401
    except Exception as error:  # an incompatible numpy, a broken install, ...
        return f"numba does not import ({error})"
    return None


@lru_cache(maxsize=1)
def load() -> ModuleType:
    """The kernels module (imports numba; compiles or loads the cached machine code lazily)."""
    from srsik.compiled import kernels as module

    return module


def resolve_backend(backend: object) -> str:
    """``"compiled"`` or ``"numpy"`` for a requested backend (one of :data:`BACKENDS`).

    ``"auto"`` falls back to numpy when numba is missing, with a RuntimeWarning when it is
    installed but does not import.

    Raises:
        InvalidParameterError: an unknown backend, or ``"compiled"`` without numba.
    """
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise InvalidParameterError("backend", backend, f"must be one of {BACKENDS}")
    if backend == "numpy":
        return "numpy"
    if available():
        return "compiled"
    if backend == "compiled":
        raise InvalidParameterError(
            "backend", backend, f"needs numba: {_numba_problem()}; or use backend='numpy'"
        )
    problem = _numba_problem()
    if problem is not None and problem.startswith("numba does not import"):
        warnings.warn(f"srsik uses its numpy backend: {problem}", RuntimeWarning, stacklevel=3)
    return "numpy"


def flange_pose_function(arm: SRSArm, backend: str = "auto") -> Callable[[np.ndarray], np.ndarray]:
    """A function q (7,) -> the flange pose (4, 4), world frame: ``arm.fk`` without its input
    checks (so the TCP pose when the arm has a tool), compiled (``model_flange_pose``, ~1 us
    instead of ~45 us) unless ``backend`` resolves to numpy. For loops that call FK at every
    stage (``srsik.PathFollower``)."""
    if resolve_backend(backend) == "numpy":
        return arm.fk
    kernel = load().model_flange_pose
    parameters = arm_parameters(arm)
    tip, base, tool = arm.tip_rotation, arm.base_pose, arm.tool_pose
    tip_matrix = None if tip is None else np.array(tip)
    base_matrix = None if base is None else np.array(base)
    tool_matrix = None if tool is None else np.array(tool)

    def flange_pose(q: np.ndarray) -> np.ndarray:
        pose = np.empty((4, 4))
        kernel(np.asarray(q, dtype=float), parameters, pose)
        if tip_matrix is not None:
            pose[:3, :3] = pose[:3, :3] @ tip_matrix
        if tool_matrix is not None:
            pose = pose @ tool_matrix
        return pose if base_matrix is None else base_matrix @ pose

    return flange_pose


def step_parameters(
    arm: SRSArm,
    *,
    rule: str,
    n: int,
    elbow_sign: int,
    regularization: Regularization,
    limits: LimitPolicy | None,
) -> np.ndarray:
    """The read-only parameter array of one solver for the compiled step."""
    p = _arm_parameters(arm)
    p[layout.REGION_ORDER] = n
    p[layout.REGION_THRESHOLD] = region_threshold(n)
    p[layout.DIAGNOSTICS] = 1.0
    p[layout.ELBOW_SIGN] = elbow_sign
    p[layout.RULE] = (
        layout.RULE_PATH_FACTOR if rule == "path_factor" else layout.RULE_SINGULARITY_CONSISTENT
    )
    p[layout.SHOULDER_THRESHOLD] = regularization.shoulder
    p[layout.PLANAR_THRESHOLD] = regularization.planar
    p[layout.WRIST_THRESHOLD] = regularization.wrist
    if limits is not None:
        p[layout.LIMITS_ON] = 1.0
        p[layout.POSITION_GAIN] = limits.position_gain
        p[layout.SELF_MOTION_GAIN] = limits.self_motion_gain
        p[layout.SELF_MOTION_SPEED] = limits.self_motion_speed
        p[layout.SELF_MOTION_WEIGHT] = limits.self_motion_weight
    p.flags.writeable = False
    return p


def arm_parameters(arm: SRSArm, *, limits: LimitPolicy | None = None) -> np.ndarray:
    """The read-only parameter array of an arm (``flange_jacobians``, ``baseline_step``), with
    the rate bounds of ``limits`` if given."""
    p = _arm_parameters(arm)
    if limits is not None:
        p[layout.LIMITS_ON] = 1.0
        p[layout.POSITION_GAIN] = limits.position_gain
    p.flags.writeable = False
    return p


def _arm_parameters(arm: SRSArm) -> np.ndarray:
    p = np.zeros(layout.PARAMETER_SIZE)
    p[[layout.D_BS, layout.D_SE, layout.D_EW, layout.D_WF]] = arm.d_bs, arm.d_se, arm.d_ew, arm.d_wf
    # SRSArm skips an identity joint map; so does the kernel (bit-for-bit the same inputs).
    identity = arm.joint_signs == (1,) * 7 and arm.joint_offsets == (0.0,) * 7
    p[layout.HAS_JOINT_MAP] = 0.0 if identity else 1.0
    p[layout.JOINT_SIGNS : layout.JOINT_SIGNS + 7] = arm.joint_signs
    p[layout.JOINT_OFFSETS : layout.JOINT_OFFSETS + 7] = arm.joint_offsets
    if arm.base_pose is not None:
        p[layout.HAS_BASE] = 1.0
        p[layout.BASE_ROTATION : layout.BASE_ROTATION + 9] = np.array(arm.base_pose)[:3, :3].ravel()
    if arm.position_limits is not None:
        p[layout.HAS_POSITION_LIMITS] = 1.0
        table = np.array(arm.position_limits)
        low, high = table[:, 0], table[:, 1]
        p[layout.LOWER_LIMITS : layout.LOWER_LIMITS + 7] = low
        p[layout.UPPER_LIMITS : layout.UPPER_LIMITS + 7] = high
        # srsik.limits.avoidance_rate: 2 (q - middle) / half^2 on joints with a finite range.
        finite = np.isfinite(low) & np.isfinite(high)
        middle, half = 0.5 * (low[finite] + high[finite]), 0.5 * (high[finite] - low[finite])
        p[layout.LIMIT_MIDDLES : layout.LIMIT_MIDDLES + 7][finite] = middle
        p[layout.LIMIT_WEIGHTS : layout.LIMIT_WEIGHTS + 7][finite] = 2.0 / half**2
    if arm.velocity_limits is not None:
        p[layout.HAS_VELOCITY_LIMITS] = 1.0
        p[layout.MAX_RATES : layout.MAX_RATES + 7] = arm.velocity_limits
    if arm.tool_pose is not None:
        p[layout.HAS_TOOL] = 1.0
        offset = np.array(arm.tool_pose)[:3, 3]
        if arm.tip_rotation is not None:
            offset = np.array(arm.tip_rotation) @ offset
        p[layout.TOOL_OFFSET : layout.TOOL_OFFSET + 3] = offset
    return p


def batch_parameters(step: np.ndarray) -> np.ndarray:
    """The parameters of a batch: those of the step without the per-step diagnostics."""
    p = step.copy()
    p[layout.DIAGNOSTICS] = 0.0
    p.flags.writeable = False
    return p
