"""Closed-loop following of a geometric flange path (issue 6, first part).

A :class:`FlangePath` is a pose as a function of a path parameter s (metres of flange travel
for the paths here) with its derivative. :class:`PathFollower` turns it into joint rates with a
singularity-consistent solver: the command is the path's tangent at the nominal speed plus a
proportional correction of the pose error, and the path parameter advances by the scale b the
solver applies,

    twist = v(s) T(s) + K sign(b) e,      s-dot = b v(s),

so the SC slow-down and reflection act on s, never on the direction (the solver moves the
flange with b * twist exactly), and the error obeys e-dot = -|b| K e: integration drift does not
accumulate. ``at_boundary`` chooses what happens where b would turn negative (the path leaves
the workspace): ``"reflect"`` (the paper's behaviour: s runs back along the path) or ``"hold"``
(stop there with zero joint rates and say so).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidParameterError
from srsik.rotations import cross, exp_so3, log_so3
from srsik.solvers.singularity_consistent import SingularityConsistentSolver

POLICIES = ("reflect", "hold")


class FlangePath(Protocol):
    """A flange pose along a path parameter s in [s_start, s_end]."""

    s_start: float
    s_end: float

    def pose(self, s: float) -> np.ndarray:
        """Flange pose (4, 4), world frame, m."""
        ...

    def tangent(self, s: float) -> np.ndarray:
        """d(pose)/ds as a twist (6,): [dp/ds; omega per unit s], world frame."""
        ...


class StraightPath:
    """A straight flange segment from ``start_pose`` to ``end_pose`` (4, 4), s in metres along
    it; the orientation turns at a constant rate about one axis (R(s) = exp(w s / L) R0)."""

    def __init__(self, start_pose: ArrayLike, end_pose: ArrayLike) -> None:
        self.start = np.array(start_pose, dtype=float)
        end = np.array(end_pose, dtype=float)
        self.direction = end[:3, 3] - self.start[:3, 3]
        length = float(np.linalg.norm(self.direction))
        if length == 0.0:
            raise InvalidParameterError("end_pose", end_pose, "must not be at the start")
        self.s_start, self.s_end = 0.0, length
        self.direction /= length
        self.rotation_rate = log_so3(end[:3, :3] @ self.start[:3, :3].T) / length

    def pose(self, s: float) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, :3] = exp_so3(self.rotation_rate * s) @ self.start[:3, :3]
        pose[:3, 3] = self.start[:3, 3] + s * self.direction
        return pose

    def tangent(self, s: float) -> np.ndarray:
        return np.concatenate([self.direction, self.rotation_rate])


class ArcPath:
    """A circular flange arc: the start position turned about ``axis`` through ``center`` by
    up to ``angle`` rad, s in metres along the arc; the orientation is held, or turns with the
    arc (``rotate=True``)."""

    def __init__(
        self,
        start_pose: ArrayLike,
        center: ArrayLike,
        axis: ArrayLike,
        angle: float,
        *,
        rotate: bool = False,
    ) -> None:
        self.start = np.array(start_pose, dtype=float)
        self.center = as_vector(center, "center", (3,))
        axis = as_vector(axis, "axis", (3,))
        self.axis = axis / np.linalg.norm(axis)
        lever = self.start[:3, 3] - self.center
        lever -= (lever @ self.axis) * self.axis
        self.radius = float(np.linalg.norm(lever))
        if self.radius == 0.0:
            raise InvalidParameterError("center", center, "the start lies on the axis")
        angle = check_real(angle, "angle", minimum=0.0)
        self.s_start, self.s_end = 0.0, self.radius * angle
        self.rotate = bool(rotate)

    def pose(self, s: float) -> np.ndarray:
        turn = exp_so3(self.axis * (s / self.radius))
        pose = np.eye(4)
        pose[:3, 3] = self.center + turn @ (self.start[:3, 3] - self.center)
        pose[:3, :3] = turn @ self.start[:3, :3] if self.rotate else self.start[:3, :3]
        return pose

    def tangent(self, s: float) -> np.ndarray:
        rate = self.axis / self.radius  # angular rate of the arc per metre
        lever = exp_so3(self.axis * (s / self.radius)) @ (self.start[:3, 3] - self.center)
        velocity = cross(rate, lever)
        return np.concatenate([velocity, rate if self.rotate else np.zeros(3)])


class CallablePath:
    """A user's path: ``pose(s) -> (4, 4)`` on [s_start, s_end]; its tangent by central
    differences (step ``step`` in s) unless ``tangent(s) -> (6,)`` is given."""

    def __init__(
        self,
        pose: Callable[[float], np.ndarray],
        s_start: float,
        s_end: float,
        tangent: Callable[[float], np.ndarray] | None = None,
        step: float = 1e-6,
    ) -> None:
        self._pose, self._tangent, self.step = pose, tangent, check_real(step, "step", minimum=0)
        self.s_start = check_real(s_start, "s_start", minimum=-math.inf)
        self.s_end = check_real(s_end, "s_end", minimum=self.s_start)

    def pose(self, s: float) -> np.ndarray:
        return np.asarray(self._pose(s), dtype=float)

    def tangent(self, s: float) -> np.ndarray:
        if self._tangent is not None:
            return np.asarray(self._tangent(s), dtype=float)
        ahead, behind = self.pose(s + self.step), self.pose(s - self.step)
        velocity = (ahead[:3, 3] - behind[:3, 3]) / (2.0 * self.step)
        rate = log_so3(ahead[:3, :3] @ behind[:3, :3].T) / (2.0 * self.step)
        return np.concatenate([velocity, rate])


def pose_error(target: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """[p_target - p; log(R_target R^T)] (6,), world frame, m and rad."""
    return np.concatenate([target[:3, 3] - pose[:3, 3], log_so3(target[:3, :3] @ pose[:3, :3].T)])


@dataclass(frozen=True)
class FollowRun:
    """A :meth:`PathFollower.run`: samples (N,) at ``time`` (s).

    Attributes:
        q: (N, 7) robot joint angles, rad; s: (N,) path parameter; scale: (N,) the solver's b.
        position_error, orientation_error: (N,) distance (m) and angle (rad) from pose(s).
        held_at: time (s) the run stopped at the boundary ("hold"), or None.
    """

    time: np.ndarray
    q: np.ndarray
    s: np.ndarray
    scale: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    held_at: float | None


class PathFollower:
    """Closed-loop following of a flange path with a singularity-consistent solver.

    Args:
        solver: The 7-joint solver (its rule and elbow branch decide b).
        path: The flange path.
        speed: Nominal path speed ds/dt (m/s for the paths here), a number or a function of s;
            zero past s_end (the follower stops there) and before s_start.
        gain: K of the pose-error feedback, 1/s.
        at_boundary: ``"reflect"`` or ``"hold"`` (module docstring).
    """

    def __init__(
        self,
        solver: SingularityConsistentSolver,
        path: FlangePath,
        speed: float | Callable[[float], float],
        *,
        gain: float = 10.0,
        at_boundary: str = "reflect",
    ) -> None:
        if not isinstance(solver, SingularityConsistentSolver):
            raise InvalidParameterError("solver", solver, "must be a SingularityConsistentSolver")
        if at_boundary not in POLICIES:
            raise InvalidParameterError("at_boundary", at_boundary, f"must be one of {POLICIES}")
        self.solver, self.path, self.at_boundary = solver, path, at_boundary
        self.gain = check_real(gain, "gain", minimum=0.0, allow_minimum=True)
        self._speed = speed if callable(speed) else (lambda s, v=float(speed): v)

    def speed(self, s: float) -> float:
        """The nominal ds/dt at s (0 outside the path; at its ends the follower also stops
        where the motion would leave it)."""
        if not self.path.s_start <= s <= self.path.s_end:
            return 0.0
        return float(self._speed(s))

    def rates(self, q: np.ndarray, s: float) -> tuple[np.ndarray, float, float]:
        """(qdot (7,) rad/s, s-dot, b) at joint angles q and path parameter s."""
        arm, solver = self.solver.arm, self.solver
        s_clamped = min(max(s, self.path.s_start), self.path.s_end)
        error = pose_error(self.path.pose(s_clamped), arm.fk(q))
        # sign(b) keeps the correction stabilising when the motion runs reflected (b < 0).
        b, _ = solver.scale(float(arm.to_model(q)[3]))
        speed = self.speed(s)
        if (s <= self.path.s_start and b < 0.0) or (s >= self.path.s_end and b > 0.0):
            speed = 0.0  # at an end of the path, moving out of it: stop there
        feedback = self.gain * (1.0 if b >= 0.0 else -1.0) * error
        solution = solver.solve(q, speed * self.path.tangent(s_clamped) + feedback)
        return solution.qdot, solution.scale * speed, solution.scale

    def _rk4(
        self, q: np.ndarray, s: float, h: float, k1: tuple[np.ndarray, float]
    ) -> tuple[np.ndarray, float]:
        k2 = self.rates(q + 0.5 * h * k1[0], s + 0.5 * h * k1[1])[:2]
        k3 = self.rates(q + 0.5 * h * k2[0], s + 0.5 * h * k2[1])[:2]
        k4 = self.rates(q + h * k3[0], s + h * k3[1])[:2]
        q = q + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        s = s + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        return q, s

    def _advance(
        self, q: np.ndarray, s: float, h: float, k1: tuple[np.ndarray, float]
    ) -> tuple[np.ndarray, float]:
        """One RK4 step of (q, s); a step that would carry s past an end of the path is split
        there (the path speed stops at the end, a discontinuity RK4 must not straddle)."""
        start, end = self.path.s_start, self.path.s_end
        predicted = s + h * k1[1]
        if k1[1] != 0.0 and not start <= predicted <= end:
            target = end if predicted > end else start
            h_event = min(max((target - s) / k1[1], 0.0), h)
            if h_event > 0.0:
                q, s = self._rk4(q, s, h_event, k1)
            s = target
            if h - h_event > 0.0:
                q, s = self._rk4(q, s, h - h_event, self.rates(q, s)[:2])
        else:
            q, s = self._rk4(q, s, h, k1)
        return q, min(max(s, start), end)

    def run(
        self, q0: ArrayLike, duration: float, dt: float = 1e-3, s0: float | None = None
    ) -> FollowRun:
        """Integrate (q, s) with RK4 for ``duration`` s from q0 and s0 (default s_start)."""
        q = as_vector(q0, "q0", (7,)).copy()
        duration = check_real(duration, "duration", minimum=0.0)
        dt = check_real(dt, "dt", minimum=0.0, maximum=max(duration, 1e-300))
        s = self.path.s_start if s0 is None else float(s0)
        steps = int(math.ceil(duration / dt - 1e-9))
        record: dict[str, list] = {"time": [], "q": [], "s": [], "scale": []}
        held_at = None
        for k in range(steps + 1):
            t = k * dt
            qdot, s_rate, b = self.rates(q, s)
            if held_at is None and self.at_boundary == "hold" and b <= 0.0:
                held_at = t  # the path leaves the workspace here: stop, do not reflect
            record["time"].append(t)
            record["q"].append(q.copy())
            record["s"].append(s)
            record["scale"].append(0.0 if held_at is not None else b)
            if k == steps:
                break
            if held_at is not None:
                continue  # held: q and s stay
            h = min(dt, duration - t)
            q, s = self._advance(q, s, h, (qdot, s_rate))
        qs, ss = np.array(record["q"]), np.array(record["s"])
        errors = [
            pose_error(
                self.path.pose(min(max(x, self.path.s_start), self.path.s_end)),
                self.solver.arm.fk(row),
            )
            for row, x in zip(qs, ss, strict=True)
        ]
        errors_array = np.array(errors)
        return FollowRun(
            time=np.array(record["time"]),
            q=qs,
            s=ss,
            scale=np.array(record["scale"]),
            position_error=np.linalg.norm(errors_array[:, :3], axis=1),
            orientation_error=np.linalg.norm(errors_array[:, 3:], axis=1),
            held_at=held_at,
        )
