"""Position-level IK along a pose sequence: continuous joints, the arm angle followed, the
shoulder and wrist branches kept and the elbow branch changed where the sequence passes the
elbow boundary S4 = 0 (``docs/position_ik.md`` section 7).

At a passage the wrist centre touches the outer (or inner) boundary and comes back; the joints
move continuously through q4 = 0 (or pi) onto the other elbow branch, as the velocity-level
singularity-consistent solver does on a tangent contact. The upper-arm frame R_03 and R_47 are
continuous there, so the shoulder and wrist signs are kept, but srsik's arm angle (the
direction of the elbow's offset from the shoulder-wrist line) jumps by pi: at S4 = 0,
R_03 = Rot(u, psi) [-s4 cos a v, -s4 w, cos a u] on the elbow sign s4, which is the same
frame on the other sign only at psi + pi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_array, as_scalar, as_values, as_vector
from srsik.exceptions import InvalidInputError, InvalidParameterError, UnreachableError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import wrap_angle
from srsik.position_ik.arm_angle import branch as branch_of
from srsik.position_ik.batch import STATUS, as_poses, ik_batch
from srsik.position_ik.closed_form import Branch, check_branch

_TWO_PI = 2.0 * math.pi

#: The arm-angle conventions :func:`ik_path` accepts.
CONVENTIONS = ("continued", "srsik")

#: Default step bounds of :func:`ik_path`: the TCP position step as a fraction of the outer
#: reach d_se + d_ew, the TCP rotation step (rad), the arm-angle step (rad) and the joint
#: step (rad) between consecutive samples.
MAX_POSITION_STEP = 0.05
MAX_ROTATION_STEP = 0.1
MAX_ARM_ANGLE_STEP = math.pi / 4.0
MAX_JOINT_STEP = 0.5


@dataclass(frozen=True)
class IKPath:
    """The joint path of :func:`ik_path`, N samples.

    Attributes:
        q: (N, 7) robot joint angles, rad, continuous from sample to sample (no 2 pi jumps).
        branches: (N, 3) int (shoulder, elbow, wrist) signs of every sample
            (:func:`srsik.position_ik.branch` of ``q[k]``); the shoulder and wrist columns are
            constant.
        arm_angles: (N,) srsik's arm angle of every sample (:func:`srsik.position_ik.arm_angle`
            of ``q[k]``), in (-pi, pi]; it jumps by pi at each elbow change.
        elbow_changes: The samples k >= 1 whose elbow sign differs from sample k - 1's (the
            passage of S4 = 0 lies between k - 1 and k).
        max_joint_step: The largest |q[k] - q[k - 1]| over samples and joints, rad.
    """

    q: np.ndarray
    branches: np.ndarray
    arm_angles: np.ndarray
    elbow_changes: tuple[int, ...]
    max_joint_step: float


def _near(candidate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``candidate`` with each entry moved by a multiple of 2 pi to the nearest of
    ``reference``."""
    return reference - wrap_angle(reference - candidate)


def _start(arm: SRSArm, start: ArrayLike) -> tuple[Branch, np.ndarray | None]:
    """The start branch and the start configuration (None when a branch is given)."""
    array = as_array(start, "start", "(3,) branch or (7,) configuration")
    if array.shape == (3,):
        try:
            return check_branch(start), None
        except InvalidInputError as error:
            raise InvalidInputError("start", str(error).split(": ", 1)[1]) from None
    if array.shape != (7,):
        raise InvalidInputError(
            "start",
            f"must be a (shoulder, elbow, wrist) branch (3,) or a configuration q0 (7,), "
            f"got shape {array.shape}",
        )
    q0 = as_vector(array, "start", (7,))
    try:
        return branch_of(arm, q0), q0
    except InvalidInputError as error:  # a sign joint at sin = 0: no branch to keep
        raise InvalidInputError("start", str(error).split(": ", 1)[1]) from None


