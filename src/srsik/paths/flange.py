"""Geometric flange paths for :class:`srsik.PathFollower`.

A flange path is a pose as a function of a path parameter s on [s_start, s_end] with its
derivative, the *tangent*: a twist per unit s, [dp/ds; omega], world frame, where R' = [omega]x R
(omega per unit s, so the flange's angular velocity is omega * s-dot). For the paths here s is in
metres of flange travel (chord length for a spline). Straight segments, circular arcs, splines
through waypoints and user callables; :class:`CompositePath` chains them.

:class:`WristPath` is the wrist-centre path of a flange path for an arm, w(s) = p(s) - d_wf z(s),
with its derivative w' = p' - omega x (p - w): what the boundary analysis
(:mod:`srsik.paths.boundary`) reads, because the elbow singularity depends on the wrist centre
alone.
For an arm with a tool (``SRSArm.with_tool``) a path is the TCP's, and its wrist-centre path
is that of the flange poses T_f = T_tcp T_tool^-1 (``SRSArm.wrist_center_from_tcp``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import (
    MAX_MAGNITUDE,
    as_array,
    as_vector,
    check_entries,
    check_real,
)
from srsik.exceptions import InvalidParameterError, ShapeError, SrsikError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import (
    cross,
    exp_so3,
    left_jacobian_so3,
    log_so3,
    rotation_angle,
    skew,
)

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline


def check_pose(pose: ArrayLike, name: str) -> np.ndarray:
    """``pose`` as a (4, 4) float array if it is a finite rigid transform (rotation to 1e-9,
    last row [0, 0, 0, 1]); InvalidParameterError naming ``name`` otherwise."""
    try:
        matrix = as_array(pose, name, "(4, 4)").astype(float)
    except SrsikError:  # ragged, complex, strings, None, ...
        raise InvalidParameterError(name, pose, "must be a (4, 4) array of real numbers") from None
    if matrix.shape != (4, 4) or not np.all(np.abs(matrix) <= MAX_MAGNITUDE):
        raise InvalidParameterError(name, pose, "must be a finite (4, 4) transform")
    rotation = matrix[:3, :3]
    if (
        not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
        or np.linalg.det(rotation) < 0.0
        or not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0])
    ):
        raise InvalidParameterError(name, pose, "is not a rigid transform (rotation, then 0 0 0 1)")
    return matrix


def check_flange_path(path: object, name: str) -> None:
    """Check that ``path`` has the :class:`FlangePath` interface: callable ``pose`` and
    ``tangent`` and real s_start < s_end (each within +-1e100); InvalidParameterError naming
    ``name`` otherwise."""
    missing = [m for m in ("pose", "tangent") if not callable(getattr(path, m, None))]
    if missing:
        raise InvalidParameterError(
            name, path, f"must be a flange path (no callable {' or '.join(missing)})"
        )
    start = check_real(getattr(path, "s_start", None), f"{name}.s_start", minimum=-math.inf)
    check_real(getattr(path, "s_end", None), f"{name}.s_end", minimum=start)


@runtime_checkable
class FlangePath(Protocol):
    """A flange pose along a path parameter s in [s_start, s_end].

    ``pose`` and ``tangent`` are what every path has. The path follower also reads where the
    tangent may jump (``corners``, the joints between segments) and each segment's own
    continuation past its joint (``segment_index``, ``segment_pose``, ``segment_tangent``);
    a class that subclasses FlangePath inherits the defaults for a path in one piece (no
    corners), and :func:`as_flange_path` gives any object with ``pose`` and ``tangent`` them.
    """

    s_start: float
    s_end: float

    def pose(self, s: float) -> np.ndarray:
        """Flange pose (4, 4), world frame, m."""
        ...

    def tangent(self, s: float) -> np.ndarray:
        """d(pose)/ds as a twist (6,): [dp/ds; omega per unit s], world frame."""
        ...

    @property
    def corners(self) -> np.ndarray:
        """Path parameters of the joints between segments, sorted (none by default)."""
        return np.empty(0)

    def segment_index(self, s: float, backwards: bool = False) -> int:
        """The segment s lies in; at a joint, the next one (the previous one when the motion
        runs ``backwards``). One segment, 0, by default."""
        return 0

    def segment_pose(self, k: int, s: float) -> np.ndarray:
        """Segment k's pose at the path's s, also beyond the segment's own range."""
        return self.pose(s)

    def segment_tangent(self, k: int, s: float) -> np.ndarray:
        """Segment k's tangent at the path's s, also beyond its range."""
        return self.tangent(s)


