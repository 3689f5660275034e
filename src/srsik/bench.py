"""Benchmark of one velocity-IK step: srsik against Pinocchio, mink, Drake and pink.

``srsik bench`` (and ``benchmarks/bench_step.py``) time, in one run and on the same problems,
how long each library takes to turn a flange twist into joint rates for the same arm (the KUKA
iiwa 14 preset, exported with :func:`srsik.to_urdf` for the URDF-based peers and as a
small MJCF for mink). A problem is a configuration q (rad, the robot's joint order) and a flange
twist [v; omega] (world frame, m/s and rad/s); every peer's step returns qdot (7,) in rad/s with
``arm.jacobian(q) @ qdot ~ twist``, and the table shows how closely (its last column).

What a timed step includes, per peer (also printed with the table):

* ``srsik compiled``: ``solver.solve(q, twist)`` (backend "compiled"): input checks, the
  kinematics, the singularity-consistent step and the joint-limit handling of the default
  :class:`srsik.LimitPolicy`; it returns a :class:`srsik.Solution`.
* ``srsik compiled + .qdot``: the same and reading ``Solution.qdot``.
* ``srsik numpy reference``: ``solver.solve(q, twist).qdot`` with backend "numpy".
* ``Pinocchio DLS``: ``pin.computeFrameJacobian(model, data, q, flange, LOCAL_WORLD_ALIGNED)``
  (which runs the forward kinematics it needs itself, per Pinocchio's documentation) and
  ``J.T @ np.linalg.solve(J @ J.T + lambda^2 I6, twist)``; no joint limits. The row below it
  times ``computeFrameJacobian`` alone: not a step, the floor of any Pinocchio-based step.
* ``mink``: ``configuration.update(q)`` (mj_kinematics + mj_comPos), the target pose
  ``T_flange @ SE3.exp(body twist * dt)`` set on a FrameTask, and ``mink.solve_ik`` with daqp and
  a ConfigurationLimit and a VelocityLimit (task and limits built once).
* ``Drake``: ``plant.SetPositions(context, q)``, the twist reordered to Drake's [omega; v] and
  ``DoDifferentialInverseKinematics(plant, context, V_WE, flange, parameters)`` with the joint
  position and velocity limits (parameters built once), reading ``joint_velocities``.
* ``pink``: ``configuration.update(q)`` (computeJointJacobians + updateFramePlacements), the
  target pose ``T_flange * exp6(body twist * dt)`` set on a FrameTask and ``pink.solve_ik`` with
  daqp and a ConfigurationLimit and a VelocityLimit (task and limits built once).

mink, pink and Drake return the velocity that reaches their target after ``dt`` (:data:`DT`).
Timing: per problem, the mean of back-to-back calls, the best of a few rounds that interleave the
peers (so that other work on the machine disturbs them alike); the table gives the median and
the 90th percentile over the problems, and the load average before and after the run.
The peers are imported only here, when the benchmark runs; a missing one is skipped.

The batch tables time ``solve_batch``: its throughput against one step, and under load
(:func:`batch_under_load`): with the machine as it is and with busy-loop processes the
benchmark starts (and kills), ``threads=1`` against the automatic thread count and against
numba's whole pool, with the load average of each measurement.
"""

from __future__ import annotations

import gc
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

from srsik import _kernels as compiled
from srsik._validation import check_integer
from srsik.exceptions import InvalidParameterError
from srsik.method.singularity import singularity_measures
from srsik.model.arm import SRSArm
from srsik.model.urdf_export import export_joints, to_urdf
from srsik.solvers import SingularityConsistentSolver

#: Integration step of the peers that solve for a position increment (mink, pink, Drake), s.
DT = 1e-3
#: Damping lambda of the Pinocchio damped-least-squares step (units of J's singular values).
DLS_DAMPING = 1e-3
#: Norms of the random twists: linear m/s, angular rad/s.
LINEAR_SPEED, ANGULAR_SPEED = 0.1, 0.3
FLANGE = "flange"
#: The peers in the order of the table (names accepted by ``peers=``).
PEER_NAMES = (
    "srsik-compiled",
    "srsik-compiled-qdot",
    "srsik-numpy",
    "pinocchio",
    "pinocchio-jacobian",
    "mink",
    "drake",
    "pink",
)
REFERENCE = "srsik-compiled"
#: Packages whose versions the report prints (distribution names).
_VERSIONS = ("numpy", "numba", "pin", "mujoco", "mink", "daqp", "drake", "pin-pink")


class PeerUnavailable(Exception):
    """A peer library is not installed (or does not import here); the message says why."""