def _check_steps(poses: np.ndarray, position_step: float, rotation_step: float) -> None:
    """Refuse a pose sequence whose TCP position or rotation steps exceed the bounds."""
    if len(poses) < 2:
        return
    moves = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
    chords = np.linalg.norm(np.diff(poses[:, :3, :3], axis=0), axis=(1, 2))
    turns = 2.0 * np.arcsin(np.minimum(chords / (2.0 * math.sqrt(2.0)), 1.0))
    for steps, bound, unit, what in (
        (moves, position_step, "m", "position"),
        (turns, rotation_step, "rad", "rotation"),
    ):
        k = int(np.argmax(steps))
        if steps[k] > bound:
            raise InvalidInputError(
                "poses",
                f"the sequence jumps: the TCP {what} step from sample {k} to {k + 1} is "
                f"{steps[k]:.6g} {unit}, beyond the bound {bound:.6g} {unit} (sample the path "
                "more finely)",
            )


def _unreachable(row: int, status: int) -> UnreachableError:
    reason = STATUS[status]
    return UnreachableError(
        "poses",
        reason,
        f"sample {row} has no configuration on the path's branch ({reason}; see "
        "srsik.position_ik.ik for this pose)",
        (("sample", float(row)),),
    )


def _fit_limits(arm: SRSArm, q: np.ndarray) -> np.ndarray:
    """Shift each joint's whole track (N,) by the multiple of 2 pi of smallest magnitude that
    puts every sample inside the joint's limits; where none does, by the one that puts the
    most samples inside (ties: the smallest magnitude, then the lower)."""
    if arm.position_limits is None:
        return q
    out = q.copy()
    limits = zip(np.asarray(arm.lower_limits), np.asarray(arm.upper_limits), strict=True)
    for j, (lower, upper) in enumerate(limits):
        low, high = float(q[:, j].min()), float(q[:, j].max())
        if lower <= low and high <= upper:
            continue
        first = math.ceil((lower - high) / _TWO_PI) if math.isfinite(lower) else -8
        last = math.floor((upper - low) / _TWO_PI) if math.isfinite(upper) else 8
        shifts = sorted(range(max(first, -8), min(last, 8) + 1), key=lambda m: (abs(m), m))
        best, count = 0, -1
        for m in shifts:
            track = q[:, j] + _TWO_PI * m
            inside = int(np.count_nonzero((track >= lower) & (track <= upper)))
            if inside > count:
                best, count = m, inside
            if inside == len(track):
                break
        out[:, j] = q[:, j] + _TWO_PI * best
    return out


