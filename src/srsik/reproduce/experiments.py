"""The two numerical experiments of the paper's section V, with the baselines.

* **A**, degenerate singular path: d3 = 0.45, d5 = 0.5, d7 = 0.08 m, n = 2,
  q(0) = [70, 20, 20, 50, 50, 20, 0] deg, flange translation along base +y at 0.4 m/s and
  rotation about base +x at 0.2 rad/s, 10 s, complete scheme (eq. 23).
* **B**, nondegenerate singular path, positioning subchain only: q_p(0) = [143.973, -137.310,
  0, 88.727] deg, wrist on a circle of radius 0.4 m tangent to the outer boundary, gamma from
  -90 to +90 deg in the x-y plane at constant speed in 10 s, eq. (24) with the minus sign, the
  path-factor rule.

Each is run with srsik and with the pseudoinverse and damped-least-squares baselines, with the
same integrator, step and command.
"""

from __future__ import annotations

import math
import pickle
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from srsik.exceptions import ReversalWarning
from srsik.model.arm import SRSArm
from srsik.motion import metrics
from srsik.motion.simulation import Trajectory, simulate
from srsik.paths.boundary import find_boundary_contacts
from srsik.paths.commands import CircularWristPath, Command, ConstantTwist
from srsik.solvers import (
    DampedLeastSquaresSolver,
    PositioningSolver,
    PseudoinverseSolver,
    SingularityConsistentSolver,
)
from srsik.solvers.base import Solver

#: What the paper reports (section V), for the comparison table.
PAPER_A: dict[str, Any] = {"crossing_times_s": [3.63, 7.6], "max_directional_error_rad": 0.0}

#: Damping of the DLS baselines (Jacobian units: m and rad). Common choices in practice.
DLS_DAMPING = 0.05
DLS_ADAPTIVE_MAX = 0.05
DLS_ADAPTIVE_THRESHOLD = 0.05


@dataclass(frozen=True)
class Experiment:
    """One experiment: the arm, the start, the command, the duration and the solvers to run.

    Attributes:
        key: "A" or "B".
        title: One-line description.
        arm, q0, command, duration: as for :func:`srsik.simulate`.
        solvers: srsik's solver(s) first, then the baselines.
        n: The SC region order used for the singular-region metrics.
        paper: What the paper reports for this experiment (:data:`PAPER_A`), or None for an
            experiment the paper does not contain.
    """

    key: str
    title: str
    arm: SRSArm
    q0: np.ndarray
    command: Command
    duration: float
    solvers: tuple[Solver, ...]
    n: int = 2
    paper: dict[str, Any] | None = None


def experiment_a() -> Experiment:
    """Experiment A of section V (degenerate singular path, complete scheme)."""
    arm = SRSArm.paper()
    return Experiment(
        key="A",
        title="degenerate singular path: constant flange twist through the elbow singularity",
        arm=arm,
        q0=np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0]),
        command=ConstantTwist([0.0, 0.4, 0.0, 0.2, 0.0, 0.0]),
        duration=10.0,
        solvers=(
            SingularityConsistentSolver(arm, n=2),
            # The other elbow branch (motion starting backwards): shows what the stated
            # conditions give if the paper's run had started reflected.
            SingularityConsistentSolver(arm, n=2, elbow_sign=-1),
            PseudoinverseSolver(arm),
            DampedLeastSquaresSolver(arm, damping=DLS_DAMPING),
            DampedLeastSquaresSolver(
                arm, damping=DLS_ADAPTIVE_MAX, adaptive=True, threshold=DLS_ADAPTIVE_THRESHOLD
            ),
        ),
        paper=PAPER_A,
    )


def experiment_b() -> Experiment:
    """Experiment B of section V (nondegenerate singular path, positioning subchain)."""
    arm = SRSArm.paper()
    return Experiment(
        key="B",
        title="nondegenerate singular path: wrist circle tangent to the outer boundary",
        arm=arm,
        q0=np.radians([143.973, -137.310, 0.0, 88.727]),
        command=CircularWristPath(arm, radius=0.4, duration=10.0, s4_sign=-1),
        duration=10.0,
        solvers=(
            PositioningSolver(arm, rule="path_factor"),
            PositioningSolver(arm, rule="singularity_consistent", n=2),
            PseudoinverseSolver(arm, subchain="positioning"),
            DampedLeastSquaresSolver(arm, damping=DLS_DAMPING, subchain="positioning"),
            DampedLeastSquaresSolver(
                arm,
                damping=DLS_ADAPTIVE_MAX,
                adaptive=True,
                threshold=DLS_ADAPTIVE_THRESHOLD,
                subchain="positioning",
            ),
        ),
    )


