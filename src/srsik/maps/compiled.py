"""The compiled backend of a map's records (``srsik._kernels.map_kernels``): the fields of
:class:`srsik.maps.records.PoseRecords` (and ``q``) of N poses in one numba kernel, poses on
numba's threads.

:func:`srsik.maps.records.pose_records` stays the reference: the feasible-set summary, the best
arm angles and the joints are the same bits; ``sigma_min`` agrees to round-off (a Jacobian and
an eigenvalue solver of their own, ``docs/maps.md`` section 3). A pose the kernel does not take
(``INVALID_INPUT``) hands the whole call to the reference, which raises or answers.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

from srsik._kernels import batch_threads, check_threads, load_map_kernels, resolve_backend
from srsik.maps.records import BRANCH_FIELDS, POSE_FIELDS, best_branch, elbow_measures, poses_array
from srsik.maps.records import pose_records as reference_records
from srsik.model.arm import SRSArm, check_arm
from srsik.position_ik.compiled import parameters, threading_layer

#: What :func:`record_fields` returns: the map's fields and ``q`` (N, 8, 7).
RECORD_FIELDS = BRANCH_FIELDS + POSE_FIELDS + ("q",)
_FLOAT_FIELDS = ("width", "widest", "widest_start", "arm_angle", "sigma_min")


def record_fields(
    arm: SRSArm, poses: ArrayLike, *, backend: str = "auto", threads: int | None = None
) -> dict[str, np.ndarray]:
    """The fields of :data:`RECORD_FIELDS` of world TCP poses (N, 4, 4) of ``arm``, as
    :func:`srsik.maps.records.pose_records` gives them (without the feasible sets).

    Args:
        backend: ``"auto"`` (compiled when numba is installed), ``"compiled"`` or ``"numpy"``
            (the reference, :func:`srsik.maps.records.pose_records`).
        threads: numba threads (None: ``srsik._kernels.batch_threads`` chooses); the results
            are the same bits for any count.

    Raises:
        InvalidInputError: a bad ``poses``.
        InvalidParameterError: a bad ``backend`` or ``threads``.
    """
    check_arm(arm)
    check_threads(threads)
    array = poses_array(poses)
    if resolve_backend(backend) != "compiled":
        return _reference(arm, array, threads)
    module = load_map_kernels()
    count = len(array)
    fields = np.empty((count, 5, 8))
    q = np.empty((count, 8, 7))
    counts = np.empty((count, 8), dtype=np.int8)
    status = np.empty(count, dtype=np.int8)
    _run(module, count, threads, array, parameters(arm), jacobian_parameters(arm))(
        fields, q, counts, status
    )
    if (status == module.INVALID_INPUT).any():  # the reference raises, or answers
        return _reference(arm, array, threads)
    found: dict[str, np.ndarray] = {
        name: np.ascontiguousarray(fields[:, k]) for k, name in enumerate(_FLOAT_FIELDS)
    }
    found["interval_count"], found["reachable"] = counts, counts > 0
    found["q"], found["status"] = q, status
    margin, distance = elbow_measures(arm, array)
    margin[status != 0] = np.nan
    found["elbow_margin"], found["elbow_distance"] = margin, distance
    found["best_branch"] = best_branch(found["reachable"], found["widest"], found["sigma_min"])
    return {name: found[name] for name in RECORD_FIELDS}


def _reference(arm: SRSArm, poses: np.ndarray, threads: int | None) -> dict[str, np.ndarray]:
    found = reference_records(arm, poses, threads=threads)
    return {name: getattr(found, name) for name in RECORD_FIELDS}


def _run(
    module: ModuleType, rows: int, threads: int | None, *inputs: np.ndarray
) -> Callable[..., None]:
    """A call of ``map_rows`` on ``inputs`` and the outputs given to it, on
    ``batch_threads(rows, threads)`` threads (one: the calling thread, as
    ``srsik.position_ik.compiled.run_rows`` chooses the kernel)."""
    count = batch_threads(rows, threads)

    def call(*outputs: np.ndarray) -> None:
        if count == 1 and threading_layer() != "omp":
            module.map_rows_serial(*inputs, *outputs)
            return
        import numba

        previous = numba.get_num_threads()
        numba.set_num_threads(count)
        try:
            module.map_rows(*inputs, *outputs)
        finally:
            numba.set_num_threads(previous)

    return call


def jacobian_parameters(arm: SRSArm) -> np.ndarray:
    """The Jacobian's parameter array of ``arm`` (``map_kernels.pack_jacobian``)."""
    return _jacobian_parameters(arm)


@lru_cache(maxsize=64)
def _jacobian_parameters(arm: SRSArm) -> np.ndarray:
    joint_map = not (arm.joint_signs == (1,) * 7 and arm.joint_offsets == (0.0,) * 7)
    base = None if arm.base_pose is None else np.array(arm.base_pose)[:3, :3]
    offset = None
    if arm.tool_pose is not None:  # the TCP's offset from the flange, model flange frame
        offset = np.array(arm.tool_pose)[:3, 3]
        if arm.tip_rotation is not None:
            offset = np.array(arm.tip_rotation) @ offset
    return load_map_kernels().pack_jacobian(joint_map, base, offset)
