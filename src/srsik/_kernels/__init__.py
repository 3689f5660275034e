"""Compiled kernels (numba) of the singularity-consistent step, loaded on first use.

``import srsik`` does not import numba: the kernels module is imported, and compiled or read from
numba's on-disk cache, the first time a solver with the compiled backend solves. The numpy
implementation stays the reference (``backend="numpy"``);
``tests/kernels/test_stages.py`` compares each stage with its twin, ``tests/kernels/
test_compiled.py`` the whole steps.
"""

from __future__ import annotations

import math
import os
import threading
import time
import warnings
from collections import deque
from collections.abc import Callable
from functools import lru_cache
from importlib.util import find_spec
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from srsik._kernels import layout
from srsik._validation import check_integer
from srsik.exceptions import InvalidParameterError
from srsik.method.scaling import region_threshold

if TYPE_CHECKING:
    from srsik.method.decomposition import Regularization
    from srsik.method.limits import LimitPolicy
    from srsik.model.arm import SRSArm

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
    from srsik._kernels import kernels as module

    return module


@lru_cache(maxsize=1)
def load_follow() -> ModuleType:
    """The path follower's kernels (:mod:`srsik._kernels.follow_kernels`; imports numba)."""
    from srsik._kernels import follow_kernels as module

    return module


@lru_cache(maxsize=1)
def load_servo() -> ModuleType:
    """The servo kernels module (``srsik._kernels.servo_kernels``; imports numba)."""
    from srsik._kernels import servo_kernels as module

    return module


@lru_cache(maxsize=1)
def load_map_kernels() -> ModuleType:
    """``srsik._kernels.map_kernels``, the per-pose records of workspace maps (imports numba;
    compiles or loads the cached machine code lazily)."""
    from srsik._kernels import map_kernels as module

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
        p[layout.OUTSIDE_LIMIT_TOLERANCE] = limits.outside_tolerance
    p.flags.writeable = False
    return p


def arm_parameters(arm: SRSArm, *, limits: LimitPolicy | None = None) -> np.ndarray:
    """The read-only parameter array of an arm (``flange_jacobians``, ``baseline_step``), with
    the rate bounds of ``limits`` if given."""
    p = _arm_parameters(arm)
    if limits is not None:
        p[layout.LIMITS_ON] = 1.0
        p[layout.POSITION_GAIN] = limits.position_gain
        p[layout.OUTSIDE_LIMIT_TOLERANCE] = limits.outside_tolerance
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
        # srsik.method.limits.avoidance_rate: 2 (q - middle) / half^2 on joints with a finite range.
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


# ------------------------------------------------------------------------------ the batch
#: Rows below which ``solve_batch`` stays on the calling thread whatever the machine does: the
#: wake-up and join of numba's threads cost more than the rows they share. Three 256-row tasks;
#: on an idle 2-core machine 2 threads lose at 300 rows (0.25x) and win at 1000 (1.9x)
#: (docs/notes/batch.md). Above it, the free cores decide (:func:`batch_threads`).
SERIAL_ROWS = 768
#: Rows of one parallel task (:data:`srsik._kernels.kernels._ROWS_PER_TASK`).
ROWS_PER_TASK = 256
#: How long a count of busy threads elsewhere is remembered, s: the automatic choice takes the
#: mean count of the automatic calls of that last stretch, rounded half up, so that neither a
#: pause of bursty work nor a blip of a short task decides alone. Work that runs half of the
#: time counts; on 2 cores that is where 2 threads (1.9x when they get the cores, ~0.1x when
#: they wait behind another thread) stop paying on average.
BUSY_MEMORY_SECONDS = 0.5
_busy_samples: deque[tuple[float, int]] = deque(maxlen=64)
_clock = time.monotonic


def usable_cores() -> int:
    """CPUs this process may run on (its affinity mask where the system has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def pool_size() -> int:
    """Threads in numba's pool (``NUMBA_NUM_THREADS``): the most a batch can use."""
    import numba

    return int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]


def _read(path: str) -> bytes:
    """The first 512 bytes of a small file (``/proc``; os-level reads, faster than ``open``)."""
    descriptor = os.open(path, os.O_RDONLY)
    try:
        return os.read(descriptor, 512)
    finally:
        os.close(descriptor)


def _running_now() -> int | None:
    """Runnable threads on the whole machine at this instant (Linux ``/proc/loadavg``, field 4:
    running/total; the reading thread counts), or None where the system does not say."""
    try:
        return int(_read("/proc/loadavg").split()[3].split(b"/")[0])
    except (OSError, ValueError, IndexError):
        return None