#: Damping values of the baselines in the iiwa experiments (Jacobian units: m and rad).
IIWA_DLS_DAMPINGS = (1e-6, 0.05)


def experiment_iiwa_line() -> Experiment:
    """KUKA iiwa 14 with its limits: a flange line pointing radially out of the workspace.

    The flange translates at 0.15 m/s along the shoulder-wrist line of q(0), orientation
    held, for 3 s: the arm must reach full extension (S4 = 0) and cannot go on.
    """
    arm = SRSArm.kuka_iiwa14()
    q0 = np.radians([20.0, 50.0, -10.0, -70.0, 30.0, 60.0, 0.0])
    outwards = arm.wrist_center(q0) - arm.shoulder
    twist = np.concatenate([0.15 * outwards / np.linalg.norm(outwards), np.zeros(3)])
    return Experiment(
        key="C",
        title="KUKA iiwa 14 with its joint limits: a flange line radially out of the workspace",
        arm=arm,
        q0=q0,
        command=ConstantTwist(twist),
        duration=3.0,
        solvers=(SingularityConsistentSolver(arm, n=2),)
        + tuple(DampedLeastSquaresSolver(arm, damping=d) for d in IIWA_DLS_DAMPINGS),
    )


def experiment_iiwa_circle() -> Experiment:
    """KUKA iiwa 14 with its limits: a wrist circle tangent to the outer boundary.

    Radius 0.25 m in the vertical plane through base x, centre direction 60 deg above the
    horizontal; the flange translates with the wrist (orientation held), gamma from -90 to
    +90 deg in 8 s. q(0) has a neutral wrist (0, 60, 0 deg) and joints 1-4 solved to put the
    wrist on the circle's start (to 3e-9 m); both elbow branches of the passage stay inside the
    joint limits. srsik uses the complete scheme with the path-factor rule.
    """
    arm = SRSArm.kuka_iiwa14()
    up = math.radians(60.0)
    centre = np.array([math.cos(up), 0.0, math.sin(up)])
    path = CircularWristPath(
        arm,
        radius=0.25,
        duration=8.0,
        s4_sign=-1,
        center_direction=centre,
        tangent_direction=np.cross([0.0, 1.0, 0.0], centre),
        as_twist=True,
    )
    q0 = np.radians([-22.514899, -33.533924, 3.803694, -81.269574, 0.0, 60.0, 0.0])
    return Experiment(
        key="D",
        title="KUKA iiwa 14 with its joint limits: a wrist circle tangent to the outer boundary",
        arm=arm,
        q0=q0,
        command=path,
        duration=8.0,
        solvers=(SingularityConsistentSolver(arm, rule="path_factor"),)
        + tuple(DampedLeastSquaresSolver(arm, damping=d) for d in IIWA_DLS_DAMPINGS),
    )


@dataclass(frozen=True)
class Run:
    """One simulation to make: a solver of an experiment at a step."""

    experiment: Experiment
    solver: Solver
    dt: float
    method: str = "rk4"

    @property
    def label(self) -> str:
        return f"{self.experiment.key} {self.solver.name} (dt = {self.dt:g} s)"

    @property
    def steps(self) -> int:
        """Integration steps: the unit of work of a progress bar (runs of one step cost
        about the same per step)."""
        return max(1, round(self.experiment.duration / self.dt))


def _simulate_run(run: Run, progress: bool = False) -> Trajectory:
    experiment = run.experiment
    with warnings.catch_warnings():
        # Experiment A's run on the other elbow branch starts reflected on purpose.
        warnings.simplefilter("ignore", ReversalWarning)
        return simulate(
            run.solver,
            experiment.q0,
            experiment.command,
            experiment.duration,
            run.dt,
            run.method,
            progress=progress,
        )


#: Wall time (s) of a first run's compilation of the kernels (:func:`warm_up` with an empty
#: numba cache, measured on a 2-core x86_64 machine); later runs read numba's on-disk cache.
COMPILE_SECONDS = 20