class _OnePiece(FlangePath):
    """A user's object with ``pose`` and ``tangent`` as a :class:`FlangePath` in one piece."""

    def __init__(self, path: object) -> None:
        self.path = path
        self.s_start, self.s_end = path.s_start, path.s_end  # type: ignore[attr-defined]

    def pose(self, s: float) -> np.ndarray:
        return self.path.pose(s)  # type: ignore[attr-defined]

    def tangent(self, s: float) -> np.ndarray:
        return self.path.tangent(s)  # type: ignore[attr-defined]


def as_flange_path(path: object, name: str = "path") -> FlangePath:
    """``path`` checked (:func:`check_flange_path`) as a :class:`FlangePath`: itself if it has
    the whole interface, else a view of it in one piece (no corners; an object with corners but
    without the segment methods is refused)."""
    check_flange_path(path, name)
    if isinstance(path, FlangePath):
        return path
    if hasattr(path, "corners"):
        raise InvalidParameterError(
            name,
            path,
            "has corners but not the segment methods the follower reads at them "
            "(segment_index, segment_pose, segment_tangent): subclass srsik.paths.FlangePath",
        )
    return _OnePiece(path)


class StraightPath(FlangePath):
    """A straight flange segment from ``start_pose`` to ``end_pose`` (4, 4), s in metres along
    it; the orientation turns at a constant rate about one axis (R(s) = exp(w s / L) R0)."""

    def __init__(self, start_pose: ArrayLike, end_pose: ArrayLike) -> None:
        self.start = check_pose(start_pose, "start_pose")
        end = check_pose(end_pose, "end_pose")
        self.direction = end[:3, 3] - self.start[:3, 3]
        length = float(np.linalg.norm(self.direction))
        if length == 0.0:
            raise InvalidParameterError("end_pose", end_pose, "must not be at the start")
        self.s_start, self.s_end = 0.0, length
        self.direction /= length
        self.rotation_rate = log_so3(end[:3, :3] @ self.start[:3, :3].T) / length
        self._rate = float(np.linalg.norm(self.rotation_rate))  # rad per metre
        # exp(w s) R0 = R0 + sin(|w| s) K R0 + (1 - cos(|w| s)) K^2 R0, K = [w / |w|]x.
        unit = self.rotation_rate / self._rate if self._rate > 0.0 else np.zeros(3)
        self._turn_sine = skew(unit) @ self.start[:3, :3]
        self._turn_cosine = skew(unit) @ self._turn_sine
        self._tangent = np.concatenate([self.direction, self.rotation_rate])

    def pose(self, s: float) -> np.ndarray:
        pose = np.eye(4)
        if self._rate > 0.0:
            angle = self._rate * s
            pose[:3, :3] = (
                self.start[:3, :3]
                + math.sin(angle) * self._turn_sine
                + (1.0 - math.cos(angle)) * self._turn_cosine
            )
        else:
            pose[:3, :3] = self.start[:3, :3]
        pose[:3, 3] = self.start[:3, 3] + s * self.direction
        return pose

    def tangent(self, s: float) -> np.ndarray:
        return self._tangent.copy()

    def compiled_form(self) -> dict[str, object]:
        """What :meth:`pose` and :meth:`tangent` evaluate, by name (the compiled follower's
        copy of this segment): start rotation and position, unit direction, turn rate (rad/m)
        and its two Rodrigues terms, the constant tangent."""
        return {
            "kind": "straight",
            "s_start": self.s_start,
            "rotation": self.start[:3, :3],
            "position": self.start[:3, 3],
            "direction": self.direction,
            "rate": self._rate,
            "turn_sine": self._turn_sine,
            "turn_cosine": self._turn_cosine,
            "tangent": self._tangent,
        }


