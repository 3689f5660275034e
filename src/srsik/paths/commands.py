"""Commands for the simulation: what a solver should follow at time t and configuration q.

A command is any callable ``command(t, q)`` returning either the solver's command vector (a
flange twist (6,) or a wrist velocity (3,)) or a :class:`CommandSample`, which can also carry a
path's own singular factor for the path-factor rule. Two commands reproduce section V:

* :class:`ConstantTwist`: a constant flange twist (experiment A, a degenerate singular path);
* :class:`CircularWristPath`: the wrist centre on a circle tangent to the outer workspace
  boundary (experiment B, Fig. 4), with the radial speed divided by S4 of eqs. (24)-(25).

Both also describe their geometric path, so that the deviation of a run from it can be
measured (:mod:`srsik.motion.metrics`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import (
    as_array,
    as_pose,
    as_vector,
    check_entries,
    check_real,
)
from srsik.exceptions import InvalidInputError, InvalidParameterError, ShapeError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import exp_so3, skew


@dataclass(frozen=True)
class CommandSample:
    """One command for a solver.

    Attributes:
        value: The command vector: flange twist [v; omega] (6,) or wrist velocity (3,), base
            frame, SI units.
        radial_velocity_over_s4: The path's radial wrist speed divided by S4 (m/s), used only by
            ``PositioningSolver(rule="path_factor")`` (eqs. 24-25); None otherwise.
        arm_angle_rate: The arm angle's rate d psi / dt (rad/s, :mod:`srsik.model.arm_angle`) to
            achieve with the self-motion, passed as ``solve(..., arm_angle_rate=...)`` (only
            solvers with that parameter, e.g. ``SingularityConsistentSolver``); None: no request.

    Raises:
        InvalidParameterError: ``arm_angle_rate`` neither None nor a finite real number.
    """

    value: np.ndarray
    radial_velocity_over_s4: float | None = None
    arm_angle_rate: float | None = None

    def __post_init__(self) -> None:
        if self.arm_angle_rate is not None:
            rate = check_real(
                self.arm_angle_rate, "arm_angle_rate", minimum=-math.inf, unit=" rad/s"
            )
            object.__setattr__(self, "arm_angle_rate", rate)


class Command(Protocol):
    """What :func:`srsik.simulate` integrates: ``command(t, q)``."""

    def __call__(self, t: float, q: np.ndarray) -> CommandSample | np.ndarray:
        """The command at time ``t`` (s) and configuration ``q`` (rad)."""
        ...


class ConstantTwist:
    """A constant flange twist [v; omega] in the base frame (experiment A of section V).

    Integrated from a start pose (p0, R0), the commanded motion is the curve
    p(s) = p0 + v s, R(s) = exp([omega] s) R0 for s in seconds at full speed; a solver that
    scales the twist by b only changes how fast s advances, never the curve.

    Args:
        twist: (6,), m/s and rad/s.
    """

    def __init__(self, twist: ArrayLike) -> None:
        self.twist = as_vector(twist, "twist", (6,))

    def __call__(self, t: float, q: np.ndarray) -> np.ndarray:
        return self.twist

    def wrist_centers(self, arm: SRSArm, start_pose: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Wrist centres (N, 3) on the commanded curve at path parameters ``s`` (N,), world
        frame, m: the flange moved by v s and the wrist-flange lever turned by exp([omega] s)
        (Rodrigues), so a solver-independent wrist path (e.g. for srsik.paths.boundary). With a tool
        the twist and ``start_pose`` are the TCP's and the lever is wrist-TCP."""
        check_arm(arm)
        s = np.atleast_1d(as_array(s, "s", "() or (N,)")).astype(float)
        if s.ndim != 1:
            raise ShapeError("s", "() or (N,)", s.shape)
        check_entries(s, "s")
        start_pose = as_pose(start_pose, "start_pose")
        velocity, omega = self.twist[:3], self.twist[3:]
        lever0 = start_pose[:3, 3] - arm.wrist_center_from_tcp(start_pose)  # wrist -> TCP
        rate = float(np.linalg.norm(omega))
        unit = omega / rate if rate > 0.0 else np.zeros(3)
        angle = rate * s[:, None]
        lever = (
            lever0 * np.cos(angle)
            + np.cross(unit, lever0) * np.sin(angle)
            + unit * (unit @ lever0) * (1.0 - np.cos(angle))
        )
        return start_pose[:3, 3] + velocity * s[:, None] - lever

    def reference_pose(self, start_pose: np.ndarray, s: float) -> np.ndarray:
        """Pose (4, 4) on the commanded curve at path parameter ``s`` (seconds at full speed)."""
        pose = np.eye(4)
        pose[:3, :3] = exp_so3(self.twist[3:] * s) @ start_pose[:3, :3]
        pose[:3, 3] = start_pose[:3, 3] + self.twist[:3] * s
        return pose

    def path_parameter(self, start_pose: np.ndarray, position: np.ndarray) -> float:
        """s of the point of the commanded line nearest to ``position`` (needs v != 0)."""
        v = self.twist[:3]
        speed2 = float(v @ v)
        if speed2 == 0.0:
            raise InvalidParameterError("twist", self.twist, "the path needs a linear velocity")
        return float((position - start_pose[:3, 3]) @ v / speed2)

    def deviation(self, start_pose: np.ndarray, pose: np.ndarray) -> tuple[float, float]:
        """(position error in m, orientation error in rad) of ``pose`` from the curve.

        The nearest point of the line gives s; the orientation is compared with R(s).
        """
        position, orientation = self.deviations(start_pose, pose[None])
        return float(position[0]), float(orientation[0])

    def deviations(
        self, start_pose: np.ndarray, poses: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`deviation` of a stack of poses (N, 4, 4): two (N,) arrays, m and rad."""
        v, omega = self.twist[:3], self.twist[3:]
        speed2 = float(v @ v)
        if speed2 == 0.0:
            raise InvalidParameterError("twist", self.twist, "the path needs a linear velocity")
        offsets = poses[:, :3, 3] - start_pose[:3, 3]
        s = offsets @ v / speed2
        position = np.linalg.norm(offsets - np.outer(s, v), axis=1)
        # R(s)^T R_pose = R0^T exp(-[omega] s) R_pose, its angle by Rodrigues in closed form.
        theta = np.linalg.norm(omega)
        k = skew(omega / theta) if theta > 0 else np.zeros((3, 3))
        angle = theta * s
        exp_minus = (
            np.eye(3)[None]
            - np.sin(angle)[:, None, None] * k[None]
            + (1.0 - np.cos(angle))[:, None, None] * (k @ k)[None]
        )
        relative = np.einsum("ji,njk,nkl->nil", start_pose[:3, :3], exp_minus, poses[:, :3, :3])
        cosine = 0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0)
        skew_part = np.stack(
            [
                relative[:, 2, 1] - relative[:, 1, 2],
                relative[:, 0, 2] - relative[:, 2, 0],
                relative[:, 1, 0] - relative[:, 0, 1],
            ],
            axis=1,
        )
        orientation = np.arctan2(0.5 * np.linalg.norm(skew_part, axis=1), cosine)
        return position, orientation


class CircularWristPath:
    """The wrist centre on a circle tangent to the outer workspace boundary (Fig. 4).

    The circle lies in the plane through the shoulder spanned by ``center_direction`` u and
    ``tangent_direction`` w (default: base x and y), with centre p_S + a u and radius r,
    a + r = d3 + d5, so that it touches the boundary at gamma = 0:

        p(gamma) = p_S + (a + r cos gamma) u + r sin gamma w.

    gamma runs from ``gamma_start`` to ``gamma_end`` at constant speed in ``duration`` s and
    stops there. Along the path (docs/derivation.md section 11) S4 = s4_sign 2 cos(q4/2) k
    sin(gamma/2) with k = sqrt(a r / (d3 d5)) (eq. 24) and the radial speed is
    W p_z = -(a r / r_s) gamma-dot sin(gamma) (eq. 25 with its sign corrected), so the ratio

        W p_z / S4 = -a r gamma-dot cos(gamma/2) / (s4_sign r_s k cos(q4/2))

    is finite at the tangency point; it is passed as ``radial_velocity_over_s4``.

    Args:
        arm: The arm (its shoulder and reach fix the circle's centre).
        radius: r in metres, 0 < r < d3 + d5.
        gamma_start, gamma_end: Path angles in radians.
        duration: Time to go from gamma_start to gamma_end, seconds.
        s4_sign: The sign of eq. (24): -1 when S4 > 0 for gamma < 0 (the paper's case).
        center_direction, tangent_direction: Orthogonal world-frame directions u and w.
        as_twist: Command a flange twist [wrist velocity; 0] (the flange translates with the
            wrist, its orientation held) instead of the wrist velocity, for 7-joint solvers.
    """

    def __init__(
        self,
        arm: SRSArm,
        radius: float = 0.4,
        gamma_start: float = -math.pi / 2,
        gamma_end: float = math.pi / 2,
        duration: float = 10.0,
        s4_sign: int = -1,
        center_direction: ArrayLike = (1.0, 0.0, 0.0),
        tangent_direction: ArrayLike = (0.0, 1.0, 0.0),
        as_twist: bool = False,
    ) -> None:
        check_arm(arm)
        self.arm = arm
        self.radius = check_real(radius, "radius", minimum=0.0, maximum=arm.outer_reach)
        if self.radius == arm.outer_reach:
            raise InvalidParameterError("radius", radius, "must be < d_se + d_ew")
        self.gamma_start = check_real(gamma_start, "gamma_start", minimum=-math.inf)
        self.gamma_end = check_real(gamma_end, "gamma_end", minimum=-math.inf)
        self.duration = check_real(duration, "duration", minimum=0.0)
        sign: object = s4_sign  # any object may come in: checked before the tuple test
        if isinstance(sign, bool) or not isinstance(sign, numbers.Integral) or sign not in (1, -1):
            raise InvalidParameterError("s4_sign", s4_sign, "must be +1 or -1")
        self.s4_sign = int(s4_sign)
        self.as_twist = bool(as_twist)
        u = as_vector(center_direction, "center_direction", (3,))
        w = as_vector(tangent_direction, "tangent_direction", (3,))
        norms = float(np.linalg.norm(u)), float(np.linalg.norm(w))
        if min(norms) == 0.0 or abs(u @ w) > 1e-9 * norms[0] * norms[1]:
            raise InvalidParameterError(
                "center_direction", center_direction, "u and w must be non-zero and orthogonal"
            )
        self.u, self.w = u / norms[0], w / norms[1]
        self.center_distance = arm.outer_reach - self.radius  # a
        self.k = math.sqrt(self.center_distance * self.radius / (arm.d_se * arm.d_ew))
        self.gamma_rate = (self.gamma_end - self.gamma_start) / self.duration
        # The whole arc must stay outside the inner boundary r_s = |d3 - d5| (reachable);
        # r_s is smallest where cos(gamma) is, sampled finely enough for any arc.
        arc = np.linspace(self.gamma_start, self.gamma_end, 2001)
        if min(self.shoulder_wrist_distance(g) for g in arc) <= arm.inner_reach:
            raise InvalidParameterError(
                "radius", radius, "the arc leaves the workspace (r_s <= |d_se - d_ew|)"
            )

    # ------------------------------------------------------------------ the path itself
    def gamma(self, t: float) -> float:
        """Path angle at time t (s), held at the end values outside [0, duration]."""
        fraction = min(max(t / self.duration, 0.0), 1.0)
        return self.gamma_start + fraction * (self.gamma_end - self.gamma_start)

    def position(self, gamma: float) -> np.ndarray:
        """Wrist centre on the circle at angle gamma, base frame, (3,) m."""
        a, r = self.center_distance, self.radius
        return self.arm.shoulder + (a + r * math.cos(gamma)) * self.u + r * math.sin(gamma) * self.w

    def velocity(self, t: float) -> np.ndarray:
        """Wrist velocity at time t, (3,) m/s, on [0, duration] (zero outside).

        The end point belongs to the motion, so that the last stage of an integrator step that
        ends at ``duration`` still sees the path's velocity.
        """
        if not 0.0 <= t <= self.duration:
            return np.zeros(3)
        gamma, r = self.gamma(t), self.radius
        return r * self.gamma_rate * (-math.sin(gamma) * self.u + math.cos(gamma) * self.w)

    def shoulder_wrist_distance(self, gamma: float) -> float:
        """r_s along the path, sqrt(a^2 + r^2 + 2 a r cos gamma), metres."""
        a, r = self.center_distance, self.radius
        return math.sqrt(a * a + r * r + 2.0 * a * r * math.cos(gamma))

    def elbow_index(self, gamma: float) -> float:
        """S4 along the path from eq. (24) (the path's own elbow index)."""
        half = self.k * math.sin(0.5 * gamma)
        return self.s4_sign * 2.0 * math.sqrt(max(1.0 - half * half, 0.0)) * half

    def radial_velocity_over_s4(self, t: float) -> float:
        """W p_z / S4 at time t from eqs. (24)-(25), m/s: finite at the tangency point."""
        if not 0.0 <= t <= self.duration:
            return 0.0
        gamma = self.gamma(t)
        half = self.k * math.sin(0.5 * gamma)
        cos_half_q4 = math.sqrt(max(1.0 - half * half, 0.0))
        return (-self.center_distance * self.radius * self.gamma_rate * math.cos(0.5 * gamma)) / (
            self.s4_sign * self.shoulder_wrist_distance(gamma) * self.k * cos_half_q4
        )

    def __call__(self, t: float, q: np.ndarray) -> CommandSample:
        """The path velocity and its radial factor at time t.

        Raises:
            InvalidInputError: at the start of the path (t <= 0) the arm's elbow branch (sign of
                S4 = sin q4) contradicts ``s4_sign``: the ratio would push the wrist off the
                circle. (Later the arm may legitimately lag behind the time-parameterised path,
                e.g. under the SC rule; the metrics measure that.)
        """
        path_s4 = self.elbow_index(self.gamma(t))
        s4 = math.sin(float(self.arm.to_model(np.asarray(q, dtype=float))[3])) if t <= 0.0 else 0.0
        if t <= 0.0 and abs(path_s4) > 0.05 and s4 * path_s4 < 0.0:
            raise InvalidInputError(
                "q",
                f"S4 = {s4:+.3f} but the path expects S4 = {path_s4:+.3f} at "
                f"t = {t:.3f} s: s4_sign={self.s4_sign} does not match the arm's elbow branch",
            )
        velocity = self.velocity(t)
        if self.as_twist:
            velocity = np.concatenate([velocity, np.zeros(3)])
        return CommandSample(velocity, self.radial_velocity_over_s4(t))

    def deviation(self, point: np.ndarray) -> float:
        """Distance (m) of a base-frame point from the circle (in and out of its plane)."""
        return float(self.deviations(np.asarray(point, dtype=float)[None])[0])

    def deviations(self, points: np.ndarray) -> np.ndarray:
        """:meth:`deviation` of a stack of points (N, 3): (N,) distances, m."""
        relative = points - (self.arm.shoulder + self.center_distance * self.u)
        normal = np.cross(self.u, self.w)
        out_of_plane = relative @ normal
        in_plane = relative - out_of_plane[:, None] * normal
        return np.hypot(np.linalg.norm(in_plane, axis=1) - self.radius, out_of_plane)