def warm_up(experiments: list[Experiment], dt: float, method: str = "rk4") -> float:
    """Compile (or load from numba's cache) the kernels of every solver of ``experiments``:
    two steps of each, in this process; returns the wall time (s).

    Run once before a process pool forks its workers, so that they inherit the kernels
    instead of compiling them each. Each solver is pickled here too: numba registers a kernel
    for unpickling when it is first pickled, and a worker forked after that finds the kernels
    a task's solver refers to in its own memory (forked before, it would rebuild and compile
    them anew, about 10 s per worker).
    """
    started = time.perf_counter()
    for experiment in experiments:
        for solver in experiment.solvers:
            _simulate_run(Run(replace(experiment, duration=2 * dt), solver, dt, method))
            pickle.dumps(solver)
    return time.perf_counter() - started


def run_all(
    runs: list[Run],
    *,
    jobs: int = 1,
    progress: bool = True,
    on_done: Callable[[Run, Trajectory], None] | None = None,
) -> list[Trajectory]:
    """Simulate every run (independent, so spread over ``jobs`` processes); same order as ``runs``.

    Args:
        progress: with one job, a progress bar per long run.
        on_done: called with each run and its trajectory as it finishes (in any order).
    """
    if jobs <= 1:
        results = []
        for run in runs:
            results.append(_simulate_run(run, progress))
            if on_done:
                on_done(run, results[-1])
        return results
    # Longest runs first (7 joints before positioning only, small steps first).
    order = sorted(range(len(runs)), key=lambda i: (-runs[i].experiment.q0.shape[0], runs[i].dt))
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(_simulate_run, runs[i]): i for i in order}
        trajectories: dict[int, Trajectory] = {}
        for future in as_completed(futures):
            index = futures[future]
            trajectories[index] = future.result()
            if on_done:
                on_done(runs[index], trajectories[index])
    return [trajectories[i] for i in range(len(runs))]


def run_experiment(
    experiment: Experiment,
    dt: float = 2e-3,
    method: str = "rk4",
    *,
    jobs: int = 1,
    progress: bool = True,
) -> dict[str, Trajectory]:
    """Run every solver of one experiment at one step; returns solver name -> trajectory."""
    runs = [Run(experiment, solver, dt, method) for solver in experiment.solvers]
    results = run_all(runs, jobs=jobs, progress=progress)
    return {run.solver.name: trajectory for run, trajectory in zip(runs, results, strict=True)}


#: A run "gets through" when it completes, stays this close to the commanded path (m, and rad
#: for the flange orientation) and passes the elbow singularity (see :func:`evaluate`).
PASS_TOLERANCE = 1e-3


def _directional_entries(trajectory: Trajectory) -> dict[str, Any]:
    errors = metrics.directional_errors(trajectory)
    entry: dict[str, Any] = {}
    for part in ("linear", "angular"):
        error = errors.get(part)
        entry[f"max_{part}_error_to_line_rad"] = error.max_to_line if error else None
        entry[f"max_{part}_error_against_scaled_rad"] = error.max_against_scaled if error else None
        entry[f"{part}_backwards_fraction"] = error.backwards_fraction if error else None
        entry[f"max_{part}_stray_speed"] = error.stray if error else None
    return entry


def evaluate(
    experiment: Experiment, trajectories: dict[str, Trajectory]
) -> dict[str, dict[str, Any]]:
    """Every metric of the report, per solver, in plain JSON types (s, m, rad, rad/s; None
    where a quantity does not apply).

    "Gets through": for experiment A (straight line) the run completes, crosses S4 = 0 at least
    once and stays within ``PASS_TOLERANCE`` of the commanded line and orientation; for B (tangent
    circle) it completes, ends on the other elbow branch and stays within ``PASS_TOLERANCE`` of
    the circle.
    """
    results: dict[str, dict[str, Any]] = {}
    for name, trajectory in trajectories.items():
        entry = _run_entries(experiment, trajectory)
        entry.update(_limit_entries(experiment.arm, trajectory))
        if isinstance(experiment.command, ConstantTwist):
            entry.update(_line_entries(experiment.command, trajectory, entry["crossing_times_s"]))
        if isinstance(experiment.command, CircularWristPath):
            entry.update(
                _circle_entries(experiment.command, trajectory, entry["changes_elbow_branch"])
            )
        results[name] = entry
    return results