def _own_running() -> int:
    """Threads of this process that are runnable now (the calling thread, and numba's workers
    while they spin after a parallel call)."""
    running, me = 1, str(threading.get_native_id())  # the calling thread runs
    try:
        tasks = os.listdir("/proc/self/task")
    except OSError:
        return 1
    for task in tasks:
        if task == me:
            continue
        try:
            stat = _read(f"/proc/self/task/{task}/stat")
        except OSError:  # the thread ended meanwhile
            continue
        end = stat.rfind(b")")  # the state follows the command name, which may hold ")"
        if end >= 0 and stat[end + 2 : end + 3] == b"R":
            running += 1
    return running


def busy_elsewhere() -> int:
    """Runnable threads of other processes now: the machine's running count less this
    process's running threads (0 where the system does not say, e.g. without ``/proc``).

    An instant, not the 1-minute load average: that one lags a minute behind a change of load
    and counts this process's own past batches, which would keep a busy-looking machine busy.
    """
    running = _running_now()
    if running is None or running <= 1:
        return 0
    own = _own_running()
    # Read again after: a worker of this process that stops spinning between the two reads
    # must not be taken for another process's thread.
    return max(0, min(running, _running_now() or running) - own)


def check_threads(threads: object) -> int | None:
    """``threads`` of ``solve_batch``: None, or an integer from 1 to :func:`pool_size` (to the
    usable cores where numba is missing).

    Raises:
        InvalidParameterError: anything else.
    """
    if threads is None:
        return None
    return check_integer(threads, "threads", 1, pool_size() if available() else usable_cores())


def batch_threads(rows: int, threads: object = None) -> int:
    """The number of threads a batch of ``rows`` rows runs on.

    ``threads`` given: that many (an integer from 1 to :func:`pool_size`), at most one per
    task of :data:`ROWS_PER_TASK` rows. None (automatic): 1 below :data:`SERIAL_ROWS` rows;
    else the usable cores (:func:`usable_cores`) less the runnable threads of other processes
    (:func:`busy_elsewhere`, the mean of the automatic calls of the last
    :data:`BUSY_MEMORY_SECONDS`, rounded half up; where the affinity mask holds fewer CPUs
    than the machine, their share of it, rounded up), at least 1 and at most the number of
    tasks and the calling thread's ``numba.get_num_threads()`` (a cap set with
    ``numba.set_num_threads`` holds).

    Raises:
        InvalidParameterError: ``threads`` not None nor an integer in [1, pool size].
    """
    tasks = max(1, -(-rows // ROWS_PER_TASK))
    requested = check_threads(threads)
    if requested is not None:
        return min(requested, tasks)
    if rows < SERIAL_ROWS:
        return 1
    import numba

    now, others = _clock(), busy_elsewhere()
    _busy_samples.append((now, others))
    window = [n for t, n in tuple(_busy_samples) if now - t <= BUSY_MEMORY_SECONDS]
    recent = math.floor(sum(window) / len(window) + 0.5)
    cores, online = usable_cores(), os.cpu_count() or 1
    # The running count is the machine's: on a subset of its CPUs, their share of it.
    free = cores - math.ceil(recent * min(1.0, cores / online))
    return max(1, min(free, numba.get_num_threads(), tasks))


@lru_cache(maxsize=1)
def _threading_layer() -> str:
    """The threading layer numba launched (``"omp"``, ``"tbb"`` or ``"workqueue"``)."""
    import numba

    numba.get_num_threads()  # launches the layer if no parallel kernel ran yet
    return str(numba.threading_layer())


def run_batch(
    q: np.ndarray,
    twists: np.ndarray,
    self_motion_rates: np.ndarray,
    radial_velocities_over_s4: np.ndarray,
    p: np.ndarray,
    qdot: np.ndarray,
    scale: np.ndarray,
    status: np.ndarray,
    threads: int,
) -> None:
    """``kernels.solve_batch`` on ``threads`` threads (:func:`batch_threads` chooses them).

    One thread runs on the calling thread only: under numba's OpenMP layer the parallel kernel
    with a team of one (OpenMP runs it on the calling thread; the same machine code, so the
    same bits, and ~25 % faster than ``solve_batch_serial``, which the compiler optimises less),
    under the other layers ``solve_batch_serial`` (the workqueue layer hands even a single task
    to a pool thread and waits for it). More than one: numba's thread count is set for this
    call and restored after it (numba keeps it per calling thread).
    """
    kernels = load()
    arguments = (q, twists, self_motion_rates, radial_velocities_over_s4, p, qdot, scale, status)
    if threads == 1 and _threading_layer() != "omp":
        kernels.solve_batch_serial(*arguments)
        return
    import numba

    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        kernels.solve_batch(*arguments)
    finally:
        numba.set_num_threads(previous)
