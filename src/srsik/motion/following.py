"""Closed-loop following of a geometric flange path through the elbow boundary.

:class:`PathFollower` turns a flange path (:mod:`srsik.paths.flange`) into joint rates. Away
from the boundary's tangent contacts it uses the singularity-consistent solver: the command is
the path's tangent at the nominal speed plus a proportional correction of the pose error, and
the path parameter advances by the scale b the solver applies,

    twist = v(s) T(s) + K sign(b) e,      s-dot = b v(s),

so the SC slow-down and reflection act on s, never on the direction (the solver moves the
flange with b * twist exactly), and the error obeys e-dot = -|b| K e: integration drift does not
accumulate (``docs/derivation.md`` section 18).

The follower reads the wrist-centre path of the flange path once (:class:`srsik.paths.flange.
WristPath`) and classifies its contacts with the elbow boundary (:func:`srsik.paths.boundary.
find_boundary_contacts`):

* **tangent** (nondegenerate): inside a window of s around the contact, where the path's
  |S4| is below the SC region's threshold, the follower switches to the path-factor rule with
  the path's own factor (:class:`srsik.paths.boundary.TangentWindow`, the same mechanism as
  :class:`srsik.paths.boundary.TangentWristPath`): b = 1, full speed, S4 changes sign, and
  after the window the SC solver continues on the other elbow branch;
* **transversal** (degenerate: the path leaves the workspace) and **turning** (degenerate: it
  reaches the boundary at a corner and continues inside): ``at_boundary`` chooses
  ``"reflect"`` (the paper: b turns negative and s runs back along the path), ``"hold"`` (stop
  where b reaches 0 with zero joint rates, and report it) or ``"pass"`` (at a turning contact
  the arm crosses onto the other elbow branch and continues forward along the path; at a
  transversal one, where no path continues, it holds).

The modes and the policies are :mod:`srsik.motion.modes`; the steps, and their splits at the
events inside them, are :mod:`srsik.motion.integrator`'s.

With the solver's compiled backend, a constant speed and a path of the shipped segments
(:class:`StraightPath`, :class:`ArcPath`, :class:`SplinePath`, a :class:`CompositePath` of
them), :meth:`PathFollower.rates` and the RK4 step run compiled
(:mod:`srsik.motion.compiled_following` over :mod:`srsik._kernels.follow_kernels`, ~10 us
per step of four stages instead of 30-60 us per stage): the twins of this module's rates and
of :func:`srsik.motion.integrator.rk4_step`, the same results to ~1e-13. The events, the
splits and the mode changes stay here; a solve that reports or raises (and any other path or
speed profile) takes the Python path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from srsik._kernels import follow_layout
from srsik._kernels import layout as results_layout
from srsik._validation import MAX_MAGNITUDE, as_vector, check_integer, check_real, check_step_count
from srsik.exceptions import InvalidParameterError
from srsik.method.limits import check_step
from srsik.method.roots import bracket_root
from srsik.method.scaling import region_threshold
from srsik.model.arm import SRSArm
from srsik.model.rotations import cross, log_so3
from srsik.motion.compiled_following import CompiledRates, compiled_rates
from srsik.motion.events import LimitSignature, limit_policy, limit_signature
from srsik.motion.integrator import Point, located_step, rk4_step
from srsik.motion.modes import (
    BOUNDARY_POLICIES,
    BoundaryPolicy,
    FollowEvent,
    FollowMode,
    ModeMachine,
)
from srsik.paths.boundary import TangentWindow, find_boundary_contacts, tangent_windows
from srsik.paths.flange import (
    ArcPath,
    CallablePath,
    CompositePath,
    FlangePath,
    SplinePath,
    StraightPath,
    WristPath,
    as_flange_path,
    check_pose,
)
from srsik.solvers.base import CompiledSolution, Solution
from srsik.solvers.singularity_consistent import SingularityConsistentSolver

__all__ = [
    "POLICIES",
    "ArcPath",
    "CallablePath",
    "CompositePath",
    "FlangePath",
    "FollowEvent",
    "FollowRun",
    "PathFollower",
    "SplinePath",
    "StraightPath",
    "TangentWindow",
    "pose_error",
]

#: The ``at_boundary`` policies (:mod:`srsik.motion.modes`).
POLICIES = tuple(BOUNDARY_POLICIES)

#: Events (path ends, a waiting corner, joints of a CompositePath) one step may split at.
MAX_SPLITS = 64

#: How far (m, rad) the flange may start from the path (PathFollower.run's start_tolerance).
START_TOLERANCE = (0.05, 0.2)


def _s4(arm: SRSArm, q: np.ndarray) -> float:
    """S4 = sin of the model's q4 at robot joints q."""
    return math.sin(float(arm.to_model(q)[3]))


