"""The compiled backend of :mod:`srsik.position_ik` (``srsik._kernels.ik_kernels``): the choice of
backend, the arms' parameter arrays, the branch numbers and the batch's threads.

The NumPy functions of :mod:`srsik.position_ik` stay the reference. A compiled call that meets an
input it does not take, or a pose without an answer, hands the call to the reference, which raises
the same error (or, for a pose at the edge of the input check, answers).
"""

from __future__ import annotations

from functools import lru_cache
from itertools import product
from types import ModuleType

import numpy as np

from srsik._kernels import batch_threads, resolve_backend
from srsik._validation import POSE_TOLERANCE
from srsik.model.arm import SRSArm

#: Branch (shoulder, elbow, wrist) -> its number in the kernels (the order of
#: :data:`srsik.position_ik.BRANCHES`).
BRANCH_NUMBERS = {signs: k for k, signs in enumerate(product((1, -1), repeat=3))}

#: The kernels' input check uses srsik's pose tolerance less this share of it, so that a
#: rotation whose error is at the tolerance (within round-off) goes to the reference check.
TOLERANCE_MARGIN = 1e-6

_FLOAT64 = np.dtype(np.float64)
_resolved: dict[str, bool] = {}
_parameters: dict[int, tuple[SRSArm, np.ndarray]] = {}
_MAX_CACHED_ARMS = 64


@lru_cache(maxsize=1)
def kernels() -> ModuleType:
    """``srsik._kernels.ik_kernels`` (imports numba; compiles or loads the cached code)."""
    from srsik._kernels import ik_kernels

    return ik_kernels


def use_compiled(backend: object) -> bool:
    """Whether ``backend`` (``"auto"``, ``"compiled"`` or ``"numpy"``) resolves to the compiled
    kernels (:func:`srsik._kernels.resolve_backend`: its errors and warning).

    Raises:
        InvalidParameterError: an unknown backend, or ``"compiled"`` without numba.
    """
    if type(backend) is str:
        known = _resolved.get(backend)
        if known is not None:
            return known
    compiled = resolve_backend(backend) == "compiled"
    if isinstance(backend, str):
        _resolved[backend] = compiled
    return compiled


def branch_number(branch: object) -> int | None:
    """The number of a branch given as a tuple of three plain ints +-1, else None (then the
    caller checks it the long way)."""
    if type(branch) is not tuple or len(branch) != 3:
        return None
    if type(branch[0]) is not int or type(branch[1]) is not int or type(branch[2]) is not int:
        return None
    return BRANCH_NUMBERS.get(branch)


def plain_parameters(backend: object, arm: object, pose: object) -> np.ndarray | None:
    """The arm's parameter array (:func:`parameters`) when ``backend`` resolves to the
    kernels (:func:`use_compiled`: its errors), ``arm`` is an :class:`SRSArm` and ``pose`` a
    C-contiguous float64 (4, 4) array, the plain call the kernels take as it is; else None."""
    compiled = _resolved.get(backend) if type(backend) is str else None
    if compiled is None:
        compiled = use_compiled(backend)
    if not (
        compiled
        and isinstance(arm, SRSArm)
        and type(pose) is np.ndarray
        and pose.dtype is _FLOAT64
        and pose.shape == (4, 4)
        and pose.strides == (32, 8)
    ):
        return None
    entry = _parameters.get(id(arm))
    if entry is not None and entry[0] is arm:
        return entry[1]
    return parameters(arm)


def parameters(arm: SRSArm) -> np.ndarray:
    """The kernels' read-only parameter array of ``arm`` (built once per arm object)."""
    entry = _parameters.get(id(arm))
    if entry is not None and entry[0] is arm:
        return entry[1]
    tip = np.eye(3) if arm.tip_rotation is None else np.array(arm.tip_rotation).T
    array = kernels().pack_parameters(
        (arm.d_bs, arm.d_se, arm.d_ew, arm.d_wf),
        arm.joint_signs,
        arm.joint_offsets,
        None if arm.position_limits is None else np.array(arm.position_limits, dtype=float),
        _inverse(arm.base_pose),
        _inverse(arm.tool_pose),
        tip,
        POSE_TOLERANCE * (1.0 - TOLERANCE_MARGIN),
    )
    if len(_parameters) >= _MAX_CACHED_ARMS:
        _parameters.clear()
    _parameters[id(arm)] = (arm, array)
    return array