class ArcPath(FlangePath):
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
        self.start = check_pose(start_pose, "start_pose")
        self.center = as_vector(center, "center", (3,))
        axis = as_vector(axis, "axis", (3,))
        if not np.linalg.norm(axis) > 0.0:
            raise InvalidParameterError("axis", axis, "must not be zero")
        self.axis = axis / np.linalg.norm(axis)
        lever = self.start[:3, 3] - self.center
        lever -= (lever @ self.axis) * self.axis
        self.radius = float(np.linalg.norm(lever))
        if self.radius == 0.0:
            raise InvalidParameterError("center", center, "the start lies on the axis")
        angle = check_real(angle, "angle", minimum=0.0)
        self.s_start, self.s_end = 0.0, self.radius * angle
        self.rotate = bool(rotate)
        # The lever from the centre turned by theta: along + cos(theta) p + sin(theta) axis x p
        # (Rodrigues' formula, in closed form for one fixed axis).
        self._along = self.center + (self.start[:3, 3] - self.center) @ self.axis * self.axis
        self._radial, self._binormal = lever, cross(self.axis, lever)
        self._skew = skew(self.axis)
        self._skew2 = self._skew @ self._skew

    def pose(self, s: float) -> np.ndarray:
        theta = s / self.radius
        c, sn = math.cos(theta), math.sin(theta)
        pose = np.eye(4)
        pose[:3, 3] = self._along + c * self._radial + sn * self._binormal
        if self.rotate:
            turn = np.eye(3) + sn * self._skew + (1.0 - c) * self._skew2
            pose[:3, :3] = turn @ self.start[:3, :3]
        else:
            pose[:3, :3] = self.start[:3, :3]
        return pose

    def tangent(self, s: float) -> np.ndarray:
        theta = s / self.radius
        c, sn = math.cos(theta), math.sin(theta)
        tangent = np.zeros(6)
        tangent[:3] = (c * self._binormal - sn * self._radial) / self.radius
        if self.rotate:
            tangent[3:] = self.axis / self.radius  # the arc's angular rate per metre
        return tangent

    def compiled_form(self) -> dict[str, object]:
        """What :meth:`pose` and :meth:`tangent` evaluate, by name (the compiled follower's
        copy of this arc): the point on the axis, the lever and its turned copy (m), the
        radius, whether the orientation turns, [axis]x and its square, the start rotation."""
        return {
            "kind": "arc",
            "s_start": self.s_start,
            "rotation": self.start[:3, :3],
            "along": self._along,
            "radial": self._radial,
            "binormal": self._binormal,
            "radius": self.radius,
            "rotate": self.rotate,
            "skew": self._skew,
            "skew2": self._skew2,
            "axis": self.axis,
        }


class CallablePath(FlangePath):
    """A user's path: ``pose(s) -> (4, 4)`` on [s_start, s_end]; its tangent by central
    differences (step ``step`` in s) unless ``tangent(s) -> (6,)`` is given.

    Every pose the callable returns must be a finite rigid transform (:func:`check_pose`) and
    every tangent a finite (6,) twist; otherwise :meth:`pose` / :meth:`tangent` raise an
    SrsikError naming the call (``pose(s=...)``: InvalidParameterError; ``tangent(s=...)``:
    an InvalidInputError). The ends and the tangent at s_start are checked when the path is
    built.
    """

    def __init__(
        self,
        pose: Callable[[float], np.ndarray],
        s_start: float,
        s_end: float,
        tangent: Callable[[float], np.ndarray] | None = None,
        step: float = 1e-6,
    ) -> None:
        if not callable(pose):
            raise InvalidParameterError("pose", pose, "must be callable: s -> (4, 4) pose")
        if tangent is not None and not callable(tangent):
            raise InvalidParameterError("tangent", tangent, "must be callable (s -> (6,)) or None")
        self._pose, self._tangent, self.step = pose, tangent, check_real(step, "step", minimum=0)
        self.s_start = check_real(s_start, "s_start", minimum=-math.inf)
        self.s_end = check_real(s_end, "s_end", minimum=self.s_start)
        for end in (self.s_start, self.s_end):
            self.pose(end)
        self.tangent(self.s_start)

    def pose(self, s: float) -> np.ndarray:
        return check_pose(self._pose(s), f"pose(s={s!r})")

    def tangent(self, s: float) -> np.ndarray:
        if self._tangent is not None:
            return as_vector(self._tangent(s), f"tangent(s={s!r})", (6,)).copy()
        ahead, behind = self.pose(s + self.step), self.pose(s - self.step)
        velocity = (ahead[:3, 3] - behind[:3, 3]) / (2.0 * self.step)
        rate = log_so3(ahead[:3, :3] @ behind[:3, :3].T) / (2.0 * self.step)
        return np.concatenate([velocity, rate])


