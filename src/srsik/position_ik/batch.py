"""The closed-form IK of :mod:`srsik.position_ik.closed_form` for many poses at once (NumPy,
vectorised).

Every row goes through the same steps as :func:`srsik.position_ik.ik` (``docs/position_ik.md``
section 2), with R_03(psi) built directly from the rotated frame: v(psi) = cos psi v + sin psi w,
w(psi) = cos psi w - sin psi v, R_03 = [s4 (sin a u - cos a v(psi)), -s4 w(psi),
cos a u + sin a v(psi)]. A row without an answer is not an exception here: its joints are NaN
and its status names the reason (the same names as :class:`srsik.exceptions.UnreachableError`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._kernels import check_threads
from srsik._validation import POSE_TOLERANCE, as_array, as_values, check_finite_rows
from srsik.exceptions import InvalidInputError, ShapeError
from srsik.model.arm import SRSArm, check_arm
from srsik.position_ik.arm_angle import DEGENERACY, SIGN_JOINTS
from srsik.position_ik.closed_form import Branch, check_branch, wrap_into_limits
from srsik.position_ik.compiled import BRANCH_NUMBERS, parameters, run_ik_rows, use_compiled

#: The status names of :class:`IKBatch`, indexed by its ``status`` codes.
STATUS = (
    "ok",
    "out_of_reach",
    "inside_inner_boundary",
    "wrist_at_shoulder",
    "reference_plane_undefined",
    "elbow_straight",
    "shoulder_singular",
    "wrist_singular",
)


@dataclass(frozen=True)
class IKBatch:
    """Joint angles of many poses on one branch.

    Attributes:
        q: (N, 7) robot joint angles, rad, wrapped as by :func:`srsik.position_ik.ik`; NaN in rows
            without an answer.
        status: (N,) int8 codes into :data:`STATUS` (0: ``"ok"``).
    """

    q: np.ndarray
    status: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(N,) bool: the rows with an answer."""
        return self.status == 0

    def reasons(self) -> list[str]:
        """The status name of every row."""
        return [STATUS[int(code)] for code in self.status]


def as_poses(value: ArrayLike, argument: str) -> np.ndarray:
    """A float64 (N, 4, 4) array of rigid transforms (as :func:`srsik._validation.as_pose`
    row by row), or the input error naming the first bad row."""
    array = as_array(value, argument, "(N, 4, 4)")
    if array.ndim != 3 or array.shape[1:] != (4, 4):
        raise ShapeError(argument, "(N, 4, 4)", array.shape)
    poses = array.astype(np.float64)
    check_finite_rows(poses.reshape(len(poses), 16), argument)
    rotations = poses[:, :3, :3]
    error = np.max(np.abs(rotations @ rotations.transpose(0, 2, 1) - np.eye(3)), axis=(1, 2))
    bottom = np.all(poses[:, 3] == np.array([0.0, 0.0, 0.0, 1.0]), axis=1)
    det = np.einsum("ni,ni->n", rotations[:, 0], np.cross(rotations[:, 1], rotations[:, 2]))
    bad = ~((error <= POSE_TOLERANCE) & (det > 0.0) & bottom)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(
            f"{argument}[{row}]", "is not a rigid transform (rotation block or last row)"
        )
    return poses


