"""Per-pose records of a workspace map: for each pose and each of the eight branches, the exact
feasible arm-angle set's size, the best arm angle, and the conditioning there (``docs/maps.md``).

Built on the compiled batch position IK (:func:`srsik.position_ik.feasible_arm_angles_batch`,
:func:`srsik.position_ik.ik_batch`) and the arm's batched Jacobian. Joint angles are in the
robot's convention, poses in the world frame (what :meth:`srsik.SRSArm.fk` returns), the
branches in the order of :data:`srsik.position_ik.BRANCHES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_array
from srsik.exceptions import ShapeError
from srsik.model.arm import SRSArm, check_arm
from srsik.position_ik import BRANCHES, FeasibleBatch, feasible_arm_angles_batch, ik_batch

#: The per-branch fields of :class:`PoseRecords`, each (N, 8).
BRANCH_FIELDS = (
    "reachable",
    "width",
    "widest",
    "widest_start",
    "arm_angle",
    "sigma_min",
    "interval_count",
)
#: The per-pose fields of :class:`PoseRecords`, each (N,).
POSE_FIELDS = ("status", "elbow_margin", "elbow_distance", "best_branch")

#: sigma_min within this much (relative, absolute below 1) of the largest is a tie.
SIGMA_TIE = 1e-9
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class PoseRecords:
    """What a map knows about N poses (``docs/maps.md`` section 2).

    Per pose and branch, (N, 8), the branches in the order of
    :data:`srsik.position_ik.BRANCHES`:

    Attributes:
        reachable: bool, the branch reaches the pose with every joint inside its limits at
            some arm angle (the feasible set is not empty).
        width: total width of the feasible arm-angle set, rad (0 where not reachable).
        widest: width of its widest interval, rad; an interval through psi = +-pi counts as
            one (the two pieces :func:`srsik.position_ik.feasible_arm_angles` returns joined).
        widest_start: where the widest interval starts, rad, in [-pi, pi]; it ends at
            ``widest_start + widest`` (beyond pi where it wraps). NaN where not reachable.
        arm_angle: the best arm angle, rad, in (-pi, pi]: the middle of the widest interval
            (the farthest any arm angle of the set gets from an end). NaN where not reachable.
        sigma_min: smallest singular value of the (6, 7) world Jacobian (``SRSArm.jacobian``,
            metres and dimensionless columns mixed as that Jacobian has them) at ``q`` there.
        interval_count: int8, the number of intervals (a wrapping one counted once).
        q: (N, 8, 7) robot joint angles at ``arm_angle``, rad; NaN where not reachable.

    Per pose, (N,):

    Attributes:
        status: int8 codes of ``srsik.position_ik.batch.STATUS`` (0: the wrist centre has an
            elbow triangle; else why not, e.g. out of reach).
        elbow_margin: |S4| = |sin q4| of every configuration reaching the pose (q4 is fixed
            by the shoulder-wrist distance, so the same on every branch and at every arm
            angle); NaN where ``status`` is not 0.
        elbow_distance: signed distance of the wrist centre from the nearer elbow boundary
            (the spheres |W - S| = d_se + d_ew and |d_se - d_ew|), metres: > 0 inside the
            shell, < 0 outside.
        best_branch: int8 index into :data:`srsik.position_ik.BRANCHES` of the reachable
            branch with the widest interval (ties: the larger ``sigma_min``, then the lower
            index); -1 where no branch reaches the pose.
        intervals: the eight :class:`srsik.position_ik.FeasibleBatch` (one per branch): the
            feasible sets themselves.
    """

    reachable: np.ndarray
    width: np.ndarray
    widest: np.ndarray
    widest_start: np.ndarray
    arm_angle: np.ndarray
    sigma_min: np.ndarray
    interval_count: np.ndarray
    q: np.ndarray
    status: np.ndarray
    elbow_margin: np.ndarray
    elbow_distance: np.ndarray
    best_branch: np.ndarray
    intervals: tuple[FeasibleBatch, ...]

    def __len__(self) -> int:
        return len(self.status)


def pose_records(arm: SRSArm, poses: ArrayLike, *, threads: int | None = None) -> PoseRecords:
    """The :class:`PoseRecords` of world TCP poses (N, 4, 4) of ``arm``, on all eight branches.

    Args:
        threads: numba threads of the batch kernels (None: ``srsik._kernels.batch_threads``
            chooses); the results are the same bits for any count.

    Raises:
        InvalidInputError: a bad ``poses`` (not (N, 4, 4) real, a row that is not a rigid
            transform, named by its index).
        InvalidParameterError: a bad ``threads``.
    """
    check_arm(arm)
    array = poses_array(poses)
    count = len(array)
    fields = {name: np.zeros((count, 8)) for name in ("width", "widest")}
    start = np.full((count, 8), np.nan)
    counts = np.zeros((count, 8), dtype=np.int8)
    sets, status = [], np.zeros(count, dtype=np.int8)
    for k, signs in enumerate(BRANCHES):
        feasible = feasible_arm_angles_batch(arm, array, signs, threads=threads)
        sets.append(feasible)
        if k == 0:
            status = feasible.status.copy()
        summary = interval_summary(feasible)
        fields["width"][:, k], fields["widest"][:, k], start[:, k], counts[:, k] = summary
    reachable = counts > 0
    best = np.where(reachable, _wrap(start + 0.5 * fields["widest"]), np.nan)
    q, sigma = _at_best(arm, array, best, reachable, threads)
    margin, distance = elbow_measures(arm, array)
    margin[status != 0] = np.nan
    return PoseRecords(
        reachable=reachable,
        width=fields["width"],
        widest=fields["widest"],
        widest_start=start,
        arm_angle=best,
        sigma_min=sigma,
        interval_count=counts,
        q=q,
        status=status,
        elbow_margin=margin,
        elbow_distance=distance,
        best_branch=best_branch(reachable, fields["widest"], sigma),
        intervals=tuple(sets),
    )


def poses_array(poses: ArrayLike) -> np.ndarray:
    """``poses`` as a C-contiguous float64 (N, 4, 4) array (the rows are checked by the IK)."""
    array = as_array(poses, "poses", "(N, 4, 4)")
    if array.ndim != 3 or array.shape[1:] != (4, 4):
        raise ShapeError("poses", "(N, 4, 4)", array.shape)
    return np.ascontiguousarray(array, dtype=np.float64)


def interval_summary(
    feasible: FeasibleBatch,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per row of ``feasible``: (total width, widest width, widest start, interval count), the
    pieces (low, pi) and (-pi, high) of a set through psi = pi joined into one interval
    (low, high + 2 pi). Rows without an interval: 0, 0, NaN, 0."""
    rows = len(feasible.status)
    lengths = feasible.ends - feasible.starts
    counts = feasible.counts.copy()
    total = np.zeros(rows)
    has = counts > 0
    np.add.at(total, np.repeat(np.arange(rows), counts), lengths)
    first, last = feasible.offsets[:-1], feasible.offsets[1:] - 1
    safe_first, safe_last = np.where(has, first, 0), np.where(has, last, 0)
    starts = feasible.starts
    wraps = (
        (
            has
            & (counts >= 2)
            & (starts[safe_first] == -math.pi)
            & (feasible.ends[safe_last] == math.pi)
        )
        if len(starts)
        else np.zeros(rows, dtype=bool)
    )
    widths = lengths.copy()
    begins = starts.copy()
    joined = np.flatnonzero(wraps)
    widths[last[joined]] += widths[first[joined]]  # the last piece continues past pi
    widths[first[joined]] = -1.0  # the first piece is part of it
    widest = np.zeros(rows)
    begin = np.full(rows, np.nan)
    if len(widths):
        order = np.lexsort((np.arange(len(widths)), -widths, np.repeat(np.arange(rows), counts)))
        head = order[first[has]]  # per row, its widest piece (the first such on a tie)
        widest[has], begin[has] = widths[head], begins[head]
    counts[joined] -= 1
    return total, widest, begin, counts.astype(np.int8)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi] (NaN stays NaN)."""
    return math.pi - np.mod(math.pi - angle, _TWO_PI)


def _at_best(
    arm: SRSArm,
    poses: np.ndarray,
    best: np.ndarray,
    reachable: np.ndarray,
    threads: int | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (N, 8, 7) at the best arm angles and sigma_min (N, 8) of the Jacobian
    there; NaN where not reachable."""
    count = len(poses)
    q = np.full((count, 8, 7), np.nan)
    sigma = np.full((count, 8), np.nan)
    for k, signs in enumerate(BRANCHES):
        rows = np.flatnonzero(reachable[:, k])
        if len(rows):
            solved = ik_batch(arm, poses[rows], best[rows, k], signs, threads=threads)
            q[rows, k] = solved.q
    rows, branches = np.nonzero(reachable)
    if len(rows):
        sigma[rows, branches] = smallest_singular_values(arm.jacobian_batch(q[rows, branches]))
    return q, sigma