@dataclass(frozen=True)
class Peer:
    """One IK method set up on the benchmark arm.

    Attributes:
        key: Its name in :data:`PEER_NAMES`.
        label: Its name in the table.
        step: The timed call, ``step(q, twist)`` with q (7,) rad and twist (6,) [v; omega],
            world frame, m/s and rad/s.
        rates: ``rates(q, twist) -> qdot`` (7,), rad/s: the step's joint rates (not timed);
            None for a row that times a part of a step only (no residual).
        includes: What one timed step does.
        tolerance: Largest |J qdot - twist| / |twist| the method gives away from singularities
            and limits (its convention: damping, dt).
    """

    key: str
    label: str
    step: Callable[[np.ndarray, np.ndarray], object]
    rates: Callable[[np.ndarray, np.ndarray], np.ndarray] | None
    includes: str
    tolerance: float


@dataclass(frozen=True)
class StepResult:
    """Time per step of one peer over the problems: median and 90th percentile in µs, the
    ratio of its median to srsik compiled's, and the largest relative twist residual (NaN for
    a row without joint rates)."""

    name: str
    label: str
    median_us: float
    p90_us: float
    ratio: float
    residual: float
    includes: str


@dataclass(frozen=True)
class BatchResult:
    """Throughput of ``solve_batch`` at ``count`` rows, steps/s, and its ratio to the
    single-step throughput of srsik compiled (1e6 / its median µs)."""

    name: str
    count: int
    steps_per_second: float
    ratio: float


@dataclass(frozen=True)
class BatchLoadResult:
    """``solve_batch`` at ``count`` rows with ``busy`` busy-loop processes running (started by
    the benchmark; 0: only what else runs on the machine), steps/s of three thread choices
    measured in the same rounds: ``threads=1`` (the serial baseline), ``threads=None`` (the
    automatic choice, which picked ``threads``) and every thread of numba's pool (``pool``).
    ``load`` is the 1-minute load average and ``elsewhere`` the runnable threads of other
    processes (:func:`srsik._kernels.busy_elsewhere`), both read at the measurement."""

    busy: int
    count: int
    serial: float
    automatic: float
    all_threads: float
    threads: int
    pool: int
    load: float
    elsewhere: int

    @property
    def automatic_ratio(self) -> float:
        """Automatic over serial throughput."""
        return self.automatic / self.serial

    @property
    def all_threads_ratio(self) -> float:
        """All-threads over serial throughput."""
        return self.all_threads / self.serial


@dataclass(frozen=True)
class Skipped:
    """A peer that did not run, and why."""

    name: str
    reason: str


@dataclass(frozen=True)
class BenchReport:
    """Everything one benchmark run measured (:func:`format_report` prints it)."""

    arm: str
    samples: int
    repeats: int
    rounds: int
    machine: dict[str, str]
    steps: tuple[StepResult, ...]
    batches: tuple[BatchResult, ...] = ()
    batch_loads: tuple[BatchLoadResult, ...] = ()
    skipped: tuple[Skipped, ...] = ()
    notes: tuple[str, ...] = field(default=())


