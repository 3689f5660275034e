"""Fixed-step integration of a solver along a command, and the recorded trajectory.

:func:`simulate` integrates q' = solver.solve(q, command(t, q)).qdot with RK4 (default) or
explicit Euler, and records at every step what a user needs to judge the run: joint angles and
rates, the commanded and the achieved command-space velocity, the applied scale b, the
singularity measures and the flange pose. A run stops early, with its status saying why, when
the solver refuses a configuration or a joint rate exceeds ``max_joint_rate`` (a diverging
baseline); it never returns NaN.
"""

from __future__ import annotations

import csv
import functools
import inspect
import json
import math
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from srsik._validation import as_vector, check_real, check_step_count
from srsik.exceptions import (
    InvalidParameterError,
    TrajectoryFileError,
    UnsupportedConfigurationError,
)
from srsik.method.limits import LimitPolicy, check_step
from srsik.model.arm import SRSArm
from srsik.motion.events import limit_policy, limit_signature
from srsik.motion.integrator import Point, euler_step, located_step, rk4_step
from srsik.paths.commands import Command, CommandSample
from srsik.solvers.base import Solution, Solver

METHODS = ("rk4", "euler")
#: Default joint rate (rad/s) above which a run is stopped as diverged.
MAX_JOINT_RATE = 1e3

#: Per-sample measures recorded from ``Solution.measures`` (positioning runs have no s6, c5).
#: The entries every file written by Trajectory.save holds.
_REQUIRED_ENTRIES = (
    "meta",
    "time",
    "q",
    "qdot",
    "command",
    "achieved",
    "scale",
    "exact",
    "wrist_center",
)