def ik_path(
    arm: SRSArm,
    poses: ArrayLike,
    arm_angles: ArrayLike,
    start: ArrayLike,
    *,
    convention: str = "continued",
    max_position_step: float | None = None,
    max_rotation_step: float = MAX_ROTATION_STEP,
    max_arm_angle_step: float = MAX_ARM_ANGLE_STEP,
    max_joint_step: float = MAX_JOINT_STEP,
    backend: str = "auto",
) -> IKPath:
    """The continuous joint path through the TCP poses ``poses`` (N, 4, 4) (world, as
    :meth:`SRSArm.fk` returns them) at the arm angles ``arm_angles`` (rad, one or (N,)).

    Every sample is :func:`srsik.position_ik.ik`'s closed form on the start's shoulder and
    wrist signs; the elbow sign changes where the sequence passes S4 = 0 (the wrist centre
    touching the outer or inner boundary and coming back): at each sample the elbow sign whose
    configuration is nearest (max over joints) to the prediction 2 q[k - 1] - q[k - 2]
    (q[0] at k = 1). Joints are continued by 2 pi from sample to sample; from a start branch
    each joint's track is then shifted by 2 pi into its limits where that fits (otherwise to
    the most samples inside); from q0 it continues from q0 (``docs/position_ik.md`` section 7).

    Args:
        start: the branch (shoulder, elbow, wrist) (3,), or a configuration q0 (7,) at (or
            within ``max_joint_step`` of) sample 0, whose branch is used.
        convention: ``"continued"``: srsik's arm angle on the start elbow branch and that
            plus pi on the other, continuous through a passage; ``"srsik"``:
            :func:`srsik.position_ik.arm_angle` of each sample, which steps by pi there.
        max_position_step, max_rotation_step: the largest TCP step between samples, m (None:
            ``MAX_POSITION_STEP`` (d_se + d_ew)) and rad; ``max_arm_angle_step``: of the
            continued arm angle, rad; ``max_joint_step``: of the answer's joints, rad.
        backend: as :func:`srsik.position_ik.ik_batch`.

    Raises:
        InvalidInputError: bad ``poses``, ``arm_angles`` or ``start``; a step beyond its
            bound (naming ``poses`` or ``arm_angles``), or q0 too far from sample 0 (``start``).
        InvalidParameterError: an unknown ``convention`` or a bound that is not positive.
        UnreachableError: a sample without a configuration on the path's shoulder and wrist
            signs (argument ``"poses"``, the reason of :func:`srsik.position_ik.ik`).
    """
    check_arm(arm)
    if not isinstance(convention, str) or convention not in CONVENTIONS:
        raise InvalidParameterError("convention", convention, f"must be one of {CONVENTIONS}")
    bounds = _bounds(
        MAX_POSITION_STEP * arm.outer_reach if max_position_step is None else max_position_step,
        max_rotation_step,
        max_arm_angle_step,
        max_joint_step,
    )
    checked = as_poses(poses, "poses")
    if len(checked) == 0:
        raise InvalidInputError("poses", "needs at least one pose, got 0")
    n, psi = len(checked), as_values(arm_angles, "arm_angles", len(checked))
    signs, q0 = _start(arm, start)
    _check_steps(checked, bounds[0], bounds[1])
    if convention == "continued":
        _check_arm_angle_steps(psi, np.zeros(n), (), bounds[2], convention)
    shoulder, elbow0, wrist = signs
    candidates, status = {}, {}
    for elbow in (elbow0, -elbow0):
        shift = math.pi if (convention == "continued" and elbow != elbow0) else 0.0
        batch = ik_batch(arm, checked, psi + shift, (shoulder, elbow, wrist), backend=backend)
        candidates[elbow], status[elbow] = batch.q, batch.status
    first = _first(candidates[elbow0][0], int(status[elbow0][0]), q0, signs, bounds[3])
    q, elbows = _follow(candidates, status, first, elbow0)
    changes = tuple(int(k) for k in np.flatnonzero(elbows[1:] != elbows[:-1]) + 1)
    # srsik's arm angle is the continued one plus pi off the start elbow branch.
    off_start = np.where(elbows != elbow0, math.pi, 0.0)
    if convention == "continued":
        literal = wrap_angle(psi + off_start)
    else:
        literal = wrap_angle(psi)
        _check_arm_angle_steps(psi, off_start, changes, bounds[2], convention)
    if q0 is None:
        q = _fit_limits(arm, q)
    largest = _check_joint_steps(q, bounds[3], changes if convention == "srsik" else ())
    branches = np.column_stack([np.full(n, shoulder), elbows, np.full(n, wrist)])
    return IKPath(q, branches, np.where(literal == -math.pi, math.pi, literal), changes, largest)


def _first(
    candidate: np.ndarray, status: int, q0: np.ndarray | None, signs: Branch, bound: float
) -> np.ndarray:
    """Sample 0's joints: the closed form, next to q0 (within ``bound``) when q0 is given."""
    if status != 0:
        raise _unreachable(0, status)
    if q0 is None:
        return candidate
    first = _near(candidate, q0)
    gap = float(np.max(np.abs(first - q0)))
    if gap > bound:
        raise InvalidInputError(
            "start",
            f"q0 is {gap:.6g} rad (largest joint) from the configuration of poses[0] at "
            f"arm_angles[0] on its branch {signs}, beyond max_joint_step {bound:.6g} rad",
        )
    return first