def _model_poses(arm: SRSArm, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Model flange rotations (N, 3, 3) and positions (N, 3) of world TCP poses."""
    if arm.tool_pose is not None:
        tool = np.array(arm.tool_pose)
        inverse = np.eye(4)
        inverse[:3, :3] = tool[:3, :3].T
        inverse[:3, 3] = -tool[:3, :3].T @ tool[:3, 3]
        poses = poses @ inverse
    rotation, position = poses[:, :3, :3], poses[:, :3, 3]
    if arm.base_pose is not None:
        base = np.array(arm.base_pose)
        rotation = base[:3, :3].T @ rotation
        position = (position - base[:3, 3]) @ base[:3, :3]
    if arm.tip_rotation is not None:
        rotation = rotation @ np.array(arm.tip_rotation).T
    return rotation, position


def _zyz(rotation: np.ndarray, sign: float) -> tuple[np.ndarray, ...]:
    """ZYZ Euler angles (a, b, c) of rotations (N, 3, 3) with sin b of ``sign``; and |sin b|."""
    span = np.hypot(rotation[:, 0, 2], rotation[:, 1, 2])
    a = np.arctan2(sign * rotation[:, 1, 2], sign * rotation[:, 0, 2])
    b = np.arctan2(sign * span, rotation[:, 2, 2])
    c = np.arctan2(sign * rotation[:, 2, 1], -sign * rotation[:, 2, 0])
    return a, b, c, span


def _frames(arm: SRSArm, wrist: np.ndarray, status: np.ndarray) -> tuple[np.ndarray, ...]:
    """u, v, w (N, 3) and r (N,) of model wrist centres; sets the status of degenerate rows."""
    relative = wrist - np.array([0.0, 0.0, arm.d_bs])
    r = np.linalg.norm(relative, axis=1)
    at_shoulder = r <= DEGENERACY * arm.outer_reach
    u = relative / np.where(at_shoulder, 1.0, r)[:, None]
    size = np.hypot(u[:, 0], u[:, 1])
    on_axis = ~at_shoulder & (size <= DEGENERACY)
    status[at_shoulder] = STATUS.index("wrist_at_shoulder")
    status[on_axis] = STATUS.index("reference_plane_undefined")
    normal = np.stack([-u[:, 2] * u[:, 0], -u[:, 2] * u[:, 1], 1.0 - u[:, 2] ** 2], axis=1)
    v = normal / np.where(size > DEGENERACY, size, 1.0)[:, None]
    return u, v, np.cross(u, v), r


def _triangle(arm: SRSArm, r: np.ndarray, status: np.ndarray) -> tuple[np.ndarray, ...]:
    """C4, |S4|, cos a, sin a (N,) for the distances r; sets the status of unreachable rows."""
    d3, d5 = arm.d_se, arm.d_ew
    outer, inner = d3 + d5, abs(d3 - d5)
    free = status == 0
    status[free & (r > outer)] = STATUS.index("out_of_reach")
    status[free & (r < inner)] = STATUS.index("inside_inner_boundary")
    below = np.clip((outer - r) * (outer + r) / (2.0 * d3 * d5), 0.0, 2.0)
    above = np.clip((r - inner) * (r + inner) / (2.0 * d3 * d5), 0.0, 2.0)
    s4 = np.sqrt(below * above)
    status[(status == 0) & (s4 * d5 <= DEGENERACY * d3)] = STATUS.index("elbow_straight")
    c4 = 1.0 - below
    safe_r = np.where(r > 0.0, r, 1.0)
    return c4, s4, (d3 + d5 * c4) / safe_r, d5 * s4 / safe_r


def ik_batch(
    arm: SRSArm,
    poses: ArrayLike,
    arm_angles: ArrayLike,
    branch: Branch,
    *,
    backend: str = "auto",
    threads: int | None = None,
) -> IKBatch:
    """:func:`srsik.position_ik.ik` for poses (N, 4, 4) (world TCP poses, as :meth:`SRSArm.fk_batch`
    returns them) at the arm angles ``arm_angles`` ((N,) or one for all, rad) on ``branch``.

    Args:
        backend: ``"auto"`` (compiled when numba is installed), ``"compiled"`` (numba's
            kernels, ``srsik._kernels.ik_kernels``, rows in parallel) or ``"numpy"`` (the
            vectorised reference); the same angles to round-off.
        threads: compiled backend: the threads, 1 to ``NUMBA_NUM_THREADS``; None chooses
            (:func:`srsik._kernels.batch_threads`: small batches on the calling thread). The
            numpy backend runs on the calling thread (the value is checked all the same).

    Raises:
        InvalidInputError: a bad ``poses`` (naming its first bad row), ``arm_angles`` or
            ``branch`` (an unreachable row is not an error: see :attr:`IKBatch.status`).
        InvalidParameterError: an unknown ``backend`` or ``threads``, or ``"compiled"``
            without numba.
    """
    check_arm(arm)
    check_threads(threads)
    if not use_compiled(backend):
        checked = as_poses(poses, "poses")
        psi = as_values(arm_angles, "arm_angles", len(checked))
        return reference_batch(arm, checked, psi, check_branch(branch))
    array = np.ascontiguousarray(as_array(poses, "poses", "(N, 4, 4)"), dtype=np.float64)
    if array.ndim != 3 or array.shape[1:] != (4, 4):
        raise ShapeError("poses", "(N, 4, 4)", array.shape)
    psi = as_values(arm_angles, "arm_angles", len(array))
    signs = check_branch(branch)
    q, status = run_ik_rows(array, psi, BRANCH_NUMBERS[signs], parameters(arm), threads)
    refused = status == _INVALID_INPUT
    if refused.any():  # the reference check raises, or (a pose at its edge) answers
        as_poses(array, "poses")
        rows = np.flatnonzero(refused)
        again = reference_batch(arm, array[rows], psi[rows], signs)
        q[rows], status[rows] = again.q, again.status
    return IKBatch(q, status)


#: The kernels' code for a row they do not take (``srsik._kernels.ik_kernels.INVALID_INPUT``).
_INVALID_INPUT = len(STATUS)


def reference_batch(arm: SRSArm, poses: np.ndarray, psi: np.ndarray, branch: Branch) -> IKBatch:
    """The NumPy :func:`ik_batch` of checked poses (N, 4, 4) at checked arm angles (N,) on a
    checked branch."""
    signs = [b * arm.joint_signs[j] for b, j in zip(branch, SIGN_JOINTS, strict=True)]
    status = np.zeros(len(poses), dtype=np.int8)
    rotation, position = _model_poses(arm, poses)
    with np.errstate(invalid="ignore", divide="ignore"):
        u, v, w, r = _frames(arm, position - arm.d_wf * rotation[:, :, 2], status)
        c4, s4, cos_a, sin_a = _triangle(arm, r, status)
        cos, sin = np.cos(psi)[:, None], np.sin(psi)[:, None]
        v_psi, w_psi = cos * v + sin * w, cos * w - sin * v
        upper = np.stack(
            [
                signs[1] * (sin_a[:, None] * u - cos_a[:, None] * v_psi),
                -signs[1] * w_psi,
                cos_a[:, None] * u + sin_a[:, None] * v_psi,
            ],
            axis=2,
        )
        q4 = signs[1] * np.arctan2(s4, c4)
        c, s = np.cos(q4)[:, None], np.sin(q4)[:, None]
        turned = np.einsum("nji,njk->nik", upper, rotation)  # R_03^T R_07
        wrist = np.stack(  # Ry(q4)^T R_03^T R_07
            [
                c * turned[:, 0] - s * turned[:, 2],
                turned[:, 1],
                s * turned[:, 0] + c * turned[:, 2],
            ],
            axis=1,
        )
        q1, q2, q3, shoulder_span = _zyz(upper, signs[0])
        q5, q6, q7, wrist_span = _zyz(wrist, signs[2])
        model = np.stack([q1, q2, q3, q4, q5, q6, q7], axis=1)
        theta = np.array(arm.joint_signs) * (model - np.array(arm.joint_offsets))
        q = wrap_into_limits(arm, theta)
        status[(status == 0) & ~(shoulder_span > DEGENERACY)] = STATUS.index("shoulder_singular")
        status[(status == 0) & ~(wrist_span > DEGENERACY)] = STATUS.index("wrist_singular")
    q[status != 0] = np.nan
    return IKBatch(q, status)