def _run_entries(experiment: Experiment, trajectory: Trajectory) -> dict[str, Any]:
    """The metrics of any run: status, crossings, directions, joint rates, scale."""
    peaks = metrics.peak_joint_rates(trajectory)
    return {
        "status": trajectory.status,
        "message": trajectory.message,
        "simulated_time_s": float(trajectory.time[-1]),
        "stop_joint_rate_rad_s": trajectory.stop_joint_rate,
        "stop_time_s": trajectory.stop_time,
        "crossing_times_s": metrics.crossing_times(trajectory),
        "changes_elbow_branch": metrics.changes_elbow_branch(trajectory),
        **_directional_entries(trajectory),
        "peak_joint_rate_rad_s": float(peaks.max()),
        "peak_joint_rates_rad_s": [float(x) for x in peaks],
        "time_in_singular_region_s": metrics.time_in_singular_region(trajectory, experiment.n),
        "scale_min": float(trajectory.scale.min()),
        "scale_max": float(trajectory.scale.max()),
        "inexact_samples": int((~trajectory.exact).sum()),
        "samples": len(trajectory),
        "initial_boundary_distance_m": float(trajectory.measures["boundary_distance"][0]),
        "elbow_rate_sign_flips_per_s": metrics.rate_sign_flips_per_second(trajectory, 3),
    }


def _limit_entries(arm: SRSArm, trajectory: Trajectory) -> dict[str, Any]:
    """The joint-limit metrics: the limit scale, and the margins where the arm has limits."""
    entry: dict[str, Any] = {
        "min_limit_scale": float(trajectory.limit_scale.min()),
        "time_limited_s": float(np.diff(trajectory.time)[trajectory.limit_active[:-1]].sum()),
    }
    if arm.max_joint_rates is not None:
        entry["peak_rate_over_velocity_limit"] = metrics.peak_rate_over_limit(
            trajectory, arm.max_joint_rates
        )
    if arm.lower_limits is not None and arm.upper_limits is not None:
        entry["position_limit_margin_rad"] = metrics.position_limit_margin(
            trajectory, arm.lower_limits, arm.upper_limits
        )
    return entry


def _line_entries(
    command: ConstantTwist, trajectory: Trajectory, crossings: list[float]
) -> dict[str, Any]:
    """A constant-twist command: the deviations from its flange path, where S4 = 0 is crossed,
    and whether the run gets through."""
    position, orientation = metrics.twist_path_deviation(trajectory, command)
    return {
        "max_path_deviation_m": float(position.max()),
        "max_orientation_deviation_rad": float(orientation.max()),
        "crossing_path_parameters_s": metrics.crossing_path_parameters(trajectory, command),
        "gets_through": bool(
            trajectory.completed
            and crossings
            and position.max() < PASS_TOLERANCE
            and orientation.max() < PASS_TOLERANCE
        ),
    }


def _circle_entries(
    path: CircularWristPath, trajectory: Trajectory, changes_branch: bool
) -> dict[str, Any]:
    """A wrist circle: the deviation from it, the speed at the crossings, the end point error,
    the orientation drift (where commanded), and whether the run gets through."""
    deviation = metrics.wrist_path_deviation(trajectory, path)
    entry: dict[str, Any] = {
        "max_path_deviation_m": float(deviation.max()),
        "initial_path_deviation_m": float(deviation[0]),
        "speed_at_crossings_m_s": metrics.speed_at_crossings(trajectory),
        "commanded_speed_m_s": abs(path.radius * path.gamma_rate),
        "final_position_error_m": float(
            np.linalg.norm(trajectory.wrist_center[-1] - path.position(path.gamma_end))
        ),
    }
    if path.as_twist and trajectory.flange_pose is not None:
        # The orientation is commanded to stay as it was at the start.
        entry["max_orientation_deviation_rad"] = float(metrics.orientation_drift(trajectory).max())
    entry["gets_through"] = bool(
        trajectory.completed and changes_branch and deviation.max() < PASS_TOLERANCE
    )
    return entry


def boundary_contacts(
    command: ConstantTwist, arm: SRSArm, q0: np.ndarray, span: float = 20.0
) -> list[float]:
    """Path parameters s in [-span, span] (s at full speed) where the commanded wrist path
    meets the outer boundary r_s = d3 + d5.

    Independent of any solver: the flange pose along a constant twist is known in closed
    form, so is the wrist centre (:meth:`ConstantTwist.wrist_centers`), and the contacts are
    the zeros of the boundary function (:func:`srsik.paths.boundary.find_boundary_contacts`, on a
    grid of 400 points per second).
    """
    start = arm.fk(q0)
    contacts = find_boundary_contacts(
        arm,
        lambda s: command.wrist_centers(arm, start, s),
        -span,
        span,
        samples=int(400 * span) + 1,
    )
    return [float(c.s) for c in contacts if c.boundary == "outer"]
