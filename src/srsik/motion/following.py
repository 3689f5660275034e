"""Closed-loop following of a geometric flange path through the elbow boundary (issue 6).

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
  the path's own factor (:class:`srsik.paths.boundary.TangentFactor`): b = 1, full speed, S4 changes
  sign, and after the window the SC solver continues on the other elbow branch;
* **transversal** (degenerate: the path leaves the workspace) and **turning** (degenerate: it
  reaches the boundary at a corner and continues inside): ``at_boundary`` chooses
  ``"reflect"`` (the paper: b turns negative and s runs back along the path), ``"hold"`` (stop
  where b reaches 0 with zero joint rates, and report it) or ``"pass"`` (at a turning contact
  the arm crosses onto the other elbow branch and continues forward along the path; at a
  transversal one, where no path continues, it holds).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from srsik import _kernels as compiled
from srsik._validation import MAX_MAGNITUDE, as_vector, check_integer, check_real, check_step_count
from srsik.exceptions import InvalidParameterError
from srsik.method.limits import check_step
from srsik.method.roots import bracket_root
from srsik.method.scaling import region_threshold
from srsik.model.arm import SRSArm
from srsik.model.rotations import cross, log_so3
from srsik.motion.events import (
    LIMIT_EVENT_WIDTH,
    MAX_LIMIT_SPLITS,
    LimitSignature,
    limit_policy,
    limit_signature,
)
from srsik.paths.boundary import (
    BoundaryContact,
    TangentFactor,
    boundary_function,
    find_boundary_contacts,
)
from srsik.paths.flange import (
    ArcPath,
    CallablePath,
    CompositePath,
    FlangePath,
    SplinePath,
    StraightPath,
    WristPath,
    check_flange_path,
    check_pose,
)
from srsik.solvers.base import Solution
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

POLICIES = ("reflect", "hold", "pass")

#: Events (path ends, a waiting corner, joints of a CompositePath) one step may split at.
MAX_SPLITS = 64


def _s4(arm: SRSArm, q: np.ndarray) -> float:
    """S4 = sin of the model's q4 at robot joints q."""
    return math.sin(float(arm.to_model(q)[3]))


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """[p_target - p; log(R_target R^T)] (6,), world frame, m and rad."""
    return np.concatenate([target[:3, 3] - pose[:3, 3], log_so3(target[:3, :3] @ pose[:3, :3].T)])


#: How far (m, rad) the flange may start from the path (PathFollower.run's start_tolerance).
START_TOLERANCE = (0.05, 0.2)


@dataclass(frozen=True)
class TangentWindow:
    """Where the follower uses the path's own factor: s_low < s < s_high around a tangent
    contact (the path's |S4| is below the SC threshold there, and no other contact)."""

    contact: BoundaryContact
    s_low: float
    s_high: float
    factor: TangentFactor  # built with s4_sign = +1; the ratio is linear in the sign


@dataclass(frozen=True)
class FollowEvent:
    """Something the follower did at the boundary, at ``time`` (s) and path parameter ``s``.

    ``kind``: ``"tangent"`` (entered a tangent window: path factor, full speed),
    ``"tangent_done"`` (left it, now on elbow branch ``branch``), ``"reflect"`` (b turned
    negative: s runs back), ``"hold"`` (stopped at the boundary), ``"pass"`` (crossed a turning
    contact onto elbow branch ``branch``). ``contact``: the contact's s, if one is involved.
    """

    time: float
    s: float
    kind: str
    branch: int
    contact: float | None = None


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


@dataclass
class _Mode:
    """The follower's discrete state, fixed during an integration step."""

    branch: int  # model sign of S4 on the branch the path runs forward on (keys self._sc)
    window: TangentWindow | None = None
    sigma: int = 1  # sign of S4 after the window's contact (TangentFactor's s4_sign)
    direction: int = 1  # +1 forward, -1 backward along s inside a window
    held: bool = False
    passed: set[float] = field(default_factory=set)  # turning contacts already resolved
    ends: bool = True  # stop at the path's ends (off inside the sub-step that reaches one)
    moving: int = 1  # sign of s-dot in the SC mode at the last sample (-1: reflected)
    segment: int | None = None  # a CompositePath's segment the step reads (continued past it)