def _inverse(transform: tuple[tuple[float, ...], ...] | None) -> np.ndarray:
    """The inverse (4, 4) of a rigid transform (the identity for None)."""
    inverse = np.eye(4)
    if transform is not None:
        matrix = np.array(transform)
        inverse[:3, :3] = matrix[:3, :3].T
        inverse[:3, 3] = -matrix[:3, :3].T @ matrix[:3, 3]
    return inverse


def run_ik_rows(
    poses: np.ndarray,
    psi: np.ndarray,
    number: int,
    p: np.ndarray,
    threads: object = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``ik_kernels.ik_rows`` on :func:`srsik._kernels.batch_threads` threads: (q (N, 7),
    status (N,) int8) (:func:`run_rows`)."""
    rows = len(poses)
    q, status = np.empty((rows, 7)), np.empty(rows, dtype=np.int8)
    run_rows("ik_rows", rows, threads, poses, psi, number, p, q, status)
    return q, status


def run_ik_all_rows(
    poses: np.ndarray, psi: np.ndarray, p: np.ndarray, threads: object = None
) -> tuple[np.ndarray, np.ndarray]:
    """``ik_kernels.ik_all_rows``: (q (N, 8, 7), status (N, 8) int8) (:func:`run_rows`)."""
    rows = len(poses)
    q, status = np.empty((rows, 8, 7)), np.empty((rows, 8), dtype=np.int8)
    run_rows("ik_all_rows", rows, threads, poses, psi, p, q, status)
    return q, status


#: Rows of one call of ``ik_kernels.feasible_rows`` (its output holds MAX_EDGES intervals per
#: row, 480 bytes; the rows are compacted after each call).
FEASIBLE_CHUNK = 32768


def run_feasible_rows(
    poses: np.ndarray, number: int, p: np.ndarray, threads: object = None
) -> tuple[np.ndarray, np.ndarray]:
    """``ik_kernels.feasible_rows`` in chunks of :data:`FEASIBLE_CHUNK` rows
    (:func:`run_rows`, the threads chosen for the whole batch): the (M, 2) intervals of all
    rows one after the other, and per row their count or minus the status (N,) int64."""
    rows = len(poses)
    count = batch_threads(rows, threads)
    edges = kernels().MAX_EDGES
    counts = np.empty(rows, dtype=np.int64)
    pieces = []
    for start in range(0, rows, FEASIBLE_CHUNK):
        stop = min(rows, start + FEASIBLE_CHUNK)
        out = np.empty((stop - start, edges, 2))
        chunk = (poses[start:stop], number, p, out, counts[start:stop])
        run_rows("feasible_rows", stop - start, count, *chunk)
        kept = np.arange(edges)[None, :] < counts[start:stop, None]
        pieces.append(out[kept])
    intervals = np.concatenate(pieces) if pieces else np.empty((0, 2))
    return intervals, counts


def run_rows(name: str, rows: int, threads: object, *arguments: object) -> None:
    """The kernel ``ik_kernels.<name>`` on ``arguments`` (its outputs among them) on
    :func:`srsik._kernels.batch_threads` threads for ``rows`` rows. One thread runs on the
    calling thread only: under numba's OpenMP layer the parallel kernel with a team of one
    (OpenMP runs it on the calling thread; the same machine code, and faster than the
    ``<name>_serial`` kernel, which the compiler optimises less), under the other layers
    ``<name>_serial``."""
    count = batch_threads(rows, threads)
    module = kernels()
    if count == 1 and threading_layer() != "omp":
        getattr(module, name + "_serial")(*arguments)
        return
    import numba

    previous = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        getattr(module, name)(*arguments)
    finally:
        numba.set_num_threads(previous)


@lru_cache(maxsize=1)
def threading_layer() -> str:
    """The threading layer numba launched (``"omp"``, ``"tbb"`` or ``"workqueue"``)."""
    import numba

    numba.get_num_threads()  # launches the layer if no parallel kernel ran yet
    return str(numba.threading_layer())
