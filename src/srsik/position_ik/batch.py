"""The position IK of :mod:`srsik.position_ik` for many poses at once: :func:`ik_batch` (one
branch), :func:`ik_all_batch` (all eight) and :func:`feasible_arm_angles_batch` (the feasible
arm-angle intervals), each compiled (``srsik._kernels.ik_kernels``, rows in parallel) with a
vectorised NumPy reference beside it.

Every row goes through the same steps as :func:`srsik.position_ik.ik` (``docs/position_ik.md``
section 2), with R_03(psi) built directly from the rotated frame: v(psi) = cos psi v + sin psi w,
w(psi) = cos psi w - sin psi v, R_03 = [s4 (sin a u - cos a v(psi)), -s4 w(psi),
cos a u + sin a v(psi)]; the intervals follow section 3 row by row, on arrays padded with NaN.
A row without an answer is not an exception here: its joints are NaN (its intervals empty) and
its status names the reason (the same names as :class:`srsik.exceptions.UnreachableError`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._kernels import check_threads
from srsik._validation import POSE_TOLERANCE, as_array, as_values, check_finite_rows
from srsik.exceptions import InvalidInputError, ShapeError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import wrap_angle
from srsik.position_ik.arm_angle import DEGENERACY, SIGN_JOINTS
from srsik.position_ik.closed_form import (
    BRANCHES,
    Branch,
    check_branch,
    inside_limits,
    wrap_into_limits,
)
from srsik.position_ik.compiled import (
    BRANCH_NUMBERS,
    parameters,
    run_feasible_rows,
    run_ik_all_rows,
    run_ik_rows,
    use_compiled,
)
from srsik.position_ik.intervals import SINGULAR_SPAN, _limit_values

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
    array = _plain_poses(poses)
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


def _plain_poses(poses: ArrayLike) -> np.ndarray:
    """``poses`` as a C-contiguous float64 (N, 4, 4) array for the kernels (which check the
    rows themselves), or the shape or dtype error."""
    array = np.ascontiguousarray(as_array(poses, "poses", "(N, 4, 4)"), dtype=np.float64)
    if array.ndim != 3 or array.shape[1:] != (4, 4):
        raise ShapeError("poses", "(N, 4, 4)", array.shape)
    return array


def _geometry(arm: SRSArm, poses: np.ndarray, status: np.ndarray) -> tuple[np.ndarray, ...]:
    """R_07 (N, 3, 3), u, v, w (N, 3), C4, |S4|, cos a, sin a (N,) of checked poses (N, 4, 4);
    sets the status of the rows without an answer."""
    rotation, position = _model_poses(arm, poses)
    u, v, w, r = _frames(arm, position - arm.d_wf * rotation[:, :, 2], status)
    c4, s4, cos_a, sin_a = _triangle(arm, r, status)
    return rotation, u, v, w, c4, s4, cos_a, sin_a


def _model_signs(arm: SRSArm, branch: Branch) -> list[int]:
    """The model signs of sin q2, sin q4, sin q6 on ``branch``."""
    return [b * arm.joint_signs[j] for b, j in zip(branch, SIGN_JOINTS, strict=True)]


def _rotations(
    geometry: tuple[np.ndarray, ...], elbow: int, psi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R_03(psi), R_47(psi) (N, 3, 3) and the model q4 (N,) for the model elbow sign ``elbow``
    (R_03 and R_47 depend on the elbow sign only)."""
    rotation, u, v, w, c4, s4, cos_a, sin_a = geometry
    cos, sin = np.cos(psi)[:, None], np.sin(psi)[:, None]
    v_psi, w_psi = cos * v + sin * w, cos * w - sin * v
    upper = np.stack(
        [
            elbow * (sin_a[:, None] * u - cos_a[:, None] * v_psi),
            -elbow * w_psi,
            cos_a[:, None] * u + sin_a[:, None] * v_psi,
        ],
        axis=2,
    )
    q4 = elbow * np.arctan2(s4, c4)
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
    return upper, wrist, q4