class CompositePath(FlangePath):
    """Flange paths run one after the other: segment k covers its own length of s, starting
    where segment k-1 ends. Each segment must start at the pose where the previous one ends
    (``tolerance`` in m and rad). At a joint the tangent is the next segment's (a corner's two
    one-sided tangents are those just before and at ``corners``)."""

    def __init__(self, segments: Sequence[FlangePath], *, tolerance: float = 1e-9) -> None:
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Iterable):
            raise InvalidParameterError("segments", segments, "must be a sequence of flange paths")
        self.segments = tuple(segments)
        if not self.segments:
            raise InvalidParameterError("segments", segments, "must not be empty")
        for k, segment in enumerate(self.segments):
            check_flange_path(segment, f"segments[{k}]")
        tolerance = check_real(tolerance, "tolerance", minimum=0.0, allow_minimum=True)
        for k in range(1, len(self.segments)):
            end = self.segments[k - 1].pose(self.segments[k - 1].s_end)
            start = self.segments[k].pose(self.segments[k].s_start)
            gap = pose_distance(end, start)
            if max(gap) > tolerance:
                raise InvalidParameterError(
                    "segments",
                    segments,
                    f"segment {k} starts {gap[0]:.3g} m, {gap[1]:.3g} rad from the end of "
                    f"segment {k - 1}",
                )
        lengths = [segment.s_end - segment.s_start for segment in self.segments]
        self._offsets = np.concatenate([[0.0], np.cumsum(lengths)])
        if not self._offsets[-1] <= MAX_MAGNITUDE:
            raise InvalidParameterError("segments", segments, "are longer than 1e100 together")
        self.s_start, self.s_end = 0.0, float(self._offsets[-1])

    @property
    def corners(self) -> np.ndarray:
        """Path parameters of the joints between segments, (len(segments) - 1,)."""
        return self._offsets[1:-1].copy()

    def _locate(self, s: float) -> tuple[FlangePath, float]:
        k = int(np.searchsorted(self._offsets, s, side="right")) - 1
        k = min(max(k, 0), len(self.segments) - 1)
        segment = self.segments[k]
        return segment, segment.s_start + (s - self._offsets[k])

    def pose(self, s: float) -> np.ndarray:
        segment, local = self._locate(s)
        return segment.pose(local)

    def tangent(self, s: float) -> np.ndarray:
        segment, local = self._locate(s)
        return segment.tangent(local)

    def segment_index(self, s: float, backwards: bool = False) -> int:
        """The segment s lies in; at a joint, the next one (or the previous one when the
        motion runs ``backwards``)."""
        if backwards:
            k = int(np.searchsorted(self._offsets, s, side="left")) - 1
        else:
            k = int(np.searchsorted(self._offsets, s, side="right")) - 1
        return min(max(k, 0), len(self.segments) - 1)

    def segment_pose(self, k: int, s: float) -> np.ndarray:
        """Segment k's pose at the composite's s, also beyond the segment's own range (its
        own continuation: what an integration step that ends on a joint reads)."""
        segment = self.segments[k]
        return segment.pose(segment.s_start + (s - self._offsets[k]))

    def segment_tangent(self, k: int, s: float) -> np.ndarray:
        """Segment k's tangent at the composite's s, also beyond its range."""
        segment = self.segments[k]
        return segment.tangent(segment.s_start + (s - self._offsets[k]))