def smallest_singular_values(jacobians: np.ndarray) -> np.ndarray:
    """sigma_min of Jacobians (M, 6, 7): the square root of the smallest eigenvalue of
    J J^T (6, 6), clipped at 0 (round-off can make it slightly negative)."""
    gram = jacobians @ jacobians.transpose(0, 2, 1)
    return np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, 0], 0.0))


def elbow_measures(arm: SRSArm, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|S4| (N,) and the signed distance (N,), metres, of the wrist centre from the nearer
    elbow boundary, of world TCP poses (N, 4, 4): r = |W - S| with W = p_f - d_wf z_f."""
    flange = poses if arm.tool_pose is None else poses @ _inverse(np.array(arm.tool_pose))
    rotation = flange[:, :3, :3]
    if arm.tip_rotation is not None:
        rotation = rotation @ np.array(arm.tip_rotation).T
    wrist = flange[:, :3, 3] - arm.d_wf * rotation[:, :, 2]
    r = np.linalg.norm(wrist - arm.shoulder, axis=1)
    outer, inner = arm.outer_reach, arm.inner_reach
    product = 2.0 * arm.d_se * arm.d_ew
    with np.errstate(invalid="ignore"):
        below = (outer - r) * (outer + r) / product  # 1 - C4, accurate near the boundaries
        above = (r - inner) * (r + inner) / product  # 1 + C4
        margin = np.sqrt(below * above)
    return margin, np.minimum(outer - r, r - inner)


def _inverse(transform: np.ndarray) -> np.ndarray:
    """The inverse (4, 4) of a rigid transform."""
    inverse = np.eye(4)
    inverse[:3, :3] = transform[:3, :3].T
    inverse[:3, 3] = -transform[:3, :3].T @ transform[:3, 3]
    return inverse


def best_branch(reachable: np.ndarray, widest: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Per row, the index (int8) of the reachable branch with the widest interval, ties broken
    by the larger sigma_min (values within :data:`SIGMA_TIE` of the largest count as equal:
    branches a wrist or shoulder flip apart have the same singular values, and only round-off
    tells them apart), then the lower index; -1 where none is reachable."""
    width = np.where(reachable, widest, -np.inf)
    top = reachable & (width == width.max(axis=1, keepdims=True))
    score = np.where(top, np.nan_to_num(sigma, nan=-1.0), -np.inf)
    high = score.max(axis=1, keepdims=True)
    near = top & (score >= high - SIGMA_TIE * np.maximum(np.abs(high), 1.0))
    choice = np.argmax(near, axis=1).astype(np.int8)
    return np.where(reachable.any(axis=1), choice, np.int8(-1)).astype(np.int8)