def _joints(
    arm: SRSArm,
    upper: np.ndarray,
    wrist: np.ndarray,
    q4: np.ndarray,
    signs: list[int],
    status: np.ndarray,
) -> np.ndarray:
    """The robot's joint angles (N, 7) of R_03, R_47 and q4 with the model signs of sin q2 and
    sin q6 ``signs[0]``, ``signs[2]``; sets the status of the rows singular on them."""
    q1, q2, q3, shoulder_span = _zyz(upper, signs[0])
    q5, q6, q7, wrist_span = _zyz(wrist, signs[2])
    model = np.stack([q1, q2, q3, q4, q5, q6, q7], axis=1)
    theta = np.array(arm.joint_signs) * (model - np.array(arm.joint_offsets))
    q = wrap_into_limits(arm, theta)
    status[(status == 0) & ~(shoulder_span > DEGENERACY)] = STATUS.index("shoulder_singular")
    status[(status == 0) & ~(wrist_span > DEGENERACY)] = STATUS.index("wrist_singular")
    q[status != 0] = np.nan
    return q


def reference_batch(arm: SRSArm, poses: np.ndarray, psi: np.ndarray, branch: Branch) -> IKBatch:
    """The NumPy :func:`ik_batch` of checked poses (N, 4, 4) at checked arm angles (N,) on a
    checked branch."""
    signs = _model_signs(arm, branch)
    status = np.zeros(len(poses), dtype=np.int8)
    with np.errstate(invalid="ignore", divide="ignore"):
        geometry = _geometry(arm, poses, status)
        upper, wrist, q4 = _rotations(geometry, signs[1], psi)
        q = _joints(arm, upper, wrist, q4, signs, status)
    return IKBatch(q, status)


# ------------------------------------------------------------------ all eight branches
@dataclass(frozen=True)
class IKAllBatch:
    """Joint angles of many poses on all eight branches.

    Attributes:
        q: (N, 8, 7) robot joint angles, rad, the branches in the order of
            :data:`srsik.position_ik.BRANCHES`, each wrapped as by :func:`srsik.position_ik.ik`;
            NaN where there is no answer.
        status: (N, 8) int8 codes into :data:`STATUS` (0: ``"ok"``): the pose's reason on all
            eight branches of a pose without an answer, ``"shoulder_singular"`` or
            ``"wrist_singular"`` on a branch undefined at the arm angle (those
            :func:`srsik.position_ik.ik_all` leaves out).
    """

    q: np.ndarray
    status: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(N, 8) bool: the branches with an answer."""
        return self.status == 0

    def reasons(self) -> list[list[str]]:
        """The status names of every row, per branch."""
        return [[STATUS[int(code)] for code in row] for row in self.status]

    def solutions(self, row: int) -> list[tuple[Branch, np.ndarray]]:
        """Row ``row`` as :func:`srsik.position_ik.ik_all` returns it: (branch, q) pairs of the
        branches with an answer, in the order of :data:`srsik.position_ik.BRANCHES` (empty for
        a pose without an answer)."""
        return [(b, self.q[row, k]) for k, b in enumerate(BRANCHES) if self.status[row, k] == 0]


def ik_all_batch(
    arm: SRSArm,
    poses: ArrayLike,
    arm_angles: ArrayLike,
    *,
    backend: str = "auto",
    threads: int | None = None,
) -> IKAllBatch:
    """:func:`srsik.position_ik.ik_all` for poses (N, 4, 4) (world TCP poses) at the arm angles
    ``arm_angles`` ((N,) or one for all, rad): every branch of every pose.

    Args:
        backend: ``"auto"`` (compiled when numba is installed), ``"compiled"`` (numba's
            kernels, rows in parallel) or ``"numpy"`` (the vectorised reference); the same
            angles to round-off.
        threads: as :func:`ik_batch`.

    Raises:
        InvalidInputError: a bad ``poses`` (naming its first bad row) or ``arm_angles`` (a row
            without an answer is not an error: see :attr:`IKAllBatch.status`).
        InvalidParameterError: an unknown ``backend`` or ``threads``, or ``"compiled"``
            without numba.
    """
    check_arm(arm)
    check_threads(threads)
    if not use_compiled(backend):
        checked = as_poses(poses, "poses")
        psi = as_values(arm_angles, "arm_angles", len(checked))
        return reference_all_batch(arm, checked, psi)
    array = _plain_poses(poses)
    psi = as_values(arm_angles, "arm_angles", len(array))
    q, status = run_ik_all_rows(array, psi, parameters(arm), threads)
    refused = (status == _INVALID_INPUT).any(axis=1)
    if refused.any():  # the reference check raises, or (a pose at its edge) answers
        as_poses(array, "poses")
        rows = np.flatnonzero(refused)
        again = reference_all_batch(arm, array[rows], psi[rows])
        q[rows], status[rows] = again.q, again.status
    return IKAllBatch(q, status)


def reference_all_batch(arm: SRSArm, poses: np.ndarray, psi: np.ndarray) -> IKAllBatch:
    """The NumPy :func:`ik_all_batch` of checked poses (N, 4, 4) at checked arm angles (N,)."""
    rows = len(poses)
    q, status = np.empty((rows, 8, 7)), np.zeros((rows, 8), dtype=np.int8)
    pose_status = np.zeros(rows, dtype=np.int8)
    with np.errstate(invalid="ignore", divide="ignore"):
        geometry = _geometry(arm, poses, pose_status)
        rotations = {}
        for elbow in (1, -1):  # the geometry once, R_03 and R_47 once per elbow sign
            rotations[elbow] = _rotations(geometry, elbow * arm.joint_signs[3], psi)
        for k, signs in enumerate(BRANCHES):
            column = pose_status.copy()
            upper, wrist, q4 = rotations[signs[1]]
            q[:, k] = _joints(arm, upper, wrist, q4, _model_signs(arm, signs), column)
            status[:, k] = column
    return IKAllBatch(q, status)


# ------------------------------------------------------------------ the feasible intervals
@dataclass(frozen=True)
class FeasibleBatch:
    """The feasible arm-angle intervals of many poses on one branch, flat: the intervals of row
    i are (starts[j], ends[j]) for j in offsets[i] .. offsets[i + 1] - 1, each row's as
    :func:`srsik.position_ik.feasible_arm_angles` returns them (sorted, disjoint, within
    [-pi, pi]).

    Attributes:
        starts, ends: (M,) the interval ends, rad, of all rows one after the other.
        offsets: (N + 1,) int64, offsets[0] = 0, offsets[N] = M.
        status: (N,) int8 codes into :data:`STATUS` (0: ``"ok"``, possibly with no interval:
            every arm angle puts a joint outside its limits); a row without an answer has no
            interval and its pose's reason.
    """

    starts: np.ndarray
    ends: np.ndarray
    offsets: np.ndarray
    status: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(N,) bool: the rows with an answer (possibly the empty set)."""
        return self.status == 0

    @property
    def counts(self) -> np.ndarray:
        """(N,) the number of intervals of every row."""
        return np.diff(self.offsets)

    def reasons(self) -> list[str]:
        """The status name of every row."""
        return [STATUS[int(code)] for code in self.status]

    def intervals(self, row: int) -> list[tuple[float, float]]:
        """Row ``row``'s intervals as :func:`srsik.position_ik.feasible_arm_angles` returns
        them: (low, high) pairs, rad."""
        span = slice(int(self.offsets[row]), int(self.offsets[row + 1]))
        return list(zip(self.starts[span].tolist(), self.ends[span].tolist(), strict=True))