class SplinePath(FlangePath):
    """A C2 flange path through waypoints, s = the cumulative chord length between them (m).

    Positions: a cubic spline (scipy ``CubicSpline``). Orientations: one held along the path,
    or R(s) = exp(phi(s)) R_0 with phi a cubic spline of the waypoints' rotation vectors
    phi_i = log(R_i R_0^T) from the first one (continuous angular velocity and acceleration;
    the angular velocity is J_l(phi) phi', :func:`srsik.model.rotations.left_jacobian_so3`). Of the
    rotation vectors (theta + 2 pi k) a of each waypoint, phi_i is the one nearest phi_(i-1),
    so the tool turns the short way between waypoints also past pi. Consecutive waypoints must
    be turned less than pi/2 from each other, and each less than 3 pi / 2 from the first (J_l
    is singular at |phi| = 2 pi).

    Args:
        positions: Waypoint positions (N, 3), world frame, m, N >= 2, consecutive ones at least
            1e-9 m apart.
        orientations: One rotation (3, 3) held along the path, or one per waypoint (N, 3, 3).
        bc_type: The splines' end conditions (``CubicSpline``'s ``bc_type``; N = 2: natural).
    """

    def __init__(
        self, positions: ArrayLike, orientations: ArrayLike, *, bc_type: str = "not-a-knot"
    ) -> None:
        from scipy.interpolate import CubicSpline

        points = _real_parameter(positions, "positions")
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
            raise InvalidParameterError("positions", positions, "must have shape (N >= 2, 3)")
        if not np.all(np.abs(points) <= MAX_MAGNITUDE):
            raise InvalidParameterError("positions", positions, "must be finite (within 1e100)")
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(chords < MIN_CHORD):
            raise InvalidParameterError(
                "positions",
                positions,
                f"has two equal consecutive points (< {MIN_CHORD:g} m apart)",
            )
        knots = np.concatenate([[0.0], np.cumsum(chords)])
        if not np.all(np.diff(knots) > 0.0):  # a chord lost in the round-off of a long path
            raise InvalidParameterError(
                "positions", positions, "has consecutive points too close for the path's length"
            )
        self.knots = knots
        self.s_start, self.s_end = 0.0, float(knots[-1])
        end_conditions = bc_type if len(points) > 2 else "natural"
        try:
            self._positions = _Cubic(CubicSpline(knots, points, bc_type=end_conditions))
        except (ValueError, TypeError) as error:
            raise InvalidParameterError(
                "bc_type", bc_type, f"refused by CubicSpline: {error}"
            ) from None
        rotations = _real_parameter(orientations, "orientations")
        if rotations.shape == (3, 3):
            rotations = np.repeat(rotations[None], len(points), axis=0)
        if rotations.shape != (len(points), 3, 3) or not np.all(np.isfinite(rotations)):
            raise InvalidParameterError(
                "orientations", orientations, f"must have shape (3, 3) or ({len(points)}, 3, 3)"
            )
        for k, rotation in enumerate(rotations):
            if (
                not np.all(np.abs(rotation) <= 1.0 + 1e-9)  # a rotation's entries, before products
                or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
                or np.linalg.det(rotation) < 0.0
            ):
                raise InvalidParameterError("orientations", orientations, f"[{k}] is no rotation")
        self._first = rotations[0]
        pairs = zip(rotations[:-1], rotations[1:], strict=True)
        if max(rotation_angle(b @ a.T) for a, b in pairs) >= math.pi / 2:
            raise InvalidParameterError(
                "orientations", orientations, "turn pi/2 or more between two waypoints"
            )
        turns = _unwrapped_rotation_vectors(rotations)
        if np.max(np.linalg.norm(turns, axis=1)) >= 1.5 * math.pi:
            raise InvalidParameterError(
                "orientations", orientations, "turn 3 pi / 2 or more from the first waypoint"
            )
        self._held = not np.any(turns)
        self._turns = _Cubic(CubicSpline(knots, turns, bc_type=end_conditions))

    def poses(self, s: np.ndarray) -> np.ndarray:
        """pose(s) for parameters (N,), (N, 4, 4)."""
        return np.array([self.pose(x) for x in np.atleast_1d(np.asarray(s, dtype=float))])

    def pose(self, s: float) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, 3] = self._positions(s)
        if self._held:
            pose[:3, :3] = self._first
        else:
            pose[:3, :3] = exp_so3(self._turns(s)) @ self._first
        return pose

    def tangent(self, s: float) -> np.ndarray:
        velocity = self._positions(s, 1)
        if self._held:
            return np.concatenate([velocity, np.zeros(3)])
        return np.concatenate([velocity, left_jacobian_so3(self._turns(s)) @ self._turns(s, 1)])

    def compiled_form(self) -> dict[str, object]:
        """What :meth:`pose` and :meth:`tangent` evaluate, by name (the compiled follower's
        copy of this spline): the knots (P + 1,), the cubic pieces of the positions and of the
        rotation vectors (4, P, 3; highest power first), the first rotation, whether it is
        held."""
        return {
            "kind": "spline",
            "s_start": self.s_start,
            "rotation": self._first,
            "knots": self._positions.knots,
            "positions": self._positions.coefficients,
            "turns": self._turns.coefficients,
            "held": self._held,
        }


#: Smallest distance between consecutive waypoints of a :class:`SplinePath`, m.
MIN_CHORD = 1e-9