MEASURE_FIELDS = ("s4", "r_s", "boundary_distance", "s2", "c3", "shoulder_index", "s6", "c5")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated run, one row per time sample (N samples, N - 1 steps).

    Attributes:
        time: (N,) s.
        q, qdot: (N, n_q) joint angles (rad) and the solver's joint rates (rad/s) at each sample.
        command: (N, m) what the command callable returned (m = 6: flange twist; m = 3: wrist
            velocity), i.e. what the user asked for; a path-factor solver follows its tangential
            part plus S4 times the path's ratio, and any difference shows in the metrics.
        achieved: (N, m) what the rates produce, J(q) qdot (or J_v qdot), from the arm's Jacobian.
        scale: (N,) the factor the solver applied (b, times kappa when a joint limit acted).
        limit_scale: (N,) kappa, the joint limits' share of ``scale`` (1 where none acted).
        limit_active: (N,) whether a joint limit bound the solution (srsik: kappa < 1;
            baselines: a clipped joint). The gentle avoidance self-motion does not count.
        exact: (N,) whether the solver's solution was exact (no bounded inverse or damping).
        measures: name -> (N,) singularity measures (see ``MEASURE_FIELDS``).
        wrist_center: (N, 3) m, base frame.
        flange_pose: (N, 4, 4) base frame, or None for a positioning-only run (``arm.fk``:
            the TCP's with a tool, as ``command`` and ``achieved`` are the TCP's twists).
        solver_name, method, dt: how the run was made.
        status: ``"completed"``, ``"diverged"`` (a joint rate above the limit) or
            ``"unsupported"`` (the solver refused a configuration).
        message: Why the run stopped early ("" when completed).
        stop_joint_rate: The joint rate (rad/s) that stopped a diverged run, else None.
        stop_time: The (stage) time at which a run stopped early, s, else None.
    """

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    command: np.ndarray
    achieved: np.ndarray
    scale: np.ndarray
    limit_scale: np.ndarray
    limit_active: np.ndarray
    exact: np.ndarray
    measures: dict[str, np.ndarray]
    wrist_center: np.ndarray
    flange_pose: np.ndarray | None
    solver_name: str
    method: str
    dt: float
    status: str = "completed"
    message: str = ""
    stop_joint_rate: float | None = None
    stop_time: float | None = None

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def completed(self) -> bool:
        """True when the run reached the requested duration."""
        return self.status == "completed"

    # ------------------------------------------------------------------ persistence
    def _arrays(self) -> dict[str, Any]:
        arrays: dict[str, Any] = {
            "time": self.time,
            "q": self.q,
            "qdot": self.qdot,
            "command": self.command,
            "achieved": self.achieved,
            "scale": self.scale,
            "limit_scale": self.limit_scale,
            "limit_active": self.limit_active,
            "exact": self.exact,
            "wrist_center": self.wrist_center,
        }
        if self.flange_pose is not None:
            arrays["flange_pose"] = self.flange_pose
        arrays.update({f"measure_{name}": values for name, values in self.measures.items()})
        return arrays

    def save(self, path: str | Path) -> Path:
        """Write the trajectory to a ``.npz`` file; returns the path written."""
        path = Path(path)
        meta = {
            "solver_name": self.solver_name,
            "method": self.method,
            "dt": self.dt,
            "status": self.status,
            "message": self.message,
            "stop_joint_rate": self.stop_joint_rate,
            "stop_time": self.stop_time,
        }
        np.savez_compressed(path, meta=np.array(json.dumps(meta)), **self._arrays())
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save`.

        Raises:
            InvalidParameterError: ``path`` is not a str or Path.
            TrajectoryFileError: the file is not a trajectory written by :meth:`save` (not an
                ``.npz`` archive, or entries missing or inconsistent).
            OSError: the file cannot be read (e.g. it does not exist).
        """
        if not isinstance(path, (str, Path)):
            raise InvalidParameterError("path", path, "must be a str or pathlib.Path")
        path = Path(path)
        with path.open("rb") as handle:  # closed also when numpy refuses the content
            try:
                data = np.load(handle, allow_pickle=False)
            except (ValueError, EOFError, OSError, zipfile.BadZipFile) as error:
                raise TrajectoryFileError(str(path), f"not an .npz archive ({error})") from None
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise TrajectoryFileError(str(path), "a single .npy array, not an .npz archive")
            with data:
                try:
                    return cls._from_archive(data)
                except (KeyError, ValueError, TypeError, IndexError) as error:
                    missing = sorted(set(_REQUIRED_ENTRIES) - set(data.files))
                    reason = f"missing {missing}" if missing else f"unreadable ({error!r})"
                    raise TrajectoryFileError(str(path), reason) from None

    @classmethod
    def _from_archive(cls, data: Any) -> Trajectory:
        meta = json.loads(str(data["meta"][()]))
        measures = {
            key.removeprefix("measure_"): data[key]
            for key in data.files
            if key.startswith("measure_")
        }
        count = data["time"].shape[0]
        trajectory = cls(
            time=data["time"],
            q=data["q"],
            qdot=data["qdot"],
            command=data["command"],
            achieved=data["achieved"],
            scale=data["scale"],
            # Files written before the limits existed have neither field.
            limit_scale=data["limit_scale"] if "limit_scale" in data.files else np.ones(count),
            limit_active=data["limit_active"]
            if "limit_active" in data.files
            else np.zeros(count, dtype=bool),
            exact=data["exact"],
            measures=measures,
            wrist_center=data["wrist_center"],
            flange_pose=data["flange_pose"] if "flange_pose" in data.files else None,
            solver_name=str(meta["solver_name"]),
            method=str(meta["method"]),
            dt=float(meta["dt"]),
            status=str(meta["status"]),
            message=str(meta["message"]),
            stop_joint_rate=meta["stop_joint_rate"],
            stop_time=meta["stop_time"],
        )
        arrays = [trajectory.q, trajectory.qdot, trajectory.command, trajectory.achieved]
        arrays += [trajectory.scale, trajectory.limit_scale, trajectory.limit_active]
        arrays += [trajectory.exact, trajectory.wrist_center, *measures.values()]
        if trajectory.flange_pose is not None:
            arrays.append(trajectory.flange_pose)
        if trajectory.time.ndim != 1 or any(a.ndim < 1 or a.shape[0] != count for a in arrays):
            raise ValueError("entries of different lengths")
        return trajectory

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per sample: time, q, qdot, command, achieved, scale, exact, measures."""
        path = Path(path)
        n_q = self.q.shape[1]
        velocity = ["vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"]
        velocity = velocity[: self.command.shape[1]]
        flange = (
            []
            if self.flange_pose is None
            else (
                ["flange_x_m", "flange_y_m", "flange_z_m"]
                + [f"flange_r{i}{j}" for i in range(1, 4) for j in range(1, 4)]
            )
        )
        header = (
            ["time_s"]
            + [f"q{i + 1}_rad" for i in range(n_q)]
            + [f"qdot{i + 1}_rad_s" for i in range(n_q)]
            + [f"command_{name}" for name in velocity]
            + [f"achieved_{name}" for name in velocity]
            + ["scale", "limit_scale", "exact"]
            + list(self.measures)
            + ["wrist_x_m", "wrist_y_m", "wrist_z_m"]
            + flange
        )
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            for k in range(len(self)):
                writer.writerow(
                    [f"{self.time[k]:.9g}"]
                    + [f"{x:.17g}" for x in self.q[k]]
                    + [f"{x:.17g}" for x in self.qdot[k]]
                    + [f"{x:.17g}" for x in self.command[k]]
                    + [f"{x:.17g}" for x in self.achieved[k]]
                    + [f"{self.scale[k]:.17g}", f"{self.limit_scale[k]:.17g}", int(self.exact[k])]
                    + [f"{values[k]:.17g}" for values in self.measures.values()]
                    + [f"{x:.17g}" for x in self.wrist_center[k]]
                    + (
                        []
                        if self.flange_pose is None
                        else [f"{x:.17g}" for x in self.flange_pose[k, :3, 3]]
                        + [f"{x:.17g}" for x in self.flange_pose[k, :3, :3].ravel()]
                    )
                )
        return path


def _command_value(sample: CommandSample | ArrayLike) -> np.ndarray:
    value = sample.value if isinstance(sample, CommandSample) else sample
    return np.asarray(value, dtype=float)


def _takes_arm_angle_rate(solver: Solver) -> bool:
    """Whether ``solver.solve`` has an ``arm_angle_rate`` keyword (or takes any keyword); read
    once per solve function (every RK stage of a run that carries a rate asks)."""
    solve = solver.solve
    function = getattr(solve, "__func__", None)  # a method: its function, shared by instances
    return _accepts_arm_angle_rate(solve) if function is None else _cached_accepts(function)


def _accepts_arm_angle_rate(solve: Callable[..., object]) -> bool:
    try:
        parameters = inspect.signature(solve).parameters.values()
    except (TypeError, ValueError):  # no signature to read (a builtin): assume not
        return False
    return any(
        p.kind is inspect.Parameter.VAR_KEYWORD
        or (p.name == "arm_angle_rate" and p.kind is not inspect.Parameter.POSITIONAL_ONLY)
        for p in parameters
    )


_cached_accepts = functools.cache(_accepts_arm_angle_rate)


def _solve(solver: Solver, q: np.ndarray, sample: CommandSample | ArrayLike) -> Solution:
    """Call the solver with the command, passing a path factor only to the rule that uses it
    and an arm-angle rate only when the sample carries one.

    Raises:
        InvalidParameterError: naming ``command``, when a sample carries an ``arm_angle_rate``
            and the solver's ``solve`` has no such parameter.
    """
    if isinstance(sample, CommandSample):
        keywords: dict[str, float | None] = {}
        if getattr(solver, "rule", None) == "path_factor":
            keywords["radial_velocity_over_s4"] = sample.radial_velocity_over_s4
        if sample.arm_angle_rate is not None:
            if not _takes_arm_angle_rate(solver):
                raise InvalidParameterError(
                    "command",
                    sample,
                    f"carries an arm_angle_rate but {solver.name}.solve has no such parameter",
                )
            keywords["arm_angle_rate"] = sample.arm_angle_rate
        if keywords:
            return solver.solve(q, sample.value, **keywords)
        return solver.solve(q, sample.value)
    return solver.solve(q, sample)


class _Recorder:
    """Collects the per-sample rows of a run."""

    def __init__(self) -> None:
        self.rows: dict[str, list] = {
            key: []
            for key in (
                "time",
                "q",
                "qdot",
                "command",
                "scale",
                "limit_scale",
                "limit_active",
                "exact",
            )
        }
        self.measures: dict[str, list[float]] = {name: [] for name in MEASURE_FIELDS}
        self.arm: SRSArm | None = None
        self.twist_commands = True

    def add(self, t: float, commanded: np.ndarray, solution: Solution) -> None:
        q = solution.q
        self.arm = solution.arm
        rows = self.rows
        rows["time"].append(t)
        rows["q"].append(q)
        rows["qdot"].append(solution.qdot)
        rows["command"].append(commanded)
        # Achieved twists, wrist centres and flange poses are computed for the whole run at once
        # (SRSArm.*_batch, the per-sample values to round-off).
        self.twist_commands = solution.command.shape[0] == 6
        rows["scale"].append(solution.scale)
        limits = solution.limits
        rows["limit_scale"].append(limits.velocity_scale)
        rows["limit_active"].append(limits.active)
        rows["exact"].append(solution.exact)
        measures = solution.measures
        for name in MEASURE_FIELDS:
            value = getattr(measures, name)
            if value is not None:
                self.measures[name].append(value)

    def trajectory(
        self,
        solver: Solver,
        method: str,
        dt: float,
        status: str,
        message: str,
        stop_joint_rate: float | None,
        stop_time: float | None,
    ) -> Trajectory:
        rows = self.rows
        q, qdot = np.array(rows["q"]), np.array(rows["qdot"])
        arm = self.arm
        assert arm is not None  # a run records at least its first state
        flange_pose = arm.fk_batch(q) if q.shape[1] == 7 else None
        if self.twist_commands:  # Solution.achieved: J(q) qdot, or J_v(q) qdot[:4]
            achieved = np.matmul(arm.jacobian_batch(q), qdot[:, :, None])[:, :, 0]
        else:
            achieved = np.matmul(arm.position_jacobian_batch(q), qdot[:, :4, None])[:, :, 0]
        wrist_center = arm.wrist_center_batch(q)
        return Trajectory(
            time=np.array(rows["time"]),
            q=q,
            qdot=qdot,
            command=np.array(rows["command"]),
            achieved=achieved,
            scale=np.array(rows["scale"]),
            limit_scale=np.array(rows["limit_scale"]),
            limit_active=np.array(rows["limit_active"], dtype=bool),
            exact=np.array(rows["exact"], dtype=bool),
            measures={k: np.array(v) for k, v in self.measures.items() if v},
            wrist_center=wrist_center,
            flange_pose=flange_pose,
            solver_name=solver.name,
            method=method,
            dt=dt,
            status=status,
            message=message,
            stop_joint_rate=stop_joint_rate,
            stop_time=stop_time,
        )


def _step_count(duration: float, dt: float) -> int:
    return math.ceil(duration / dt - 1e-9)


def _steps(duration: float, dt: float) -> Iterator[tuple[float, float]]:
    """(t, h) of each step: fixed h = dt, the last one shortened to end at ``duration``."""
    for k in range(_step_count(duration, dt)):
        t = k * dt
        yield t, min(dt, duration - t)


def simulate(
    solver: Solver,
    q0: ArrayLike,
    command: Command,
    duration: float,
    dt: float = 1e-3,
    method: str = "rk4",
    *,
    max_joint_rate: float = MAX_JOINT_RATE,
    progress: bool = True,
    limit_events: bool = True,
) -> Trajectory:
    """Integrate q' = solver.solve(q, command(t, q)).qdot from q0 for ``duration`` seconds.

    Args:
        solver: Any solver with the ``solve(q, command) -> Solution`` protocol.
        q0: Initial joint angles, rad ((7,) or, for positioning solvers, (4,)).
        command: ``command(t, q)`` returning the solver's command or a ``CommandSample``.
        duration: Simulated time, s (> 0).
        dt: Fixed step, s (> 0); the last step is shortened to end exactly at ``duration``.
        method: ``"rk4"`` (classic fourth order) or ``"euler"`` (explicit).
        max_joint_rate: Stop the run as ``"diverged"`` when any joint rate (at any RK stage)
            exceeds this, rad/s.
        progress: Show a progress bar (tqdm) if the run takes longer than about a second.
        limit_events: With RK4 on an arm with joint limits, split a step where a joint reaches
            or leaves a rate bound (:func:`srsik.method.limits.bound_pattern` changes): the rates
            have a kink or a jump there, and RK4 across it is only first or second order. The
            point is located on the sub-step length (to 1e-10 of the step,
            :func:`srsik.motion.integrator.located_step`) and RK4 restarts from it; the
            samples stay on the dt grid. False: plain RK4.

    Returns:
        The recorded :class:`Trajectory`, one sample per step plus the final state.

    Raises:
        InvalidParameterError: a bad solver, command (not callable), duration, dt (also more
            than 1e8 steps), method or max_joint_rate.
        UnsupportedConfigurationError: the solver refuses q0 itself.
    """
    duration, dt, max_joint_rate = _check_run(solver, command, duration, dt, method, max_joint_rate)
    q = as_vector(q0, "q0", (4, 7))
    start = getattr(solver, "start", None)
    if callable(start):  # a new motion: the SC solvers take the elbow branch of q0
        start(q)
    policy = limit_policy(solver) if limit_events and method == "rk4" else None
    run = _Run(solver, command, max_joint_rate, policy)
    bar = tqdm(
        total=_step_count(duration, dt),
        desc=solver.name,
        unit="step",
        delay=1.0,  # shown only for runs longer than about a second
        mininterval=0.5,
        disable=not progress,
        leave=False,
    )
    try:
        return run.integrate(q, duration, dt, method, bar.update)
    finally:
        bar.close()


def _check_run(
    solver: Solver,
    command: Command,
    duration: float,
    dt: float,
    method: str,
    max_joint_rate: float,
) -> tuple[float, float, float]:
    """simulate()'s arguments checked: (duration, dt, max_joint_rate) as floats."""
    if not callable(getattr(solver, "solve", None)) or not isinstance(
        getattr(solver, "name", None), str
    ):
        raise InvalidParameterError(
            "solver", solver, "must have a solve(q, command) method and a str name"
        )
    if not callable(command):
        raise InvalidParameterError("command", command, "must be callable: command(t, q)")
    if not isinstance(method, str) or method not in METHODS:
        raise InvalidParameterError("method", method, f"must be one of {METHODS}")
    duration = check_real(duration, "duration", minimum=0.0)
    dt = check_real(dt, "dt", minimum=0.0, maximum=duration)
    if isinstance(getattr(solver, "arm", None), SRSArm):
        check_step(dt, getattr(solver, "limits", None), solver.arm)
    check_step_count(duration, dt)
    return duration, dt, check_real(max_joint_rate, "max_joint_rate", minimum=0.0)