def _flat(intervals: np.ndarray, counts: np.ndarray, status: np.ndarray) -> FeasibleBatch:
    """The :class:`FeasibleBatch` of the intervals (M, 2) of all rows and their counts (N,)."""
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return FeasibleBatch(
        np.ascontiguousarray(intervals[:, 0]),
        np.ascontiguousarray(intervals[:, 1]),
        offsets,
        status,
    )


def feasible_arm_angles_batch(
    arm: SRSArm,
    poses: ArrayLike,
    branch: Branch,
    *,
    backend: str = "auto",
    threads: int | None = None,
) -> FeasibleBatch:
    """:func:`srsik.position_ik.feasible_arm_angles` for poses (N, 4, 4) (world TCP poses) on
    ``branch``: per row the arm angles at which every joint is inside ``arm.position_limits``.

    Args:
        backend: ``"auto"`` (compiled when numba is installed), ``"compiled"`` (numba's
            kernels, rows in parallel) or ``"numpy"`` (the vectorised reference); the same
            intervals to round-off.
        threads: as :func:`ik_batch`.

    Raises:
        InvalidInputError: a bad ``poses`` (naming its first bad row) or ``branch`` (a pose
            without an answer is not an error: see :attr:`FeasibleBatch.status`).
        InvalidParameterError: an unknown ``backend`` or ``threads``, or ``"compiled"``
            without numba.
    """
    check_arm(arm)
    check_threads(threads)
    if not use_compiled(backend):
        return reference_feasible_batch(arm, as_poses(poses, "poses"), check_branch(branch))
    array = _plain_poses(poses)
    signs = check_branch(branch)
    intervals, counts = run_feasible_rows(array, BRANCH_NUMBERS[signs], parameters(arm), threads)
    status = np.where(counts < 0, -counts, 0).astype(np.int8)
    counts = np.maximum(counts, 0)
    refused = status == _INVALID_INPUT
    if refused.any():  # the reference check raises, or (a pose at its edge) answers
        as_poses(array, "poses")
        rows = np.flatnonzero(refused)
        again = reference_feasible_batch(arm, array[rows], signs)
        split = np.split(intervals, np.cumsum(counts)[:-1])
        for k, row in enumerate(rows):
            piece = slice(int(again.offsets[k]), int(again.offsets[k + 1]))
            split[row] = np.stack([again.starts[piece], again.ends[piece]], axis=1)
            counts[row], status[row] = again.counts[k], again.status[k]
        intervals = np.concatenate(split) if split else intervals
    return _flat(intervals, counts, status)