def _real_parameter(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a float array, or InvalidParameterError naming ``name`` (complex numbers,
    strings, None, ragged sequences: never a silently dropped imaginary part)."""
    try:
        return as_array(value, name).astype(float)
    except SrsikError:
        raise InvalidParameterError(name, value, "must be an array of real numbers") from None


def _unwrapped_rotation_vectors(rotations: np.ndarray) -> np.ndarray:
    """phi_i with exp(phi_i) R_0 = R_i, each the equivalent (theta + 2 pi k) a nearest
    phi_(i-1) (phi_0 = 0), (N, 3)."""
    turns = np.zeros((len(rotations), 3))
    for i in range(1, len(rotations)):
        vector = log_so3(rotations[i] @ rotations[0].T)
        angle = float(np.linalg.norm(vector))
        if angle > 0.0:
            axis = vector / angle
            candidates = [(angle + 2.0 * math.pi * k) * axis for k in (-1, 0, 1)]
            vector = min(candidates, key=lambda c: float(np.linalg.norm(c - turns[i - 1])))
        turns[i] = vector
    return turns


class _Cubic:
    """A ``CubicSpline``'s pieces evaluated directly (Horner), value or first derivative at one
    s: ~10x faster than calling the spline for a single point, which the follower does a few
    times per integration stage."""

    def __init__(self, spline: CubicSpline) -> None:
        self.knots = np.asarray(spline.x, dtype=float)
        self.coefficients = np.asarray(spline.c, dtype=float)

    def __call__(self, s: float, derivative: int = 0) -> np.ndarray:
        piece = int(np.searchsorted(self.knots, s, side="right")) - 1
        piece = min(max(piece, 0), len(self.knots) - 2)
        x = s - self.knots[piece]
        c3, c2, c1, c0 = self.coefficients[:, piece]
        if derivative == 0:
            return ((c3 * x + c2) * x + c1) * x + c0
        return (3.0 * c3 * x + 2.0 * c2) * x + c1


def _finite_matrix(value: ArrayLike, name: str, shape: tuple[int, int]) -> np.ndarray:
    """``value`` as a finite float array of ``shape``, or the matching InvalidInputError."""
    matrix = as_array(value, name, str(shape))
    if matrix.shape != shape:
        raise ShapeError(name, str(shape), matrix.shape)
    matrix = matrix.astype(float)
    check_entries(matrix, name)
    return matrix


def pose_distance(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(|p_a - p_b| in m, angle of R_a R_b^T in rad) of two poses (4, 4)."""
    a, b = _finite_matrix(a, "a", (4, 4)), _finite_matrix(b, "b", (4, 4))
    return (
        float(np.linalg.norm(a[:3, 3] - b[:3, 3])),
        float(np.linalg.norm(log_so3(a[:3, :3] @ b[:3, :3].T))),
    )


def _parameters(s: ArrayLike) -> np.ndarray:
    """Path parameters as a finite float (N,) array (a scalar gives N = 1)."""
    values = np.atleast_1d(as_array(s, "s", "() or (N,)")).astype(float)
    if values.ndim != 1:
        raise ShapeError("s", "() or (N,)", values.shape)
    check_entries(values, "s")
    return values


class WristPath:
    """The wrist-centre path w(s) = p(s) - d_wf z(s) of a flange path for ``arm`` (module
    docstring; of the flange poses T(s) T_tool^-1 for a TCP path with a tool): ``path(s)``
    and ``derivative(s)`` map parameters (N,) to (N, 3), world, m."""

    def __init__(self, arm: SRSArm, path: FlangePath) -> None:
        check_arm(arm)
        check_flange_path(path, "path")
        self.arm, self.flange_path = arm, path

    def __call__(self, s: np.ndarray) -> np.ndarray:
        values = _parameters(s)
        batch = getattr(self.flange_path, "poses", None)
        if batch is not None and len(values) > 1:
            poses = batch(values)
            return np.array([self.arm.wrist_center_from_tcp(pose) for pose in poses])
        return np.array(
            [self.arm.wrist_center_from_tcp(self.flange_path.pose(float(x))) for x in values]
        ).reshape(len(values), 3)

    def derivative(self, s: np.ndarray) -> np.ndarray:
        values = _parameters(s)
        rows = []
        for x in values:
            pose = self.flange_path.pose(float(x))
            tangent = self.flange_path.tangent(float(x))
            lever = pose[:3, 3] - self.arm.wrist_center_from_tcp(pose)
            rows.append(tangent[:3] - cross(tangent[3:], lever))
        return np.array(rows).reshape(len(values), 3)