def _with_s(x: np.ndarray, s: float) -> np.ndarray:
    """The state [q, s] (8,) with its path parameter replaced."""
    state = x.copy()
    state[7] = s
    return state


def _policy(at_boundary: object) -> BoundaryPolicy:
    """The boundary policy of ``at_boundary``: a name of :data:`POLICIES` or a policy object."""
    if isinstance(at_boundary, str) and at_boundary in POLICIES:
        return BOUNDARY_POLICIES[at_boundary]()
    if isinstance(at_boundary, BoundaryPolicy) and isinstance(
        getattr(at_boundary, "name", None), str
    ):
        return at_boundary
    raise InvalidParameterError(
        "at_boundary", at_boundary, f"must be one of {POLICIES} or an srsik BoundaryPolicy"
    )


def _corners(path: FlangePath) -> np.ndarray:
    """The path's joints between segments (``path.corners``) checked: finite, strictly
    increasing, inside (s_start, s_end)."""
    try:
        corners = np.asarray(path.corners, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameterError("path.corners", path.corners, "must be numbers") from None
    inside = np.all((corners > path.s_start) & (corners < path.s_end))
    if not (np.all(np.isfinite(corners)) and inside and np.all(np.diff(corners) > 0.0)):
        raise InvalidParameterError(
            "path.corners",
            corners,
            "must be increasing path parameters strictly inside (s_start, s_end)",
        )
    return corners


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """[p_target - p; log(R_target R^T)] (6,), world frame, m and rad."""
    return np.concatenate([target[:3, 3] - pose[:3, 3], log_so3(target[:3, :3] @ pose[:3, :3].T)])


@dataclass(frozen=True)
class FollowRun:
    """A :meth:`PathFollower.run`: samples (N,) at ``time`` (s).

    Attributes:
        q: (N, 7) robot joint angles, rad; qdot: (N, 7) the joint rates applied from each
            sample, rad/s; s: (N,) path parameter; s_rate: (N,) ds/dt.
        scale: (N,) the applied scale: the SC solver's b, or +-1 (times any velocity-limit
            scale) where the path factor acts; 0 while held.
        elbow_index: (N,) S4 = sin of the model's q4.
        path_factor: (N,) whether the path factor acted at the sample.
        position_error, orientation_error: (N,) distance (m) and angle (rad) from pose(s).
        held_at: time (s) the run stopped at the boundary, or None.
        events: what happened at the boundary, in time order.
    """

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    s: np.ndarray
    s_rate: np.ndarray
    scale: np.ndarray
    elbow_index: np.ndarray
    path_factor: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    held_at: float | None
    events: tuple[FollowEvent, ...] = ()

    def summary(self, indent: str = "") -> str:
        """The run's boundary events and measured extremes as lines of text (SI units)."""
        lines = [f"event {e.kind!r} at t = {e.time:.3f} s, s = {e.s:.4f} m" for e in self.events]
        held = "never" if self.held_at is None else f"{self.held_at:.3f} s"
        lines += [
            f"s from {self.s[0]:.4f} to {self.s[-1]:.4f} m; held at: {held}",
            f"S4 from {self.elbow_index[0]:+.4g} to {self.elbow_index[-1]:+.4g}",
            f"largest pose error: {self.position_error.max():.1e} m, "
            f"{self.orientation_error.max():.1e} rad; scale b between "
            f"{self.scale.min():+.3f} and {self.scale.max():+.3f}",
            f"largest joint rate: {np.abs(self.qdot).max():.3f} rad/s",
        ]
        if self.held_at is not None:
            after = np.abs(self.qdot[self.time >= self.held_at]).max()
            lines.append(f"largest joint rate after the hold: {after:.1e} rad/s")
        return "\n".join(indent + line for line in lines)


class _Record:
    """The per-sample rows of a run."""

    NAMES = ("time", "q", "qdot", "s", "s_rate", "scale", "s4", "path_factor")

    def __init__(self) -> None:
        self.rows: dict[str, list[Any]] = {name: [] for name in self.NAMES}

    def add(self, *row: Any) -> None:
        for name, value in zip(self.NAMES, row, strict=True):
            self.rows[name].append(value)


class PathFollower:
    """Closed-loop following of a flange path through the elbow boundary (module docstring).

    Args:
        solver: A singularity-consistent solver; its arm, n, regularization, joint limits and
            backend are used. The path runs forward on the elbow branch the arm starts on
            (the solver's elbow_sign only breaks the tie at S4 = 0).
        path: The flange path (the TCP's, when the arm has a tool: ``SRSArm.with_tool``).
        speed: Nominal path speed ds/dt (m/s for the paths here), a number or a function of s;
            zero past s_end (the follower stops there) and before s_start.
        gain: K of the pose-error feedback, 1/s.
        at_boundary: ``"reflect"``, ``"hold"`` or ``"pass"`` (module docstring), or an object
            of the :class:`srsik.motion.modes.BoundaryPolicy` protocol (its own rule).
        contact_samples: Samples of the wrist path for the contact search.
        pass_tolerance: A b sign change within this distance (in s) of a turning contact is
            that contact (the policy applies to it; a radial tracking error makes the elbow
            straighten a little before the corner); elsewhere "pass" holds.
        path_factor: Use the path's own factor at tangent contacts (default). False treats
            them like the SC rule alone does (for comparison: b -> 0 at the contact).
    """

    def __init__(
        self,
        solver: SingularityConsistentSolver,
        path: FlangePath,
        speed: float | Callable[[float], float],
        *,
        gain: float = 10.0,
        at_boundary: str | BoundaryPolicy = "reflect",
        contact_samples: int = 4001,
        pass_tolerance: float = 1e-2,
        path_factor: bool = True,
    ) -> None:
        if not isinstance(solver, SingularityConsistentSolver) or solver.rule != (
            "singularity_consistent"
        ):
            raise InvalidParameterError(
                "solver", solver, "must be a SingularityConsistentSolver with the SC rule"
            )
        policy = _policy(at_boundary)
        self._path = as_flange_path(path, "path")
        if not isinstance(path_factor, bool):
            raise InvalidParameterError("path_factor", path_factor, "must be True or False")
        self.solver, self.path, self.at_boundary = solver, path, policy.name
        self.arm = solver.arm
        self.gain = check_real(gain, "gain", minimum=0.0, allow_minimum=True)
        self.pass_tolerance = check_real(pass_tolerance, "pass_tolerance", minimum=0.0)
        if callable(speed):
            self._speed = speed
        else:
            nominal = check_real(speed, "speed", minimum=0.0, allow_minimum=True)
            self._speed = lambda s: nominal
        self._build_solvers(solver)
        self._read_path(check_integer(contact_samples, "contact_samples", 3, 10**7), path_factor)
        self.machine = ModeMachine(
            policy,
            self.windows,
            self.contacts,
            self.turning,
            self.pass_tolerance,
            self._hand_over,
        )
        self._compiled = self._compile(speed)
        # The last compiled solve per branch, not yet seen by that branch's solver (whose
        # reversal report reads the side of the boundary of its last solve).
        self._unseen: dict[int, np.ndarray] = {}

    def _compile(self, speed: float | Callable[[float], float]) -> CompiledRates | None:
        """The compiled rates and step, where they apply
        (:func:`srsik.motion.compiled_following.compiled_rates`), else None."""
        return compiled_rates(
            self.solver,
            self._path,
            speed,
            self.windows,
            self.turning,
            gain=self.gain,
            pass_tolerance=self.pass_tolerance,
            threshold=self.threshold,
        )

    def _hand_over(self, branch: int) -> None:
        """The SC solver of ``branch`` takes the motion over across the boundary."""
        self._unseen.pop(branch, None)
        self._sc[branch].after_passage()

    def _show(self, branch: int) -> None:
        """Let the solver of ``branch`` see the last compiled solve made for it (the same
        solve again: its reversal report then reads the side of that configuration)."""
        results = self._unseen.pop(branch, None)
        if results is not None:
            q = results[results_layout.Q_COPY : results_layout.Q_COPY + 7].copy()
            twist = results[results_layout.COMMAND : results_layout.COMMAND + 6].copy()
            self._sc[branch].solve(q, twist)

    def _build_solvers(self, solver: SingularityConsistentSolver) -> None:
        """The SC solver of each branch, the path-factor one, and what the rates read."""
        options: dict[str, Any] = {
            "n": solver.n,
            "regularization": solver.regularization,
            "limits": solver.limits,
            "backend": solver.backend,
        }
        self._sc = {
            # Keyed by the model sign of S4 on the branch each follows forwards.
            sign: SingularityConsistentSolver(
                self.arm, elbow_sign=sign * self.arm.joint_signs[3], **options
            )
            for sign in (1, -1)
        }
        self._path_factor = SingularityConsistentSolver(self.arm, rule="path_factor", **options)
        self.threshold = region_threshold(solver.n)
        # The limits' active set is located inside a step where it changes (as in simulate).
        self._limit_policy = limit_policy(solver)
        self._solved: Solution | None = None  # the solution of the last rates() call
        self._flange_pose = solver.flange_pose_function()

    def _read_path(self, samples: int, path_factor: bool) -> None:
        """The wrist path, its boundary contacts and tangent windows, and the path's joints."""
        path = self._path
        for end in (path.s_start, path.s_end):
            check_pose(path.pose(end), f"path.pose({end:g})")
            as_vector(path.tangent(end), f"path.tangent({end:g})", (6,))
        self.wrist_path = WristPath(self.arm, path)
        s_range = (path.s_start, path.s_end)
        self.contacts = find_boundary_contacts(self.arm, self.wrist_path, *s_range, samples=samples)
        self.windows: tuple[TangentWindow, ...] = ()
        if path_factor:
            self.windows = tangent_windows(
                self.arm,
                self.wrist_path,
                self.contacts,
                self.threshold,
                s_range,
                derivative=self.wrist_path.derivative,
                samples=samples,
            )
        self._corners = _corners(path)
        self._corner_set = {float(c) for c in self._corners}
        # A turning contact at a joint of the path is that joint (located to round-off).
        self.turning = sorted(
            self._snap_to_joint(float(c.s)) for c in self.contacts if c.kind == "turning"
        )

    # ------------------------------------------------------------------ geometry
    def speed(self, s: float) -> float:
        """The nominal ds/dt at s (0 outside the path; at its ends the follower also stops
        where the motion would leave it)."""
        if not self._path.s_start <= s <= self._path.s_end:
            return 0.0
        raw = self._speed(s)
        try:
            value = float(raw)
        except (TypeError, ValueError):
            message = f"must return a number (at s = {s:g})"
            raise InvalidParameterError("speed", raw, message) from None
        if not 0.0 <= value <= MAX_MAGNITUDE:
            raise InvalidParameterError(
                "speed", value, f"must be finite, >= 0 and <= 1e100 (at s = {s:g})"
            )
        return value

    def _clamp(self, mode: FollowMode, s: float) -> float | None:
        """The turning contact ahead that s must not run past before the elbow has reached
        S4 = 0 there (b <= 0): only then does ``at_boundary`` decide (module docstring). In
        exact arithmetic s and the elbow arrive together; numerically whichever is first would
        decide the branch, so s waits at the corner."""
        for contact in self.turning:
            if contact not in mode.passed and contact >= s - self.pass_tolerance:
                return contact
        return None

    def _snap_to_joint(self, s: float) -> float:
        """s, or the path's joint within 1e-9 of it."""
        if self._corners.size:
            nearest = float(self._corners[np.argmin(np.abs(self._corners - s))])
            if abs(nearest - s) <= 1e-9 * max(1.0, abs(s)):
                return nearest
        return s

    def _clip(self, mode: FollowMode, s: float) -> float:
        """s within the path, and not past the corner a turning contact makes it wait at."""
        clamp = self._clamp(mode, s)
        high = self._path.s_end if clamp is None else min(self._path.s_end, clamp)
        return min(max(s, self._path.s_start), high)

    # ------------------------------------------------------------------ rates
    def rates(self, q: np.ndarray, s: float, mode: FollowMode) -> tuple[np.ndarray, float, float]:
        """(qdot (7,) rad/s, s-dot, applied scale) at joint angles q and path parameter s."""
        found = self._compiled_rates(q, s, mode)
        if found is not None:
            return found[0][:7], float(found[0][7]), found[1]
        path = self._path
        s_eval = min(max(s, path.s_start), path.s_end)
        clamp = self._clamp(mode, s)
        if clamp is not None and s_eval >= clamp and mode.window is None:
            s_eval = math.nextafter(clamp, -math.inf)  # the incoming tangent of the corner
        if mode.segment is None:
            target, tangent = path.pose(s_eval), path.tangent(s_eval)
        else:  # one segment through the whole step, continued past its joint if need be
            s_eval = s
            target = path.segment_pose(mode.segment, s_eval)
            tangent = path.segment_tangent(mode.segment, s_eval)
        pose = self._flange_pose(q)
        error = pose_error(target, pose)
        speed = self.speed(min(max(s, path.s_start), path.s_end))  # the profile, on the path
        if mode.window is None:
            return self._sc_rates(q, s, mode, (speed, tangent, error), clamp)
        return self._window_rates(q, s, s_eval, mode, (speed, tangent, error), (target, pose))

    def _compiled_rates(
        self, q: np.ndarray, s: float, mode: FollowMode
    ) -> tuple[np.ndarray, float] | None:
        """The compiled rates (d[q, s]/dt (8,), the applied scale), or None where the Python
        path computes them."""
        if self._compiled is None:
            return None
        found = self._compiled.rates(q, s, mode)
        if found is None:
            return None
        status, rates, results = found
        if status == follow_layout.SOLVER:
            return self._solved_by_the_solver(q, mode, rates, results)
        self._solved = self._compiled_solution(results, mode)
        scale = float(results[results_layout.SCALE])
        return rates, scale if mode.window is None else mode.direction * scale

    def _solved_by_the_solver(
        self, q: np.ndarray, mode: FollowMode, rates: np.ndarray, results: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """The rates where the arm is on the other side of the boundary from the followed
        branch: the kernel's command, solved by the branch's solver (its reversal report reads
        the solve), then s-dot as :meth:`_sc_rates` sets it."""
        self._show(mode.branch)
        twist = results[results_layout.COMMAND : results_layout.COMMAND + 6].copy()
        solution = self._sc[mode.branch].solve(q, twist)
        self._solved = solution
        s_rate = solution.scale * float(rates[follow_layout.S_SPEED])
        if rates[follow_layout.S_WAITS] and s_rate > 0.0:
            s_rate = 0.0  # at the corner: wait there until the elbow has crossed
        return np.append(solution.qdot, s_rate), solution.scale

    def _compiled_solution(self, results: np.ndarray, mode: FollowMode) -> CompiledSolution:
        """The Solution of a compiled solve in ``mode`` (an SC one is kept for its solver to
        see, :meth:`_show`)."""
        if mode.window is not None:
            return CompiledSolution(results, self._path_factor)
        self._unseen[mode.branch] = results
        return CompiledSolution(results, self._sc[mode.branch])

    def _sc_rates(
        self,
        q: np.ndarray,
        s: float,
        mode: FollowMode,
        command: tuple[float, np.ndarray, np.ndarray],
        clamp: float | None,
    ) -> tuple[np.ndarray, float, float]:
        """The SC rule: the path's tangent at the nominal speed plus the feedback of the pose
        error (``command``: speed, tangent, error), s-dot = b times the speed."""
        self._show(mode.branch)
        speed, tangent, error = command
        path, solver = self._path, self._sc[mode.branch]
        b, _ = solver.scale(float(self.arm.to_model(q)[3]))
        if mode.ends and ((s <= path.s_start and b < 0.0) or (s >= path.s_end and b > 0.0)):
            speed = 0.0  # at an end of the path, moving out of it: stop there
        # sign(b) keeps the correction stabilising when the motion runs reflected (b < 0).
        feedback = self.gain * (1.0 if b >= 0.0 else -1.0) * error
        solution = solver.solve(q, speed * tangent + feedback)
        self._solved = solution
        s_rate = solution.scale * speed
        if mode.ends and clamp is not None and s >= clamp and s_rate > 0.0:
            s_rate = 0.0  # at the corner: wait there until the elbow has crossed
        return solution.qdot, s_rate, solution.scale

    def _window_rates(
        self,
        q: np.ndarray,
        s: float,
        s_eval: float,
        mode: FollowMode,
        command: tuple[float, np.ndarray, np.ndarray],
        poses: tuple[np.ndarray, np.ndarray],
    ) -> tuple[np.ndarray, float, float]:
        """The path-factor rule inside a tangent window, at full speed in the window's
        direction, with the window's ratio (:meth:`TangentWindow.radial_velocity_over_s4`) and
        the feedback's radial part; ``poses``: the path's pose at s_eval and the flange's."""
        speed, tangent, error = command
        (target, pose), path, window = poses, self._path, mode.window
        assert window is not None
        direction = mode.direction
        if mode.ends and (
            (s <= path.s_start and direction < 0) or (s >= path.s_end and direction > 0)
        ):
            speed = 0.0
        s_rate = direction * speed
        wrist_target = self.arm.wrist_center_from_tcp(target)
        wrist_velocity = tangent[:3] - cross(tangent[3:], target[:3, 3] - wrist_target)
        ratio = window.radial_velocity_over_s4(
            mode.sigma, s_eval, wrist_target, wrist_velocity, s_rate
        )
        feedback = self.gain * error
        ratio += self._radial_feedback_over_s4(q, pose, feedback)
        solution = self._path_factor.solve(
            q, s_rate * tangent + feedback, radial_velocity_over_s4=ratio
        )
        self._solved = solution
        return solution.qdot, solution.scale * s_rate, direction * solution.scale

    def _radial_feedback_over_s4(
        self, q: np.ndarray, pose: np.ndarray, feedback: np.ndarray
    ) -> float:
        """The feedback's radial wrist speed over S4, weighted by min(1, (S4 / eps)^2); pose:
        the flange (TCP) pose at q.

        At S4 = 0 no joint rate moves the wrist radially, so the radial part of the correction
        fades to zero there (S4 v_r / eps^2) and is whole at the window's edge (v_r / S4)."""
        arm = self.arm
        wrist, flange = arm.wrist_center_from_tcp(pose), pose[:3, 3]
        radial_direction = (wrist - arm.shoulder) / np.linalg.norm(wrist - arm.shoulder)
        wrist_velocity = feedback[:3] - cross(feedback[3:], flange - wrist)
        radial = float(radial_direction @ wrist_velocity)
        s4 = math.sin(float(arm.to_model(q)[3]))
        if abs(s4) < self.threshold:
            return radial * s4 / self.threshold**2
        return radial / s4

    # ------------------------------------------------------------------ integration
    def _derivative(self, x: np.ndarray, mode: FollowMode) -> np.ndarray:
        """d[q, s]/dt (8,) at the state x = [q, s]."""
        found = self._compiled_rates(x[:7], float(x[7]), mode)
        if found is not None:
            return found[0]
        qdot, s_rate, _ = self.rates(x[:7], float(x[7]), mode)
        return np.append(qdot, s_rate)

    def _rk4(self, x: np.ndarray, h: float, k1: np.ndarray, mode: FollowMode) -> np.ndarray:
        """:func:`srsik.motion.integrator.rk4_step` of x = [q, s] over h, compiled where the
        rates are (:class:`srsik.motion.compiled_following.CompiledRates`)."""
        if self._compiled is not None:
            found = self._compiled.rk4(x, h, k1, mode)
            if found is not None:
                self._solved = self._compiled_solution(found[1], mode)
                return found[0]
        return rk4_step(lambda t, y: self._derivative(y, mode), 0.0, x, h, k1)

    def _bounds(self, mode: FollowMode, s: float, s_rate: float) -> tuple[float, float]:
        """How far s may run in one (sub-)step: the path's ends, the turning contact it waits
        at, and the next joint of a CompositePath in the direction of motion (a jump of the
        tangent, which RK4 must not straddle either)."""
        low, high = self._path.s_start, self._path.s_end
        clamp = self._clamp(mode, s)
        if clamp is not None:
            high = min(high, clamp)
        if not self._corner_set:
            return low, high
        if s_rate > 0.0:
            ahead = self._corners[self._corners > s]
            if ahead.size:
                high = min(high, float(ahead[0]))
        elif s_rate < 0.0:
            behind = self._corners[self._corners < s]
            if behind.size:
                low = max(low, float(behind[-1]))
        return low, high

    def _advance(self, x: np.ndarray, h: float, k1: np.ndarray, mode: FollowMode) -> np.ndarray:
        """One RK4 step of x = [q, s], split where s reaches an end of the path, the corner a
        turning contact makes s wait at, or a joint of a CompositePath (:meth:`_bounds`): the
        speed stops, or the tangent jumps, there, and RK4 must not straddle either.

        Each (sub-)step reads one segment (continued past its joint, so the step's stages are
        smooth); if s leaves the interval :meth:`_bounds` allows, the time at which it reaches
        the bound is found by the root finder on the sub-step's length (:meth:`_time_to`), the
        state is taken there, and the rest of the step continues from the bound."""
        remaining = h
        for _ in range(MAX_SPLITS):
            s = float(x[7])
            pinned = self._pinned(mode, s, k1[7])
            if pinned.segment is not None and s in self._corner_set:
                k1 = self._derivative(x, pinned)  # at a joint: the segment moved onto
            low, high = self._bounds(mode, s, k1[7])
            at_bound = (s <= low and k1[7] <= 0.0) or (s >= high and k1[7] >= 0.0)
            stepping = pinned if at_bound else replace(pinned, ends=False)
            x_next = self._rk4(x, remaining, k1, stepping)
            if at_bound or low <= x_next[7] <= high:
                return _with_s(x_next, self._clip(mode, float(x_next[7])))
            target = high if x_next[7] > high else low
            length = self._time_to(x, k1, stepping, target, remaining)
            x = _with_s(self._rk4(x, length, k1, stepping), target)
            remaining -= length
            if remaining <= 1e-15 * h:
                return _with_s(x, self._clip(mode, target))
            k1 = self._derivative(x, self._pinned(mode, target, k1[7]))
        raise InvalidParameterError(
            "dt", h, f"makes one step cross more than {MAX_SPLITS} joints of the path"
        )

    def _pinned(self, mode: FollowMode, s: float, s_rate: float) -> FollowMode:
        """``mode`` reading the CompositePath segment s is in (at a joint: the one the motion
        moves onto, or the incoming one while s waits there for the elbow); ``mode`` itself
        for paths in one piece."""
        if not self._corner_set:
            return mode
        clamp = self._clamp(mode, s)
        waiting = clamp is not None and s >= clamp
        index = self._path.segment_index(s, backwards=s_rate < 0.0 or waiting)
        return replace(mode, segment=index)

    def _time_to(
        self, x: np.ndarray, k1: np.ndarray, mode: FollowMode, target: float, length: float
    ) -> float:
        """The sub-step length (0, length] at whose end RK4 puts s on ``target``: the root
        finder on s(h) - target, to 1e-13 of s or 1e-12 of the step."""
        return bracket_root(
            lambda h: float(self._rk4(x, h, k1, mode)[7]) - target,
            0.0,
            length,
            float(x[7]) - target,
            float(self._rk4(x, length, k1, mode)[7]) - target,
            width=1e-12 * length,
            tolerance=1e-13 * max(1.0, abs(target)),
        )

    def _step(
        self,
        x: np.ndarray,
        h: float,
        k1: np.ndarray,
        mode: FollowMode,
        t: float,
        events: list[FollowEvent],
    ) -> tuple[np.ndarray, Point | None]:
        """One step of length h from the sample (t, x) with rates k1: split where the elbow
        crosses S4 = 0 (the mode changes there) or where the joint limits' active set changes.
        Returns the state at its end and, after a limit split, the point evaluated there."""
        before = self._limit_state()  # of the sample's rates
        x_next = self._advance(x, h, k1, mode)
        if mode.window is None and _s4(self.arm, x_next[:7]) * _s4(self.arm, x[:7]) < 0.0:
            return self._through_crossing(x, h, k1, mode, t, events), None
        if before is None:
            return x_next, None
        end, _ = located_step(_LimitSplit(self, mode), Point(0.0, x, k1, before), h, h, end=x_next)
        return end.x, end

    def _through_crossing(
        self,
        x: np.ndarray,
        h: float,
        k1: np.ndarray,
        mode: FollowMode,
        t: float,
        events: list[FollowEvent],
    ) -> np.ndarray:
        """A step in which the elbow crosses S4 = 0 (b changes sign), split at the crossing:
        the policy acts there, not at the next sample (where a step's worth of the reflected
        motion would already be done). The crossing is bracketed to 1e-12 of the step by the
        root finder on S4 of the RK4 step's length; the step's rest runs in the mode that
        :class:`srsik.motion.modes.ModeMachine` sets just past it."""
        arm = self.arm

        def s4_after(length: float) -> float:
            return _s4(arm, self._advance(x, length, k1, mode)[:7])

        high = bracket_root(s4_after, 0.0, h, _s4(arm, x[:7]), s4_after(h), width=1e-12 * h)
        x = self._advance(x, high, k1, mode)  # just past the crossing
        s = float(x[7])
        b = self.rates(x[:7], s, mode)[2]
        s, _ = self.machine.update(mode, _s4(arm, x[:7]), s, b, t + high, events)
        x = _with_s(x, s)
        if mode.held or h - high <= 0.0:
            return x
        return self._advance(x, h - high, self._derivative(x, mode), mode)

    def _limit_state(self) -> LimitSignature | None:
        """The limits' active set of the last rates() call, or None without limits."""
        if self._limit_policy is None or self._solved is None:
            return None
        return limit_signature(self._solved, self._limit_policy)

    # ------------------------------------------------------------------ runs
    def _check_start(self, q: np.ndarray, s: float, tolerance: tuple[float, float] | None) -> None:
        if tolerance is None:
            return
        if not (isinstance(tolerance, tuple) and len(tolerance) == 2):
            raise InvalidParameterError(
                "start_tolerance", tolerance, "must be (metres, radians) or None"
            )
        length = check_real(tolerance[0], "start_tolerance", minimum=0.0)
        angle = check_real(tolerance[1], "start_tolerance", minimum=0.0)
        error = pose_error(self._path.pose(s), self.arm.fk(q))
        position, orientation = float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))
        if position > length or orientation > angle:
            raise InvalidParameterError(
                "q0",
                q,
                f"puts the flange {position:.3g} m and {orientation:.3g} rad from the path's pose "
                f"at s = {s:g} (start_tolerance = ({length:g} m, {angle:g} rad)); start on the "
                "path, or pass a larger start_tolerance",
            )

    def run(
        self,
        q0: ArrayLike,
        duration: float,
        dt: float = 1e-3,
        s0: float | None = None,
        *,
        progress: bool = True,
        start_tolerance: tuple[float, float] | None = START_TOLERANCE,
    ) -> FollowRun:
        """Integrate (q, s) with RK4 for ``duration`` s from q0 and s0 (default s_start); a
        progress bar (tqdm, on stderr) for runs longer than about a second.

        ``start_tolerance`` (m, rad): how far the flange at q0 may be from the path's pose at
        s0, in position and in orientation (default :data:`START_TOLERANCE`, 5 cm and
        0.2 rad); the feedback closes a larger gap at the joints' rate limits, which on a
        robot is a lunge, so it is refused rather than warned about (None: no check, for a
        start that is meant to be off the path).

        Raises:
            InvalidParameterError: q0 farther from the path's pose at s0 than
                ``start_tolerance`` (the message gives both distances), a bad
                ``start_tolerance``, duration, dt or s0.
            InvalidInputError: a bad q0."""
        q = as_vector(q0, "q0", (7,)).copy()
        duration = check_real(duration, "duration", minimum=0.0)
        dt = check_real(dt, "dt", minimum=0.0, maximum=max(duration, 1e-300))
        check_step(dt, self.solver.limits, self.arm)
        check_step_count(duration, dt)
        s = self._path.s_start if s0 is None else check_real(s0, "s0", minimum=-math.inf)
        if not self._path.s_start <= s <= self._path.s_end:
            raise InvalidParameterError(
                "s0", s0, f"must lie on the path, [{self._path.s_start:g}, {self._path.s_end:g}]"
            )
        self._check_start(q, s, start_tolerance)
        steps = int(math.ceil(duration / dt - 1e-9))
        bar = tqdm(
            total=steps,
            desc="PathFollower",
            unit="step",
            delay=1.0,
            mininterval=0.5,
            disable=not progress,
            leave=False,
        )
        try:
            record, events = self._integrate(np.append(q, s), duration, dt, steps, bar.update)
        finally:
            bar.close()
        return self._result(record, events)

    def _start_mode(self, q: np.ndarray) -> FollowMode:
        """The mode at the start: forwards on the branch q is on (the solver's elbow_sign at
        S4 = 0); the solvers begin a new motion."""
        s4 = _s4(self.arm, q)
        tie = (self.solver.elbow_sign or 1) * self.arm.joint_signs[3]  # model sign at S4 = 0
        self._unseen.clear()
        if self._compiled is not None:
            self._compiled.refresh(self.gain, self.pass_tolerance, self.threshold)
        for solver in self._sc.values():
            solver.start()
        return FollowMode(branch=tie if s4 == 0.0 else (1 if s4 > 0.0 else -1))

    def _integrate(
        self, x: np.ndarray, duration: float, dt: float, steps: int, tick: Callable[[], Any]
    ) -> tuple[_Record, list[FollowEvent]]:
        """The samples of a run from the state x = [q, s], and its events."""
        mode = self._start_mode(x[:7])
        record, events = _Record(), list[FollowEvent]()
        ahead: Point | None = None  # the end of a located step: the next sample's rates
        for k in range(steps + 1):
            t = min(k * dt, duration)
            if not mode.held:
                x, (qdot, s_rate, b) = self._sample(x, mode, t, events, ahead)
            if mode.held:
                qdot, s_rate, b = np.zeros(7), 0.0, 0.0
            q, s = x[:7], float(x[7])
            record.add(t, q.copy(), qdot, s, s_rate, b, _s4(self.arm, q), mode.window is not None)
            if k == steps:
                break
            tick()
            if not mode.held:  # held: q and s stay
                h = min(dt, duration - t)
                x, ahead = self._step(x, h, np.append(qdot, s_rate), mode, t, events)
        return record, events

    def _sample(
        self,
        x: np.ndarray,
        mode: FollowMode,
        t: float,
        events: list[FollowEvent],
        ahead: Point | None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, float, float]]:
        """The rates at a sample, after the mode's transition there (s may snap onto a
        turning contact that "pass" crosses): (x, (qdot, s-dot, scale))."""
        if ahead is not None and ahead.x is x:
            rates, self._solved = ahead.payload
        else:
            rates = self.rates(x[:7], float(x[7]), mode)
        s, changed = self.machine.update(
            mode, _s4(self.arm, x[:7]), float(x[7]), rates[2], t, events
        )
        if changed and not mode.held:
            x = _with_s(x, s)
            rates = self.rates(x[:7], s, mode)
        return x, rates

    def _result(self, record: _Record, events: list[FollowEvent]) -> FollowRun:
        """The FollowRun of the recorded samples, with the pose errors along the path."""
        rows, path = record.rows, self._path
        qs, ss = np.array(rows["q"]), np.array(rows["s"])
        if self._compiled is not None:
            errors = self._compiled.pose_errors(qs, ss)
        else:
            poses = self.arm.fk_batch(qs)
            errors = np.array(
                [
                    pose_error(path.pose(min(max(x, path.s_start), path.s_end)), pose)
                    for pose, x in zip(poses, ss, strict=True)
                ]
            )
        held = [e.time for e in events if e.kind == "hold"]
        return FollowRun(
            time=np.array(rows["time"]),
            q=qs,
            qdot=np.array(rows["qdot"]),
            s=ss,
            s_rate=np.array(rows["s_rate"]),
            scale=np.array(rows["scale"]),
            elbow_index=np.array(rows["s4"]),
            path_factor=np.array(rows["path_factor"], dtype=bool),
            position_error=np.linalg.norm(errors[:, :3], axis=1),
            orientation_error=np.linalg.norm(errors[:, 3:], axis=1),
            held_at=held[0] if held else None,
            events=tuple(events),
        )


class _LimitSplit:
    """The follower in one mode as the integrator's event system: a step split where the
    joint limits' active set changes (:func:`srsik.motion.integrator.located_step`)."""

    def __init__(self, follower: PathFollower, mode: FollowMode) -> None:
        self.follower, self.mode = follower, mode

    def advance(self, point: Point, length: float) -> np.ndarray:
        return self.follower._advance(point.x, length, point.rates, self.mode)

    def evaluate(self, time: float, x: np.ndarray) -> Point:
        follower = self.follower
        rates = follower.rates(x[:7], float(x[7]), self.mode)
        signature = follower._limit_state()
        return Point(time, x, np.append(rates[0], rates[1]), signature, (rates, follower._solved))

    probe = evaluate