def _sinusoid_roots(coefficients: np.ndarray) -> np.ndarray:
    """Per row of (a, b, c) (N, 3), the psi in (-pi, pi] with a sin psi + b cos psi + c = 0:
    (N, 2), NaN where there is none."""
    a, b, c = coefficients[:, 0], coefficients[:, 1], coefficients[:, 2]
    amplitude = np.hypot(a, b)
    phase = np.arctan2(a, b)
    spread = np.arccos(np.clip(-c / amplitude, -1.0, 1.0))
    roots = wrap_angle(np.stack([phase - spread, phase + spread], axis=1))
    roots[(amplitude == 0.0) | ~(np.abs(c) <= amplitude)] = np.nan
    return roots


def _singular_points(terms: np.ndarray) -> np.ndarray:
    """Per row, the psi where X = R_22 of terms (N, 3, 3, 3) reaches +-1 (N, 2), NaN where not."""
    a, b, c = terms[:, 0, 2, 2], terms[:, 1, 2, 2], terms[:, 2, 2, 2]
    phase = np.arctan2(a, b)
    psi = np.stack([phase, phase + np.pi], axis=1)
    value = a[:, None] * np.sin(psi) + b[:, None] * np.cos(psi) + c[:, None]
    singular = np.sqrt(np.maximum(0.0, 1.0 - value * value)) <= SINGULAR_SPAN
    return np.where(singular, wrap_angle(psi), np.nan)


def _crossings(arm: SRSArm, terms: np.ndarray, start: int) -> list[np.ndarray]:
    """The limit crossings (N, 2) of the three joints of terms (N, 3, 3, 3), the first of them
    model joint ``start`` (``srsik.position_ik.intervals`` section 3)."""
    points = []
    for offset in range(3):
        for m in _limit_values(arm, start + offset):
            cos, sin = np.cos(m), np.sin(m)
            if offset == 1:  # X = R_22 = cos m
                coefficients = terms[:, :, 2, 2] - np.array([0.0, 0.0, cos])
            elif offset == 0:  # atan2(R_12, R_02)
                coefficients = terms[:, :, 1, 2] * cos - terms[:, :, 0, 2] * sin
            else:  # atan2(R_21, -R_20)
                coefficients = terms[:, :, 2, 1] * cos + terms[:, :, 2, 0] * sin
            points.append(_sinusoid_roots(coefficients))
    return points


def _terms(geometry: tuple[np.ndarray, ...], elbow: int) -> tuple[np.ndarray, ...]:
    """A, B, C of R_03(psi) and of R_47(psi) (N, 3, 3, 3) each and the model q4 (N,) for the
    model elbow sign ``elbow`` (``docs/position_ik.md`` section 2 step 4)."""
    rotation, u, v, w, c4, s4, cos_a, sin_a = geometry
    upper = np.stack(
        [
            elbow * (sin_a[:, None] * u - cos_a[:, None] * v),
            -elbow * w,
            cos_a[:, None] * u + sin_a[:, None] * v,
        ],
        axis=2,
    )
    zero = np.zeros(len(u))
    skew = np.stack(
        [
            np.stack([zero, -u[:, 2], u[:, 1]], axis=1),
            np.stack([u[:, 2], zero, -u[:, 0]], axis=1),
            np.stack([-u[:, 1], u[:, 0], zero], axis=1),
        ],
        axis=1,
    )
    along = u[:, :, None] * u[:, None, :]
    shoulder = np.stack([skew @ upper, upper - along @ upper, along @ upper], axis=1)
    q4 = elbow * np.arctan2(s4, c4)
    c, s = np.cos(q4), np.sin(q4)
    elbow_t = np.zeros((len(u), 3, 3))  # Ry(q4)^T
    elbow_t[:, 0, 0], elbow_t[:, 0, 2], elbow_t[:, 1, 1] = c, -s, 1.0
    elbow_t[:, 2, 0], elbow_t[:, 2, 2] = s, c
    wrist = elbow_t[:, None] @ shoulder.transpose(0, 1, 3, 2) @ rotation[:, None]
    return shoulder, wrist, q4