#: rates() at a state (q, s), with its solution: (q, s, (qdot, s-dot, scale), solution).
_Ahead = tuple[np.ndarray, float, tuple[np.ndarray, float, float], Solution | None]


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
        at_boundary: ``"reflect"``, ``"hold"`` or ``"pass"`` (module docstring).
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
        at_boundary: str = "reflect",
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
        if not isinstance(at_boundary, str) or at_boundary not in POLICIES:
            raise InvalidParameterError("at_boundary", at_boundary, f"must be one of {POLICIES}")
        check_flange_path(path, "path")
        if not isinstance(path_factor, bool):
            raise InvalidParameterError("path_factor", path_factor, "must be True or False")
        self.solver, self.path, self.at_boundary = solver, path, at_boundary
        self.arm = solver.arm
        self.gain = check_real(gain, "gain", minimum=0.0, allow_minimum=True)
        self.pass_tolerance = check_real(pass_tolerance, "pass_tolerance", minimum=0.0)
        if callable(speed):
            self._speed = speed
        else:
            nominal = check_real(speed, "speed", minimum=0.0, allow_minimum=True)
            self._speed = lambda s: nominal
        options = {
            "n": solver.n,
            "regularization": solver.regularization,
            "limits": solver.limits,
            "backend": solver.backend,
        }
        self._sc = {
            # Keyed by the model sign of S4 on the branch each follows forwards.
            sign: SingularityConsistentSolver(
                self.arm,
                elbow_sign=sign * self.arm.joint_signs[3],
                **options,  # type: ignore[arg-type]
            )
            for sign in (1, -1)
        }
        self._path_factor = SingularityConsistentSolver(
            self.arm,
            rule="path_factor",
            **options,  # type: ignore[arg-type]
        )
        self.threshold = region_threshold(solver.n)
        # The limits' active set is located inside a step where it changes (as in simulate).
        self._limit_policy = limit_policy(solver)
        self._solved: Solution | None = None  # the solution of the last rates() call
        # rates() at the end of a step, already evaluated by the limit split: (q, s, rates,
        # solution), for the next sample in the same mode.
        self._ahead: _Ahead | None = None
        self._flange_pose = compiled.flange_pose_function(self.arm, solver.backend)
        for end in (path.s_start, path.s_end):
            check_pose(path.pose(end), f"path.pose({end:g})")
        self.wrist_path = WristPath(self.arm, path)
        samples = check_integer(contact_samples, "contact_samples", 3, 10**7)
        self.contacts = find_boundary_contacts(
            self.arm, self.wrist_path, path.s_start, path.s_end, samples=samples
        )
        self.windows = self._tangent_windows(samples) if path_factor else ()
        corners = getattr(path, "corners", None)
        self._corners = np.sort(np.asarray([] if corners is None else corners, dtype=float))
        self._corner_set = {float(c) for c in self._corners}
        # A turning contact at a joint of the path is that joint (located to round-off).
        self.turning = sorted(
            self._snap_to_joint(float(c.s)) for c in self.contacts if c.kind == "turning"
        )

    # ------------------------------------------------------------------ geometry
    def _tangent_windows(self, samples: int) -> tuple[TangentWindow, ...]:
        """The window of each tangent contact: the grid interval around it where the path's
        |S4| = sqrt(g_out g_in) / 2 is below the threshold, one grid step wider on each side,
        and cut halfway to the neighbouring contacts."""
        grid = np.linspace(self.path.s_start, self.path.s_end, samples)
        points = self.wrist_path(grid)
        g_out = np.maximum(boundary_function(self.arm, points, "outer"), 0.0)
        g_in = np.maximum(boundary_function(self.arm, points, "inner"), 0.0)
        inside = np.sqrt(g_out * g_in) / 2.0 < self.threshold
        windows = []
        for k, contact in enumerate(self.contacts):
            if contact.kind != "tangent":
                continue
            center = int(np.clip(np.searchsorted(grid, contact.s), 0, samples - 1))
            low, high = center, center
            while low > 0 and inside[low - 1]:
                low -= 1
            while high < samples - 1 and inside[high + 1]:
                high += 1
            # A window that reaches an end of the path extends past it (open intervals).
            s_low = grid[low - 1] if low > 0 else -math.inf
            s_high = grid[high + 1] if high < samples - 1 else math.inf
            if k > 0:
                s_low = max(s_low, 0.5 * (self.contacts[k - 1].s + contact.s))
            if k + 1 < len(self.contacts):
                s_high = min(s_high, 0.5 * (self.contacts[k + 1].s + contact.s))
            factor = TangentFactor(
                self.arm,
                self.wrist_path,
                contact,
                1,
                derivative=self.wrist_path.derivative,
                s_range=(self.path.s_start, self.path.s_end),
            )
            windows.append(TangentWindow(contact, float(s_low), float(s_high), factor))
        return tuple(windows)

    def speed(self, s: float) -> float:
        """The nominal ds/dt at s (0 outside the path; at its ends the follower also stops
        where the motion would leave it)."""
        if not self.path.s_start <= s <= self.path.s_end:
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

    def _clamp(self, mode: _Mode, s: float) -> float | None:
        """The turning contact ahead that s must not run past before the elbow has reached
        S4 = 0 there (b <= 0): only then does ``at_boundary`` decide (module docstring). In
        exact arithmetic s and the elbow arrive together; numerically whichever is first would
        decide the branch, so s waits at the corner."""
        for contact in self.turning:
            if contact not in mode.passed and contact >= s - self.pass_tolerance:
                return contact
        return None

    # ------------------------------------------------------------------ rates
    def rates(self, q: np.ndarray, s: float, mode: _Mode) -> tuple[np.ndarray, float, float]:
        """(qdot (7,) rad/s, s-dot, applied scale) at joint angles q and path parameter s."""
        arm, path = self.arm, self.path
        s_eval = min(max(s, path.s_start), path.s_end)
        clamp = self._clamp(mode, s)
        if clamp is not None and s_eval >= clamp and mode.window is None:
            s_eval = math.nextafter(clamp, -math.inf)  # the incoming tangent of the corner
        if mode.segment is None:
            target, tangent = path.pose(s_eval), path.tangent(s_eval)
        else:  # one segment through the whole step, continued past its joint if need be
            s_eval = s
            target = path.segment_pose(mode.segment, s_eval)  # type: ignore[attr-defined]
            tangent = path.segment_tangent(mode.segment, s_eval)  # type: ignore[attr-defined]
        pose = self._flange_pose(q)
        error = pose_error(target, pose)
        speed = self.speed(min(max(s, path.s_start), path.s_end))  # the profile, on the path
        if mode.window is None:
            solver = self._sc[mode.branch]
            b, _ = solver.scale(float(arm.to_model(q)[3]))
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
        direction = mode.direction
        if mode.ends and (
            (s <= path.s_start and direction < 0) or (s >= path.s_end and direction > 0)
        ):
            speed = 0.0
        s_rate = direction * speed
        wrist_target = arm.wrist_center_from_tcp(target)
        wrist_velocity = tangent[:3] - cross(tangent[3:], target[:3, 3] - wrist_target)
        ratio = mode.sigma * mode.window.factor.radial_velocity_over_s4_at(
            s_eval, wrist_target, wrist_velocity, s_rate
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
    def _rk4(
        self, q: np.ndarray, s: float, h: float, k1: tuple[np.ndarray, float], mode: _Mode
    ) -> tuple[np.ndarray, float]:
        k2 = self.rates(q + 0.5 * h * k1[0], s + 0.5 * h * k1[1], mode)[:2]
        k3 = self.rates(q + 0.5 * h * k2[0], s + 0.5 * h * k2[1], mode)[:2]
        k4 = self.rates(q + h * k3[0], s + h * k3[1], mode)[:2]
        q = q + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        s = s + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        return q, s

    def _bounds(self, mode: _Mode, s: float, s_rate: float) -> tuple[float, float]:
        """How far s may run in one (sub-)step: the path's ends, the turning contact it waits
        at, and the next joint of a CompositePath in the direction of motion (a jump of the
        tangent, which RK4 must not straddle either)."""
        low, high = self.path.s_start, self.path.s_end
        clamp = self._clamp(mode, s)
        if clamp is not None:
            high = min(high, clamp)
        if s_rate > 0.0:
            ahead = self._corners[self._corners > s]
            if ahead.size:
                high = min(high, float(ahead[0]))
        elif s_rate < 0.0:
            behind = self._corners[self._corners < s]
            if behind.size:
                low = max(low, float(behind[-1]))
        return low, high

    def _advance(
        self, q: np.ndarray, s: float, h: float, k1: tuple[np.ndarray, float], mode: _Mode
    ) -> tuple[np.ndarray, float]:
        """One RK4 step of (q, s), split where s reaches an end of the path, the corner a
        turning contact makes s wait at, or a joint of a CompositePath (:meth:`_bounds`): the
        speed stops, or the tangent jumps, there, and RK4 must not straddle either.

        Each (sub-)step reads one segment (continued past its joint, so the step's stages are
        smooth); if s leaves the interval :meth:`_bounds` allows, the time at which it reaches
        the bound is found by regula falsi on the sub-step's length (exact where b changes
        within the step, where a linear prediction is not), the state is taken there, and the
        rest of the step continues from the bound."""
        remaining = h
        for _ in range(MAX_SPLITS):
            pinned = self._pinned(mode, s, k1[1])
            if pinned.segment is not None and s in self._corner_set:
                k1 = self.rates(q, s, pinned)[:2]  # at a joint: the segment moved onto
            low, high = self._bounds(mode, s, k1[1])
            at_bound = (s <= low and k1[1] <= 0.0) or (s >= high and k1[1] >= 0.0)
            stepping = pinned if at_bound else replace(pinned, ends=False)
            q_next, s_next = self._rk4(q, s, remaining, k1, stepping)
            if at_bound or low <= s_next <= high:
                return q_next, self._clip(mode, s_next)
            target = high if s_next > high else low
            length = self._time_to(q, s, k1, stepping, target, remaining)
            q, _ = self._rk4(q, s, length, k1, stepping)
            s, remaining = target, remaining - length
            if remaining <= 1e-15 * h:
                return q, self._clip(mode, s)
            k1 = self.rates(q, s, self._pinned(mode, s, k1[1]))[:2]
        raise InvalidParameterError(
            "dt", h, f"makes one step cross more than {MAX_SPLITS} joints of the path"
        )

    def _pinned(self, mode: _Mode, s: float, s_rate: float) -> _Mode:
        """``mode`` reading the CompositePath segment s is in (at a joint: the one the motion
        moves onto, or the incoming one while s waits there for the elbow); ``mode`` itself
        for other paths."""
        if not self._corner_set:
            return mode
        clamp = self._clamp(mode, s)
        waiting = clamp is not None and s >= clamp
        index = self.path.segment_index(  # type: ignore[attr-defined]
            s, backwards=s_rate < 0.0 or waiting
        )
        return replace(mode, segment=index)

    def _snap_to_joint(self, s: float) -> float:
        """s, or the path's joint within 1e-9 of it."""
        if self._corners.size:
            nearest = float(self._corners[np.argmin(np.abs(self._corners - s))])
            if abs(nearest - s) <= 1e-9 * max(1.0, abs(s)):
                return nearest
        return s

    def _time_to(
        self,
        q: np.ndarray,
        s: float,
        k1: tuple[np.ndarray, float],
        mode: _Mode,
        target: float,
        length: float,
    ) -> float:
        """The sub-step length (0, length] at whose end RK4 puts s on ``target``: regula falsi
        (Illinois) on s(h) - target, to 1e-13 of s or 1e-12 of the step."""
        return bracket_root(
            lambda h: self._rk4(q, s, h, k1, mode)[1] - target,
            0.0,
            length,
            s - target,
            self._rk4(q, s, length, k1, mode)[1] - target,
            width=1e-12 * length,
            tolerance=1e-13 * max(1.0, abs(target)),
        )

    def _clip(self, mode: _Mode, s: float) -> float:
        """s within the path, and not past the corner a turning contact makes it wait at."""
        clamp = self._clamp(mode, s)
        high = self.path.s_end if clamp is None else min(self.path.s_end, clamp)
        return min(max(s, self.path.s_start), high)

    def _update_mode(
        self, mode: _Mode, q: np.ndarray, s: float, b: float, t: float, events: list[FollowEvent]
    ) -> tuple[float, bool]:
        """Mode changes at a sample (between steps): tangent windows, reflect/hold/pass.

        Returns (s, changed): s may snap onto a turning contact that "pass" crosses."""
        s4 = _s4(self.arm, q)
        if mode.window is not None:
            window = mode.window
            if window.s_low < s < window.s_high:
                return s, False
            mode.window = None  # leave: the SC solver takes over on the branch we now run on
            mode.branch = mode.direction * (1 if s4 >= 0.0 else -1)
            self._sc[mode.branch]._after_passage()  # the window passed the boundary
            mode.moving = mode.direction
            events.append(FollowEvent(t, s, "tangent_done", mode.branch, window.contact.s))
            for other in self.windows:  # two windows that meet: straight into the next one
                if other is not window and other.s_low <= s <= other.s_high:
                    self._enter(mode, other, s, s4, mode.direction, t, events)
            return s, True
        for window in self.windows:
            if window.s_low < s < window.s_high:
                self._enter(mode, window, s, s4, -1 if b < 0.0 else 1, t, events)
                return s, True
        if b > 0.0:
            if mode.moving < 0:  # a reflected motion turns forwards again
                events.append(FollowEvent(t, s, "reflect", mode.branch, self._nearest_contact(s)))
            mode.moving = 1
            return s, False
        if mode.moving < 0:
            return s, False  # still running back after a reflection
        near = [c for c in self.turning if c not in mode.passed]
        near = [c for c in near if abs(c - s) <= self.pass_tolerance]
        if near:
            mode.passed.add(near[0])  # the corner is resolved: no more waiting there
        if near and self.at_boundary == "pass":
            mode.branch = -mode.branch
            self._sc[mode.branch]._after_passage()
            # Just past the corner, so that the path's outgoing tangent is used (1e-9 of s:
            # the contact is located to round-off, the step is far below any tracking error).
            s_after = near[0] + 1e-9 * max(1.0, abs(near[0]))
            events.append(FollowEvent(t, s_after, "pass", mode.branch, near[0]))
            return s_after, True
        if self.at_boundary in ("hold", "pass"):
            mode.held = True
            contact = self._nearest_contact(s)
            events.append(FollowEvent(t, s, "hold", mode.branch, contact))
            return s, True
        if b < 0.0:
            mode.moving = -1
            events.append(FollowEvent(t, s, "reflect", mode.branch, self._nearest_contact(s)))
        return s, False

    def _enter(
        self,
        mode: _Mode,
        window: TangentWindow,
        s: float,
        s4: float,
        direction: int,
        t: float,
        events: list[FollowEvent],
    ) -> None:
        """Switch to the path factor of ``window``, moving in ``direction`` along s."""
        mode.window, mode.direction = window, direction
        side = s - window.contact.s
        if side != 0.0 and s4 != 0.0:
            mode.sigma = (1 if side > 0.0 else -1) * (1 if s4 > 0.0 else -1)
        else:  # at the contact itself: the branch after it is the other one
            mode.sigma = -mode.branch
        events.append(FollowEvent(t, s, "tangent", mode.branch, window.contact.s))

    def _through_crossing(
        self,
        q: np.ndarray,
        s: float,
        h: float,
        k1: tuple[np.ndarray, float],
        mode: _Mode,
        t: float,
        events: list[FollowEvent],
    ) -> tuple[np.ndarray, float]:
        """A step in which the elbow crosses S4 = 0 (b changes sign), split at the crossing:
        the policy acts there, not at the next sample (where a step's worth of the reflected
        motion would already be done). The crossing is bracketed to 1e-12 of the step by
        regula falsi (Illinois) on S4 of the RK4 step's length, the step's rest runs in the
        mode that :meth:`_update_mode` sets just past it."""
        arm = self.arm

        def s4_after(length: float) -> float:
            return _s4(arm, self._advance(q, s, length, k1, mode)[0])

        high = bracket_root(s4_after, 0.0, h, _s4(arm, q), s4_after(h), width=1e-12 * h)
        q, s = self._advance(q, s, high, k1, mode)  # just past the crossing
        b = self.rates(q, s, mode)[2]
        s, _ = self._update_mode(mode, q, s, b, t + high, events)
        if mode.held or h - high <= 0.0:
            return q, s
        return self._advance(q, s, h - high, self.rates(q, s, mode)[:2], mode)

    def _limit_state(self) -> LimitSignature | None:
        """The limits' active set of the last rates() call, or None without limits."""
        if self._limit_policy is None or self._solved is None:
            return None
        return limit_signature(self._solved, self._limit_policy)

    def _limit_split(
        self,
        q: np.ndarray,
        s: float,
        h: float,
        k1: tuple[np.ndarray, float],
        mode: _Mode,
        before: LimitSignature,
        q_next: np.ndarray,
        s_next: float,
    ) -> tuple[np.ndarray, float]:
        """The step (q, s) -> (q_next, s_next) of length h, split where the joint limits'
        active set changes inside it (as ``simulate`` does: bisection on the sub-step length
        to 1e-10 of the step, RK4 restarted just past the change with fresh rates)."""
        remaining = h
        for _ in range(MAX_LIMIT_SPLITS):
            rates = self.rates(q_next, s_next, mode)
            if self._limit_state() == before:
                self._ahead = (q_next, s_next, rates, self._solved)  # the next sample's
                return q_next, s_next
            found = self._locate_limit(q, s, k1, mode, before, remaining, LIMIT_EVENT_WIDTH * h)
            if found is None:  # at the step's very end: the next step starts there
                return q_next, s_next
            length, q, s, k1, before = found
            remaining -= length
            if remaining <= LIMIT_EVENT_WIDTH * h:
                return q, s
            q_next, s_next = self._advance(q, s, remaining, k1, mode)
        return q_next, s_next

    def _locate_limit(
        self,
        q: np.ndarray,
        s: float,
        k1: tuple[np.ndarray, float],
        mode: _Mode,
        before: LimitSignature,
        length: float,
        width: float,
    ) -> tuple[float, np.ndarray, float, tuple[np.ndarray, float], LimitSignature] | None:
        """The sub-step length (0, length) just past which (within ``width``) the limits'
        active set first differs from ``before``, with (q, s), the rates and the active set
        there; None if that is within ``width`` of ``length`` itself."""
        tried: dict[float, tuple[np.ndarray, float, tuple[np.ndarray, float], LimitSignature]]
        tried = {}

        def changed(sub: float) -> float:
            x, y = self._advance(q, s, sub, k1, mode)
            rates = self.rates(x, y, mode)[:2]
            signature = self._limit_state()
            assert signature is not None
            tried[sub] = (x, y, rates, signature)
            return 1.0 if signature == before else -1.0

        sub = bracket_root(changed, 0.0, length, 1.0, -1.0, width=width)
        if sub not in tried:
            return None
        return (sub, *tried[sub])

    def _nearest_contact(self, s: float) -> float | None:
        degenerate = [c.s for c in self.contacts if c.kind != "tangent"]
        return min(degenerate, key=lambda c: abs(c - s)) if degenerate else None

    def _check_start(self, q: np.ndarray, s: float, tolerance: tuple[float, float] | None) -> None:
        if tolerance is None:
            return
        if not (isinstance(tolerance, tuple) and len(tolerance) == 2):
            raise InvalidParameterError(
                "start_tolerance", tolerance, "must be (metres, radians) or None"
            )
        length = check_real(tolerance[0], "start_tolerance", minimum=0.0)
        angle = check_real(tolerance[1], "start_tolerance", minimum=0.0)
        error = pose_error(self.path.pose(s), self.arm.fk(q))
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
        s0; the feedback closes a larger gap at the joints' rate limits, which on a robot is
        a lunge, so it is refused (None: no check)."""
        q = as_vector(q0, "q0", (7,)).copy()
        duration = check_real(duration, "duration", minimum=0.0)
        dt = check_real(dt, "dt", minimum=0.0, maximum=max(duration, 1e-300))
        check_step(dt, self.solver.limits, self.arm)
        check_step_count(duration, dt)
        s = self.path.s_start if s0 is None else check_real(s0, "s0", minimum=-math.inf)
        if not self.path.s_start <= s <= self.path.s_end:
            raise InvalidParameterError(
                "s0", s0, f"must lie on the path, [{self.path.s_start:g}, {self.path.s_end:g}]"
            )
        self._check_start(q, s, start_tolerance)
        s4 = math.sin(float(self.arm.to_model(q)[3]))
        tie = (self.solver.elbow_sign or 1) * self.arm.joint_signs[3]  # model sign at S4 = 0
        mode = _Mode(branch=tie if s4 == 0.0 else (1 if s4 > 0.0 else -1))
        for solver in self._sc.values():
            solver.start()
        steps = int(math.ceil(duration / dt - 1e-9))
        names = ("time", "q", "qdot", "s", "s_rate", "scale", "s4", "path_factor")
        record: dict[str, list] = {name: [] for name in names}
        events: list[FollowEvent] = []
        held_at = None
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
            for k in range(steps + 1):
                t = min(k * dt, duration)
                if not mode.held:
                    ahead, self._ahead = self._ahead, None
                    if ahead is not None and ahead[0] is q and ahead[1] == s:
                        (qdot, s_rate, b), self._solved = ahead[2], ahead[3]
                    else:
                        qdot, s_rate, b = self.rates(q, s, mode)
                    s_new, changed = self._update_mode(mode, q, s, b, t, events)
                    if changed and not mode.held:
                        s = s_new
                        qdot, s_rate, b = self.rates(q, s, mode)
                if mode.held:
                    held_at = events[-1].time if held_at is None else held_at
                    qdot, s_rate, b = np.zeros(7), 0.0, 0.0
                row = (t, q.copy(), qdot, s, s_rate, b, math.sin(float(self.arm.to_model(q)[3])))
                for name, value in zip(names, (*row, mode.window is not None), strict=True):
                    record[name].append(value)
                if k == steps:
                    break
                bar.update()
                if mode.held:
                    continue  # held: q and s stay
                h = min(dt, duration - t)
                first_stage = (qdot, s_rate)
                before = self._limit_state()
                q_next, s_next = self._advance(q, s, h, first_stage, mode)
                if mode.window is None and _s4(self.arm, q_next) * _s4(self.arm, q) < 0.0:
                    q_next, s_next = self._through_crossing(q, s, h, first_stage, mode, t, events)
                elif before is not None:
                    q_next, s_next = self._limit_split(
                        q, s, h, first_stage, mode, before, q_next, s_next
                    )
                q, s = q_next, s_next
        finally:
            bar.close()
        qs, ss = np.array(record["q"]), np.array(record["s"])
        poses = self.arm.fk_batch(qs)
        errors = np.array(
            [
                pose_error(self.path.pose(min(max(x, self.path.s_start), self.path.s_end)), pose)
                for pose, x in zip(poses, ss, strict=True)
            ]
        )
        return FollowRun(
            time=np.array(record["time"]),
            q=qs,
            qdot=np.array(record["qdot"]),
            s=ss,
            s_rate=np.array(record["s_rate"]),
            scale=np.array(record["scale"]),
            elbow_index=np.array(record["s4"]),
            path_factor=np.array(record["path_factor"], dtype=bool),
            position_error=np.linalg.norm(errors[:, :3], axis=1),
            orientation_error=np.linalg.norm(errors[:, 3:], axis=1),
            held_at=held_at,
            events=tuple(events),
        )