class _Diverged(Exception):
    def __init__(self, rate: float, t: float) -> None:
        self.rate, self.t = rate, t


class _Run:
    """One :func:`simulate` run: the solver along the command, and the integrator's
    :class:`srsik.motion.integrator.EventSystem` when steps are split at limit events."""

    def __init__(
        self,
        solver: Solver,
        command: Command,
        max_joint_rate: float,
        policy: LimitPolicy | None,
    ) -> None:
        self.solver, self.command, self.max_joint_rate = solver, command, max_joint_rate
        self.policy = policy
        self.recorder = _Recorder()
        self.stage_time = 0.0  # the time of the last evaluation (for a refusal's message)
        # The point at the end of a located step: the next sample's solution and command.
        self.ahead: Point | None = None

    def solve(self, t: float, x: np.ndarray) -> tuple[Solution, np.ndarray]:
        """The solution and the commanded value at (t, x)."""
        self.stage_time = t
        sample = self.command(t, x)
        return _solve(self.solver, x, sample), _command_value(sample)

    def check(self, solution: Solution, t: float) -> np.ndarray:
        """The solution's joint rates, or _Diverged above ``max_joint_rate``."""
        peak = float(np.max(np.abs(solution.qdot)))
        if not peak <= self.max_joint_rate:
            raise _Diverged(peak, t)
        return solution.qdot

    def rates(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.check(self.solve(t, x)[0], t)

    def advance(self, point: Point, length: float) -> np.ndarray:
        return rk4_step(self.rates, point.time, point.x, length, point.rates)

    def evaluate(self, time: float, x: np.ndarray) -> Point:
        solution, commanded = self.solve(time, x)
        assert self.policy is not None  # only located steps evaluate points
        signature = limit_signature(solution, self.policy)
        return Point(time, x, solution.qdot, signature, (solution, commanded))

    def probe(self, time: float, x: np.ndarray) -> Point:
        point = self.evaluate(time, x)
        self.check(point.payload[0], time)
        return point

    def sample(self, t: float, x: np.ndarray) -> tuple[Solution, np.ndarray]:
        """The solution and command at a sample (already evaluated by a located step)."""
        ahead = self.ahead
        if ahead is not None and ahead.time == t and ahead.x is x:
            return ahead.payload
        return self.solve(t, x)

    def integrate(
        self, q: np.ndarray, duration: float, dt: float, method: str, tick: Callable[[], Any]
    ) -> Trajectory:
        """Run from q for ``duration`` in steps of dt, recording every sample; a run that
        diverges or is refused stops with the matching status."""
        recorder, policy = self.recorder, self.policy
        status, message, stop_rate, stop_time = "completed", "", None, None
        try:
            for k, (t, h) in enumerate(_steps(duration, dt)):
                # The k1 stage is the recorded sample (recorded before it is checked, so a
                # run always holds at least its first state).
                solution, commanded = self.sample(t, q)
                recorder.add(t, commanded, solution)
                k1 = self.check(solution, t)
                if method == "euler":
                    q = euler_step(q, h, k1)
                elif policy is None:
                    q = rk4_step(self.rates, t, q, h, k1)
                else:
                    start = Point(t, q, k1, limit_signature(solution, policy))
                    t_next = min((k + 1) * dt, duration)  # where the next sample is evaluated
                    self.ahead, _ = located_step(self, start, h, t_next)
                    q = self.ahead.x
                tick()
            solution, commanded = self.sample(duration, q)
            recorder.add(duration, commanded, solution)
        except _Diverged as error:
            status, stop_rate, stop_time = "diverged", error.rate, error.t
            limit = self.max_joint_rate
            message = f"joint rate {error.rate:.3g} rad/s > {limit:g} at t = {error.t:.4f} s"
        except UnsupportedConfigurationError as error:
            if not recorder.rows["time"]:
                raise  # q0 itself is refused: nothing was simulated
            status, stop_time = "unsupported", self.stage_time
            message = f"at t = {self.stage_time:.4f} s: {error}"
        return recorder.trajectory(self.solver, method, dt, status, message, stop_rate, stop_time)