def _bounds(*values: float) -> tuple[float, ...]:
    """The four step bounds of :func:`ik_path`, checked positive."""
    names = ("max_position_step", "max_rotation_step", "max_arm_angle_step", "max_joint_step")
    bounds = []
    for name, value in zip(names, values, strict=True):
        bound = as_scalar(value, name)
        if not bound > 0.0:
            raise InvalidParameterError(name, value, "must be positive")
        bounds.append(bound)
    return tuple(bounds)


def _follow(
    candidates: dict[int, np.ndarray], status: dict[int, np.ndarray], first: np.ndarray, elbow0: int
) -> tuple[np.ndarray, np.ndarray]:
    """The joints (N, 7) and elbow signs (N,): from ``first`` on, at each sample the elbow
    sign whose configuration (moved by 2 pi next to the previous sample's) is nearest to the
    linear prediction from the two samples before."""
    n = len(candidates[elbow0])
    q = np.empty((n, 7))
    elbows = np.empty(n, dtype=int)
    q[0], elbows[0] = first, elbow0
    for k in range(1, n):
        previous, elbow_before = q[k - 1], int(elbows[k - 1])
        predicted = 2.0 * previous - q[k - 2] if k >= 2 else previous
        best: tuple[float, int, np.ndarray] | None = None
        for elbow in (elbow_before, -elbow_before):
            if status[elbow][k] != 0:
                continue
            option = _near(candidates[elbow][k], previous)
            distance = float(np.max(np.abs(option - predicted)))
            if best is None or distance < best[0]:
                best = (distance, elbow, option)
        if best is None:
            raise _unreachable(k, int(status[elbow_before][k]))
        elbows[k], q[k] = best[1], best[2]
    return q, elbows


def _check_arm_angle_steps(
    given: np.ndarray, offset: np.ndarray, changes: tuple[int, ...], bound: float, convention: str
) -> None:
    """Refuse a step of the continued arm angle ``given + offset`` beyond ``bound`` (with
    srsik's convention the given one must step by pi where the elbow changes)."""
    if len(given) < 2:
        return
    steps = np.abs(wrap_angle(np.diff(given + offset)))
    k = int(np.argmax(steps))
    if steps[k] <= bound:
        return
    if convention == "continued":
        detail = f"the arm angle steps by {steps[k]:.6g} rad from sample {k} to {k + 1}"
    else:
        what = "changes" if (k + 1) in changes else "does not change"
        step = float(wrap_angle(np.diff(given))[k])
        detail = (
            f"from sample {k} to {k + 1} the elbow branch {what} and the arm angle steps by "
            f"{step:.6g} rad, {steps[k]:.6g} rad away from what that needs (with srsik's "
            "convention it steps by pi where the elbow branch changes, by about 0 elsewhere)"
        )
    raise InvalidInputError("arm_angles", f"{detail}, beyond the bound {bound:.6g} rad")


def _check_joint_steps(q: np.ndarray, bound: float, flips: tuple[int, ...]) -> float:
    """The largest joint step of ``q`` (N, 7), or the refusal beyond ``bound``; at a sample
    in ``flips`` (an elbow change set by srsik's arm angle's pi step) it names the arm
    angles."""
    if len(q) < 2:
        return 0.0
    jumps = np.abs(np.diff(q, axis=0))
    largest = float(jumps.max())
    if largest > bound:
        k, j = (int(i) for i in np.unravel_index(int(np.argmax(jumps)), jumps.shape))
        given = "arm_angles" if (k + 1) in flips else "poses"
        cause = (
            "the arm angle's pi step there changes the elbow branch away from the elbow boundary"
            if given == "arm_angles"
            else "the sequence is too coarse there, or passes a shoulder or wrist "
            "singularity, where this branch jumps"
        )
        raise InvalidInputError(
            given,
            f"joint {j + 1} steps by {largest:.6g} rad from sample {k} to {k + 1}, beyond "
            f"max_joint_step {bound:.6g} rad ({cause})",
        )
    return largest