# ------------------------------------------------------------------------------ problems
def sample_problems(
    arm: SRSArm, count: int, seed: int = 0, *, min_sigma: float = 0.05
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random IK problems where every method should follow the twist exactly.

    Configurations are uniform inside the inner 90 % of each joint's position range (within
    +-pi where there is none) and kept when they are away from singularities: the smallest
    singular value of J at least ``min_sigma``, on the solver's elbow branch outside the SC
    region (model S4 >= 0.5; |S4| <= sin(pi/8) ~ 0.38 is the region for n = 2), |S6| >= 0.3,
    shoulder index >= 0.2. Twists have |v| = 0.1 m/s and |omega| = 0.3 rad/s in random
    directions, and are kept when the minimum-norm joint rates stay within half of each
    velocity limit (so no method has to slow down).

    Returns:
        (q, twists): (count, 7) joint angles in rad and (count, 6) twists [v; omega], world.
    """
    rng = np.random.default_rng(seed)
    lower = np.full(7, -math.pi) if arm.lower_limits is None else arm.lower_limits
    upper = np.full(7, math.pi) if arm.upper_limits is None else arm.upper_limits
    lower, upper = np.maximum(lower, -math.pi), np.minimum(upper, math.pi)
    margin = 0.05 * (upper - lower)
    rates = np.full(7, np.inf) if arm.max_joint_rates is None else arm.max_joint_rates
    q_rows: list[np.ndarray] = []
    twist_rows: list[np.ndarray] = []
    for _ in range(1000 * count):
        if len(q_rows) == count:
            break
        q = rng.uniform(lower + margin, upper - margin)
        measures = singularity_measures(arm, q)
        assert measures.s6 is not None
        if measures.s4 < 0.5 or abs(measures.s6) < 0.3 or measures.shoulder_index < 0.2:
            continue
        jacobian = arm.jacobian(q)
        if np.linalg.svd(jacobian, compute_uv=False)[-1] < min_sigma:
            continue
        direction = rng.normal(size=(2, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        twist = np.concatenate([LINEAR_SPEED * direction[0], ANGULAR_SPEED * direction[1]])
        if np.any(np.abs(np.linalg.pinv(jacobian) @ twist) > 0.5 * rates):
            continue
        q_rows.append(q)
        twist_rows.append(twist)
    if len(q_rows) < count:
        raise InvalidParameterError(
            "arm", arm.name, f"gave {len(q_rows)} of {count} problems away from singularities"
        )
    return np.array(q_rows), np.array(twist_rows)


# --------------------------------------------------------------------------------- peers
def _srsik_peers(arm: SRSArm) -> list[Peer]:
    compiled = SingularityConsistentSolver(arm, backend="compiled")
    reference = SingularityConsistentSolver(arm, backend="numpy")
    solve, solve_reference = compiled.solve, reference.solve

    def solve_qdot(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        return solve(q, twist).qdot

    def reference_qdot(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        return solve_reference(q, twist).qdot

    return [
        Peer(
            "srsik-compiled",
            "srsik compiled",
            solve,
            solve_qdot,
            "solver.solve(q, twist) -> Solution: checks, kinematics, SC step, joint limits",
            1e-9,
        ),
        Peer(
            "srsik-compiled-qdot",
            "srsik compiled + .qdot",
            solve_qdot,
            solve_qdot,
            "solver.solve(q, twist).qdot: the same and reading the joint rates",
            1e-9,
        ),
        Peer(
            "srsik-numpy",
            "srsik numpy reference",
            reference_qdot,
            reference_qdot,
            "solver.solve(q, twist).qdot with backend='numpy'",
            1e-9,
        ),
    ]


def _peer_urdf(arm: SRSArm) -> str:
    # Joints without limits as revolute +-2 pi: Pinocchio gives a continuous joint (cos, sin).
    return to_urdf(arm, unlimited_range=2.0 * math.pi)


def _import(module: str, package: str):
    import importlib

    try:
        return importlib.import_module(module)
    except (ImportError, OSError) as error:
        message = f"{module} does not import ({error}); pip install {package}"
        raise PeerUnavailable(message) from None


def _pinocchio_peers(arm: SRSArm) -> list[Peer]:
    pin = _import("pinocchio", "pin")
    model = pin.buildModelFromXML(_peer_urdf(arm))
    data = model.createData()
    frame = model.getFrameId(FLANGE)
    frame_jacobian, world_aligned = pin.computeFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    solve = np.linalg.solve
    damping = DLS_DAMPING**2 * np.eye(6)

    def step(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        jacobian = frame_jacobian(model, data, q, frame, world_aligned)  # runs its own FK
        return jacobian.T @ solve(jacobian @ jacobian.T + damping, twist)

    def jacobian_only(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        return frame_jacobian(model, data, q, frame, world_aligned)

    return [
        Peer(
            "pinocchio",
            f"Pinocchio DLS (lambda {DLS_DAMPING:g})",
            step,
            step,
            "computeFrameJacobian(q, LOCAL_WORLD_ALIGNED) (FK inside) + numpy DLS solve; no limits",
            1e-3,
        ),
        Peer(
            "pinocchio-jacobian",
            "  (Pinocchio computeFrameJacobian only)",
            jacobian_only,
            None,
            "computeFrameJacobian(q, LOCAL_WORLD_ALIGNED) alone: not a step, the floor of "
            "any Pinocchio-based step called from Python",
            math.nan,
        ),
    ]


def _quaternion(rotation: np.ndarray) -> np.ndarray:
    import mujoco

    quaternion = np.empty(4)
    mujoco.mju_mat2Quat(quaternion, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quaternion


def _mjcf(arm: SRSArm) -> str:
    """MJCF of the arm (the chain of :func:`srsik.to_urdf`), with a ``flange`` site.

    The bodies carry placeholder inertia (MuJoCo needs mass on moving bodies); only the
    kinematics is used.
    """

    def numbers(values) -> str:
        return " ".join(repr(float(v) + 0.0) for v in values)

    joints = export_joints(arm)
    lines = [
        '<mujoco model="srsik_arm">',
        '  <compiler angle="radian" autolimits="true"/>',
        "  <worldbody>",
    ]
    indent = "    "
    for joint in joints[:-1]:
        pose = f'pos="{numbers(joint.translation)}" quat="{numbers(_quaternion(joint.rotation))}"'
        lines.append(f'{indent}<body name="{joint.child}" {pose}>')
        indent += "  "
        if joint.axis is not None:
            lower, upper = max(joint.lower, -2 * math.pi), min(joint.upper, 2 * math.pi)
            lines.append(
                f'{indent}<joint name="{joint.name}" type="hinge" axis="{numbers(joint.axis)}" '
                f'range="{lower!r} {upper!r}"/>'
            )
            lines.append(f'{indent}<inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>')
    tip = joints[-1]
    lines.append(
        f'{indent}<site name="{FLANGE}" pos="{numbers(tip.translation)}" '
        f'quat="{numbers(_quaternion(tip.rotation))}"/>'
    )
    for _ in joints[:-1]:
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines) + "\n"


def _mink_peers(arm: SRSArm) -> list[Peer]:
    mink = _import("mink", "mink")
    _import("daqp", "daqp")
    import mujoco

    model = mujoco.MjModel.from_xml_string(_mjcf(arm))
    configuration = mink.Configuration(model)
    task = mink.FrameTask(FLANGE, "site", position_cost=1.0, orientation_cost=1.0)
    limits = [mink.ConfigurationLimit(model)]
    if arm.max_joint_rates is not None:
        speeds = {
            f"joint{i + 1}": float(rate)
            for i, rate in enumerate(arm.max_joint_rates)
            if math.isfinite(rate)
        }
        limits.append(mink.VelocityLimit(model, speeds))
    exp, solve_ik, tasks = mink.SE3.exp, mink.solve_ik, [task]

    def step(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        configuration.update(q)
        pose = configuration.get_transform_frame_to_world(FLANGE, "site")
        rotation = pose.rotation().as_matrix()
        body_twist = np.concatenate([twist[:3] @ rotation, twist[3:] @ rotation])  # R^T v, R^T w
        task.set_target(pose @ exp(body_twist * DT))
        return solve_ik(configuration, tasks, DT, "daqp", limits=limits)

    return [
        Peer(
            "mink",
            "mink solve_ik (daqp)",
            step,
            step,
            "configuration.update(q) + target T @ exp(twist dt) + solve_ik(daqp, 2 limits)",
            1e-3,
        )
    ]


def _drake_peers(arm: SRSArm) -> list[Peer]:
    _import("pydrake", "drake")
    from pydrake.multibody.inverse_kinematics import (
        DifferentialInverseKinematicsParameters,
        DoDifferentialInverseKinematics,
    )
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(_peer_urdf(arm), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(FLANGE)
    parameters = DifferentialInverseKinematicsParameters(7, 7)
    parameters.set_time_step(DT)
    if arm.lower_limits is not None and arm.upper_limits is not None:
        lower = np.maximum(arm.lower_limits, -2 * math.pi).astype(np.float64)
        upper = np.minimum(arm.upper_limits, 2 * math.pi).astype(np.float64)
        parameters.set_joint_position_limits((lower, upper))
    if arm.max_joint_rates is not None:
        speeds = np.minimum(arm.max_joint_rates, 1e6).astype(np.float64)
        parameters.set_joint_velocity_limits((-speeds, speeds))
    # Any: Drake's stubs want float64-typed arrays, which numpy's annotations do not say.
    set_positions: Any = plant.SetPositions
    diff_ik: Any = DoDifferentialInverseKinematics
    concatenate = np.concatenate

    def step(q: np.ndarray, twist: np.ndarray) -> np.ndarray | None:
        set_positions(context, q)
        spatial_velocity = concatenate((twist[3:], twist[:3]))  # Drake: [omega; v]
        return diff_ik(plant, context, spatial_velocity, frame, parameters).joint_velocities

    def rates(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        qdot = step(q, twist)
        return np.full(7, np.nan) if qdot is None else np.asarray(qdot)

    return [
        Peer(
            "drake",
            "Drake DoDifferentialInverseKinematics",
            step,
            rates,
            "SetPositions(q) + DoDifferentialInverseKinematics(V_WE), position/velocity limits",
            1e-6,
        )
    ]


def _pink_peers(arm: SRSArm) -> list[Peer]:
    pink = _import("pink", "pin-pink")
    _import("daqp", "daqp")
    import pinocchio as pin
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask

    model = pin.buildModelFromXML(_peer_urdf(arm))
    configuration = pink.Configuration(model, model.createData(), np.zeros(model.nq))
    task = FrameTask(FLANGE, position_cost=1.0, orientation_cost=1.0)
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    exp6, solve_ik, tasks = pin.exp6, pink.solve_ik, [task]

    def step(q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        configuration.update(q)
        pose = configuration.get_transform_frame_to_world(FLANGE)
        rotation = pose.rotation
        body_twist = np.concatenate([twist[:3] @ rotation, twist[3:] @ rotation])  # R^T v, R^T w
        task.set_target(pose * exp6(body_twist * DT))
        return solve_ik(configuration, tasks, DT, solver="daqp", limits=limits)

    return [
        Peer(
            "pink",
            "pink solve_ik (daqp)",
            step,
            step,
            "configuration.update(q) + target T * exp6(twist dt) + solve_ik(daqp, 2 limits)",
            1e-3,
        )
    ]


#: Library -> (the peers it gives, their set-up on an arm).
_FACTORIES: dict[str, tuple[tuple[str, ...], Callable[[SRSArm], list[Peer]]]] = {
    "pinocchio": (("pinocchio", "pinocchio-jacobian"), _pinocchio_peers),
    "mink": (("mink",), _mink_peers),
    "drake": (("drake",), _drake_peers),
    "pink": (("pink",), _pink_peers),
}


def build_peers(
    arm: SRSArm, names: Sequence[str] | None = None
) -> tuple[list[Peer], list[Skipped]]:
    """The peers set up on ``arm`` (those of ``names``, default all, in table order), and those
    skipped because their library is missing."""
    wanted = PEER_NAMES if names is None else tuple(names)
    unknown = sorted(set(wanted) - set(PEER_NAMES))
    if unknown:
        raise InvalidParameterError(
            "peers", list(wanted), f"unknown peers {unknown}; choose from {PEER_NAMES}"
        )
    peers: list[Peer] = []
    skipped: list[Skipped] = []
    if any(name.startswith("srsik") for name in wanted):
        peers += [peer for peer in _srsik_peers(arm) if peer.key in wanted]
    for library, (keys, factory) in _FACTORIES.items():
        if not set(keys) & set(wanted):
            continue
        try:
            peers += [peer for peer in factory(arm) if peer.key in wanted]
        except PeerUnavailable as reason:
            skipped.append(Skipped(library, str(reason)))
    order = {name: i for i, name in enumerate(PEER_NAMES)}
    return sorted(peers, key=lambda peer: order[peer.key]), skipped


# ------------------------------------------------------------------------------- timing
def _time_per_call(
    step: Callable[[np.ndarray, np.ndarray], object],
    configurations: list[np.ndarray],
    twists: list[np.ndarray],
    repeats: int,
) -> np.ndarray:
    """Mean µs per call of ``repeats`` back-to-back calls, for each problem (GC off)."""
    timer = time.perf_counter_ns
    calls = range(repeats)
    per_problem = np.empty(len(configurations))
    enabled = gc.isenabled()
    gc.disable()
    try:
        for i, (q, twist) in enumerate(zip(configurations, twists, strict=True)):
            start = timer()
            for _ in calls:
                step(q, twist)
            per_problem[i] = (timer() - start) / repeats / 1e3
    finally:
        if enabled:
            gc.enable()
    return per_problem


def relative_residual(arm: SRSArm, q: np.ndarray, twist: np.ndarray, qdot: np.ndarray) -> float:
    """|J(q) qdot - twist| / |twist|: how far the joint rates are from the twist."""
    return float(np.linalg.norm(arm.jacobian(q) @ qdot - twist) / np.linalg.norm(twist))


def _batch_throughput(
    solver: SingularityConsistentSolver, q: np.ndarray, twists: np.ndarray, runs: int
) -> float:
    """Steps/s of ``solver.solve_batch(q, twists)``: the fastest of ``runs`` calls (after a
    warm-up call, which compiles or loads the batch kernel)."""
    solver.solve_batch(q, twists)
    seconds = math.inf
    for _ in range(runs):
        start = time.perf_counter()
        solver.solve_batch(q, twists)
        seconds = min(seconds, time.perf_counter() - start)
    return q.shape[0] / seconds


#: Bound on the life of a busy-loop process of :func:`batch_under_load`, s (it is killed as soon
#: as its measurement ends; the bound only matters if the benchmark itself is killed).
BUSY_LOOP_SECONDS = 300.0
#: Least wall time of one timed round of :func:`batch_under_load`, s (small batches are
#: called back to back to fill it; several scheduler time slices under load).
_ROUND_SECONDS = 0.05
#: Pause before each timed block, s: numba's OpenMP workers spin for up to ~10 ms after a
#: parallel call, which would slow the block that follows one (a serial one too).
_SETTLE_SECONDS = 0.02


def _busy_loops(count: int) -> list[subprocess.Popen[bytes]]:
    """``count`` processes that spin on one core each, ending by themselves after
    :data:`BUSY_LOOP_SECONDS`; returns once they run (or after 5 s)."""
    code = (
        f"import time\nend = time.monotonic() + {BUSY_LOOP_SECONDS}\n"
        "while time.monotonic() < end: pass"
    )
    loops = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(count)]
    deadline = time.monotonic() + 5.0
    while count and time.monotonic() < deadline and compiled.busy_elsewhere() < count:
        time.sleep(0.02)
    time.sleep(0.2)  # past the interpreter start-up of the loops
    return loops


def _stop(loops: list[subprocess.Popen[bytes]]) -> None:
    for loop in loops:
        loop.kill()
    for loop in loops:
        loop.wait()


def batch_under_load(
    arm: SRSArm | None = None,
    *,
    sizes: Sequence[int] = (100, 1_000, 10_000, 100_000),
    busy: Sequence[int] = (0, 3),
    rounds: int = 7,
    seed: int = 0,
) -> tuple[BatchLoadResult, ...]:
    """Throughput of the compiled ``solve_batch`` with the machine as it is (``busy`` 0) and
    with ``busy`` busy-loop processes started here (each spins on a core; all are killed when
    the measurement of their load ends).

    For each load and number of rows, ``rounds`` rounds each time ``threads=1``,
    ``threads=None`` and ``threads=`` the pool size, in turn (calls back to back for at least
    50 ms a round, each after a 20 ms pause that lets the previous one's spinning threads
    settle); the median round gives each one's steps/s. The rows are the benchmark's
    problems (:func:`sample_problems`), repeated.
    """
    check_integer(rounds, "rounds", 1, 10**6)
    for count in sizes:
        check_integer(count, "sizes", 1, 10**8)
    for processes in busy:
        check_integer(processes, "busy", 0, 64)
    arm = SRSArm.kuka_iiwa14() if arm is None else arm
    solver = SingularityConsistentSolver(arm, backend="compiled")
    q, twists = sample_problems(arm, 300, seed)
    solver.solve_batch(q, twists, threads=1)  # loads the kernels and numba's thread pool
    pool = compiled.pool_size()
    inputs = {}
    for count in sizes:
        rows = np.resize(np.arange(len(q)), int(count))
        inputs[int(count)] = (np.ascontiguousarray(q[rows]), np.ascontiguousarray(twists[rows]))
    results = []
    for processes in busy:
        loops = _busy_loops(int(processes))
        try:
            for count, (q_rows, twist_rows) in inputs.items():
                calls = 1
                choices: tuple[int | None, ...] = (1, None, pool)
                times: dict[int | None, list[float]] = {choice: [] for choice in choices}
                for choice in choices:  # warm-up; sizes the rounds
                    start = time.perf_counter()
                    solver.solve_batch(q_rows, twist_rows, threads=choice)
                    elapsed = time.perf_counter() - start
                    calls = max(calls, min(10_000, math.ceil(_ROUND_SECONDS / max(elapsed, 1e-7))))
                chosen, elsewhere = compiled.batch_threads(count), compiled.busy_elsewhere()
                load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
                for _ in range(rounds):
                    for choice in choices:
                        time.sleep(_SETTLE_SECONDS)
                        start = time.perf_counter()
                        for _ in range(calls):
                            solver.solve_batch(q_rows, twist_rows, threads=choice)
                        times[choice].append((time.perf_counter() - start) / calls)
                rate = {choice: count / float(np.median(times[choice])) for choice in choices}
                results.append(
                    BatchLoadResult(
                        busy=int(processes),
                        count=count,
                        serial=rate[1],
                        automatic=rate[None],
                        all_threads=rate[pool],
                        threads=chosen,
                        pool=pool,
                        load=load,
                        elsewhere=elsewhere,
                    )
                )
        finally:
            _stop(loops)
    return tuple(results)


def format_batch_loads(results: Sequence[BatchLoadResult]) -> list[str]:
    """The table of :func:`batch_under_load` (lines)."""
    if not results:
        return []
    pool = results[0].pool
    lines = [
        f"batch under load: solve_batch(Q, twists), steps/s (median of rounds); ratios to "
        f"threads=1 in the same rounds; numba pool {pool} threads",
        f"{'busy':>4s} {'load':>5s} {'others':>6s} {'N':>7s} {'threads=1':>10s} "
        f"{'automatic':>10s} {'(thr.)':>6s} {'x serial':>8s} {f'threads={pool}':>10s} "
        f"{'x serial':>8s}",
    ]
    for r in results:
        lines.append(
            f"{r.busy:4d} {r.load:5.2f} {r.elsewhere:6d} {r.count:7d} {r.serial:10.3g} "
            f"{r.automatic:10.3g} {r.threads:6d} {r.automatic_ratio:8.2f} "
            f"{r.all_threads:10.3g} {r.all_threads_ratio:8.2f}"
        )
    lines.append(
        "(busy: busy-loop processes started by the benchmark; load: 1-min load average; "
        "others: runnable threads of other processes at the measurement; thr.: threads the "
        "automatic choice took)"
    )
    return lines


def _load_average() -> str:
    """The 1-minute load average (other work on the machine disturbs the timings)."""
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except (AttributeError, OSError):
        return "unknown"


def machine_info() -> dict[str, str]:
    """The machine and the versions of the benchmarked packages (missing: "not installed")."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as handle:
            cpu = next(
                (line.split(":", 1)[1].strip() for line in handle if line.startswith("model name")),
                cpu,
            )
    except OSError:
        pass
    info = {
        "machine": platform.machine(),
        "cpus": str(os.cpu_count()),
        "cpu": cpu or "unknown",
        "system": platform.platform(),
        "python": platform.python_version(),
        "load before": _load_average(),
    }
    for package in _VERSIONS:
        try:
            info[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            info[package] = "not installed"
    try:
        import numba

        info["numba threads"] = str(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    except ImportError:
        pass
    return info


def run_bench(
    arm: SRSArm | None = None,
    *,
    samples: int = 300,
    repeats: int = 10,
    rounds: int = 3,
    seed: int = 0,
    peers: Sequence[str] | None = None,
    batch_sizes: Sequence[int] = (1_000, 100_000),
    numpy_batch_size: int = 1_000,
    skip_batch: bool = False,
    batch_runs: int = 5,
    busy: Sequence[int] = (0, 3),
    load_sizes: Sequence[int] = (100, 1_000, 10_000, 100_000),
) -> BenchReport:
    """Time every available peer on the same ``samples`` problems (:func:`sample_problems`).

    Each peer first runs every problem once (warm-up; its residual is measured there). Then, in
    each of ``rounds`` rounds, every peer in turn runs each problem ``repeats`` times back to
    back. A problem's time per call is the least of its rounds' means (the one least disturbed
    by other work on the machine; the rounds interleave the peers, so a disturbance does not
    fall on one peer only); the median and p90 are over the problems.

    Args:
        arm: The arm (default: :meth:`SRSArm.kuka_iiwa14`).
        samples: Number of problems (configurations and twists).
        repeats: Timed calls per problem and round.
        rounds: Interleaved timing rounds.
        seed: Seed of the problems.
        peers: Names from :data:`PEER_NAMES` to run (default: all).
        batch_sizes: Rows of the compiled ``solve_batch`` throughput runs.
        numpy_batch_size: Rows of the numpy-reference ``solve_batch`` run (0: none).
        skip_batch: Skip the batch runs.
        batch_runs: Timed calls per compiled batch size (the numpy reference: 1); the fastest
            gives the throughput.
        busy: Busy-loop processes of the batch-under-load table (:func:`batch_under_load`),
            one column of conditions each; () skips the table.
        load_sizes: Rows of the batch-under-load table.
    """
    for value, parameter in ((samples, "samples"), (repeats, "repeats"), (rounds, "rounds")):
        check_integer(value, parameter, 1, 10**9)
    check_integer(seed, "seed", 0, 2**63 - 1)
    arm = SRSArm.kuka_iiwa14() if arm is None else arm
    machine = machine_info()
    q, twists = sample_problems(arm, samples, seed)
    # The batch runs first, before any peer is imported: some peers leave worker threads (BLAS
    # pools, solvers) that compete with numba's threads for the cores long after they return.
    batch_throughputs: list[tuple[str, int, float]] = []
    batch_loads: tuple[BatchLoadResult, ...] = ()
    if not skip_batch:
        runs = [("srsik compiled", int(n)) for n in batch_sizes]
        runs += [("srsik numpy reference", int(numpy_batch_size))] if numpy_batch_size else []
        batch_throughputs = _batch_throughputs(arm, q, twists, runs, batch_runs)
        if busy:
            batch_loads = batch_under_load(arm, sizes=load_sizes, busy=busy, seed=seed)
    built, skipped = build_peers(arm, peers)
    steps = _time_steps(arm, built, q, twists, repeats, rounds)
    reference = next((row.median_us for row in steps if row.name == REFERENCE), math.nan)
    single = 1e6 / reference if math.isfinite(reference) else math.nan
    batches = [
        BatchResult(label, count, throughput, throughput / single)
        for label, count, throughput in batch_throughputs
    ]
    notes = []
    if not skip_batch and not math.isfinite(reference):
        notes.append("batch ratios need the srsik-compiled single-step row")
    machine["load after"] = _load_average()
    return BenchReport(
        arm=arm.name,
        samples=samples,
        repeats=repeats,
        rounds=rounds,
        machine=machine,
        steps=steps,
        batches=tuple(batches),
        batch_loads=batch_loads,
        skipped=tuple(skipped),
        notes=tuple(notes),
    )


def _batch_throughputs(
    arm: SRSArm,
    q: np.ndarray,
    twists: np.ndarray,
    runs: Sequence[tuple[str, int]],
    batch_runs: int,
) -> list[tuple[str, int, float]]:
    """(label, rows, steps/s) of ``solve_batch`` for each (label, rows) run: the problems
    ``q`` (n, 7) and ``twists`` (n, 6) repeated to the rows; the fastest of ``batch_runs``
    calls for the compiled backend, one call for the numpy reference."""
    found = []
    for label, count in runs:
        backend = "numpy" if "numpy" in label else "compiled"
        solver = SingularityConsistentSolver(arm, backend=backend)
        rows = np.resize(np.arange(len(q)), count)
        throughput = _batch_throughput(
            solver, q[rows], twists[rows], batch_runs if backend == "compiled" else 1
        )
        found.append((label, count, throughput))
    return found


def _time_steps(
    arm: SRSArm,
    built: Sequence[Peer],
    q: np.ndarray,
    twists: np.ndarray,
    repeats: int,
    rounds: int,
) -> tuple[StepResult, ...]:
    """Each peer's row: a warm-up over the problems that measures its residual, then the best
    of ``rounds`` interleaved rounds of ``repeats`` calls per problem (microseconds)."""
    configurations = [np.ascontiguousarray(row) for row in q]
    twist_rows = [np.ascontiguousarray(row) for row in twists]
    residuals = {}
    for peer in built:
        residuals[peer.key] = math.nan
        if peer.rates is not None:
            residuals[peer.key] = max(
                relative_residual(arm, row, twist, np.asarray(peer.rates(row, twist), float))
                for row, twist in zip(configurations, twist_rows, strict=True)
            )
        else:
            for row, twist in zip(configurations, twist_rows, strict=True):
                peer.step(row, twist)  # warm-up
    best = {peer.key: np.full(len(q), np.inf) for peer in built}
    for _ in range(rounds):
        for peer in built:
            per_call = _time_per_call(peer.step, configurations, twist_rows, repeats)
            np.minimum(best[peer.key], per_call, out=best[peer.key])
    reference = float(np.median(best[REFERENCE])) if REFERENCE in best else math.nan
    return tuple(
        StepResult(
            name=peer.key,
            label=peer.label,
            median_us=float(np.median(best[peer.key])),
            p90_us=float(np.percentile(best[peer.key], 90)),
            ratio=float(np.median(best[peer.key])) / reference,
            residual=residuals[peer.key],
            includes=peer.includes,
        )
        for peer in built
    )


# ------------------------------------------------------------------------------ output
def format_report(report: BenchReport) -> str:
    """The report as a plain-text table (what ``srsik bench`` prints)."""
    m = report.machine
    versions = ", ".join(
        f"{package} {m[package]}" for package in _VERSIONS if m.get(package) != "not installed"
    )
    missing = [package for package in _VERSIONS if m.get(package) == "not installed"]
    lines = [
        f"srsik bench: one velocity-IK step (flange twist -> joint rates), {report.arm}",
        f"{report.samples} problems x {report.repeats} calls, best of {report.rounds} rounds; "
        f"|v| = {LINEAR_SPEED} m/s, |omega| = {ANGULAR_SPEED} rad/s; dt = {DT * 1e3:g} ms "
        "(mink, pink, Drake)",
        f"machine: {m['machine']}, {m['cpus']} CPUs ({m['cpu']}), {m['system']}, "
        f"Python {m['python']}; load average {m.get('load before', '?')} before, "
        f"{m.get('load after', '?')} after",
        f"versions: {versions}" + (f"; not installed: {', '.join(missing)}" if missing else ""),
    ]
    if "numba threads" in m:
        lines[-1] += f"; numba threads {m['numba threads']}"
    lines += [
        "",
        f"{'step':40s} {'median us':>10s} {'p90 us':>10s} {'x srsik':>9s} {'max resid.':>11s}",
    ]
    for row in report.steps:
        residual = "n/a" if math.isnan(row.residual) else f"{row.residual:.1e}"
        lines.append(
            f"{row.label:40s} {row.median_us:10.2f} {row.p90_us:10.2f} {row.ratio:9.2f} "
            f"{residual:>11s}"
        )
    lines.append("(x srsik: median / srsik compiled's; max resid.: max |J qdot - twist| / |twist|)")
    for skipped in report.skipped:
        lines.append(f"skipped {skipped.name}: {skipped.reason}")
    if report.batches:
        lines += [
            "",
            f"{'batch: solve_batch(Q, twists)':40s} {'N':>10s} {'steps/s':>12s} {'x single':>9s}",
        ]
        for batch in report.batches:
            lines.append(
                f"{batch.name:40s} {batch.count:10d} {batch.steps_per_second:12.4g} "
                f"{batch.ratio:9.2f}"
            )
        lines.append(
            "(fastest of the runs, measured before any peer is loaded; x single: steps/s / "
            "srsik compiled's single-step rate, 1e6 / median)"
        )
    if report.batch_loads:
        lines += ["", *format_batch_loads(report.batch_loads)]
    lines += ["", "a timed step:"]
    lines += [f"  {row.label.strip()}: {row.includes}" for row in report.steps]
    lines += list(report.notes)
    return "\n".join(lines)