def reference_feasible_batch(arm: SRSArm, poses: np.ndarray, branch: Branch) -> FeasibleBatch:
    """The NumPy :func:`feasible_arm_angles_batch` of checked poses (N, 4, 4) on a checked
    branch."""
    rows = len(poses)
    signs = _model_signs(arm, branch)
    status = np.zeros(rows, dtype=np.int8)
    with np.errstate(invalid="ignore", divide="ignore"):
        geometry = _geometry(arm, poses, status)
        shoulder, wrist, q4 = _terms(geometry, signs[1])
        elbow = np.zeros((rows, 7))
        elbow[:, 3] = arm.joint_signs[3] * (q4 - arm.joint_offsets[3])
        if arm.position_limits is None:
            elbow_inside = np.ones(rows, dtype=bool)
        else:
            lower, upper = arm.position_limits[3]
            theta4 = wrap_into_limits(arm, elbow)[:, 3]
            elbow_inside = (lower <= theta4) & (theta4 <= upper)
        singular = np.concatenate([_singular_points(shoulder), _singular_points(wrist)], axis=1)
        points = _crossings(arm, shoulder, 0) + _crossings(arm, wrist, 4)
        ends = np.full((rows, 2), np.pi)
        ends[:, 0] = -np.pi
        edges = np.sort(np.clip(np.concatenate([ends, *points, singular], axis=1), -np.pi, np.pi))
        repeated = np.zeros(edges.shape, dtype=bool)  # np.unique row by row, NaN to the end
        repeated[:, 1:] = edges[:, 1:] == edges[:, :-1]
        edges = np.sort(np.where(repeated, np.nan, edges), axis=1)
        low, high = edges[:, :-1], edges[:, 1:]
        middles = 0.5 * (low + high)  # NaN past the row's last piece
        sin, cos = np.sin(middles)[:, :, None, None], np.cos(middles)[:, :, None, None]
        first = sin * shoulder[:, None, 0] + cos * shoulder[:, None, 1] + shoulder[:, None, 2]
        last = sin * wrist[:, None, 0] + cos * wrist[:, None, 1] + wrist[:, None, 2]
        pieces = middles.shape[1]
        model = np.empty((rows, pieces, 7))
        spans = np.empty((rows, pieces, 2))
        for start, rotation, sign, column in ((0, first, signs[0], 0), (4, last, signs[2], 1)):
            span = np.hypot(rotation[..., 0, 2], rotation[..., 1, 2])
            model[..., start] = np.arctan2(sign * rotation[..., 1, 2], sign * rotation[..., 0, 2])
            model[..., start + 1] = np.arctan2(sign * span, rotation[..., 2, 2])
            model[..., start + 2] = np.arctan2(
                sign * rotation[..., 2, 1], -sign * rotation[..., 2, 0]
            )
            spans[..., column] = span
        model[..., 3] = q4[:, None]
        theta = np.array(arm.joint_signs) * (model - np.array(arm.joint_offsets))
        wrapped = wrap_into_limits(arm, theta.reshape(-1, 7))  # as SelfMotion.robot_joints
        inside = inside_limits(arm, wrapped).reshape(rows, pieces)
        feasible = inside & np.all(spans > 0.0, axis=2) & ~np.isnan(high)
        feasible &= ((status == 0) & elbow_inside)[:, None]
        # Feasible neighbours merged, except across a point where the branch is undefined.
        at_singular = np.any(low[:, :, None] == singular[:, None, :], axis=2)
        before = np.zeros_like(feasible)
        before[:, 1:] = feasible[:, :-1]
        opens = feasible & ~(before & ~at_singular)
        after = np.zeros_like(feasible)
        after[:, :-1] = feasible[:, 1:] & ~at_singular[:, 1:]
        closes = feasible & ~after
    intervals = np.stack([low[opens], high[closes]], axis=1)
    return _flat(intervals, opens.sum(axis=1), status)
