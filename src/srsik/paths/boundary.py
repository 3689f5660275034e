"""Where a wrist path meets the elbow boundary, and the path's own singular factor there.

S4 = 0 on two spheres about the shoulder: the outer boundary r_s = d3 + d5 (stretched arm,
q4 = 0) and the inner one r_s = |d3 - d5| (folded arm, q4 = pi). For a wrist path p(s) with
r(s) = |p(s) - p_S| let

    g(s) = ((d3 + d5)^2 - r^2) / (d3 d5)      (outer)     or     (r^2 - (d3 - d5)^2) / (d3 d5)
    (inner), so that 1 -+ C4 = g / 2 and g >= 0 inside the workspace.

A contact is a zero of g: *transversal* where g changes sign (the path leaves the workspace; a
degenerate singular path, the SC rule's case), *tangent* where g has a double zero (the path
touches the boundary and stays inside; a nondegenerate one). On a branch that changes at a
tangent contact s0, S4 = sigma h(s) sqrt((1 +- C4) / 2) with the signed root
h = sign(s - s0) sqrt(g), smooth through s0, and the radial wrist speed r' s-dot over S4 is

    r-dot / S4 = -+ sigma d3 d5 h'(s) s-dot / (r sqrt((1 +- C4) / 2)),

finite at s0 (h'(s0) = sqrt(g''(s0) / 2)): the generalisation of the paper's eqs. (24)-(25),
which work it out by hand for one circle (docs/derivation.md section 17). It is what the
path-factor rule takes as ``radial_velocity_over_s4``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from srsik._validation import (
    MAX_MAGNITUDE,
    as_array,
    check_entries,
    check_integer,
    check_real,
)
from srsik.exceptions import InvalidParameterError, ShapeError
from srsik.method.roots import bracket_root
from srsik.model.arm import SRSArm, check_arm
from srsik.paths.commands import CommandSample

#: A wrist path: path parameters (N,) -> wrist centres (N, 3), world frame, metres.
WristPath = Callable[[np.ndarray], np.ndarray]

BOUNDARIES = ("outer", "inner")


def boundary_function(arm: SRSArm, points: np.ndarray, boundary: str = "outer") -> np.ndarray:
    """g of the module docstring for wrist centres ``points`` (N, 3): >= 0 inside, 0 on it."""
    check_arm(arm)
    if not isinstance(boundary, str) or boundary not in BOUNDARIES:
        raise InvalidParameterError("boundary", boundary, f"must be one of {BOUNDARIES}")
    points = as_array(points, "points", "(..., 3)").astype(float)
    if points.ndim == 0 or points.shape[-1] != 3:
        raise ShapeError("points", "(..., 3)", points.shape)
    check_entries(points, "points")
    r2 = np.sum((points - arm.shoulder) ** 2, axis=-1)
    product = arm.d_se * arm.d_ew
    if boundary == "outer":
        return (arm.outer_reach**2 - r2) / product
    return (r2 - arm.inner_reach**2) / product


def _check_sign(s4_sign: object) -> None:
    if (
        isinstance(s4_sign, bool)
        or not isinstance(s4_sign, numbers.Integral)
        or s4_sign not in (1, -1)
    ):
        raise InvalidParameterError("s4_sign", s4_sign, "must be +1 or -1")


@dataclass(frozen=True)
class BoundaryContact:
    """Where a wrist path meets a boundary.

    Attributes:
        s: Path parameter of the contact.
        kind: ``"transversal"`` (g changes sign: the path leaves the workspace),
            ``"tangent"`` (a double zero of g: the path touches the boundary and stays inside)
            or ``"turning"`` (g reaches zero with a nonzero one-sided slope and stays >= 0:
            the path arrives transversally at a corner on the boundary and turns back inside;
            degenerate like a transversal contact, but the path continues).
        boundary: ``"outer"`` (r_s = d3 + d5) or ``"inner"`` (r_s = |d3 - d5|).
    """

    s: float
    kind: str
    boundary: str


def path_points(path: WristPath, s: np.ndarray, name: str = "path") -> np.ndarray:
    """``path(s)`` for parameters ``s`` (N,), checked: a finite (N, 3) array of real numbers;
    otherwise an InvalidInputError naming the path and the first bad parameter
    (``path(s=0.5)``)."""
    if not callable(path):
        raise InvalidParameterError(name, path, "must be callable: s (N,) -> points (N, 3)")
    s = np.atleast_1d(as_array(s, "s", "(N,)")).astype(float)
    if s.ndim != 1:
        raise ShapeError("s", "(N,)", s.shape)
    expected = f"({len(s)}, 3)"
    points = as_array(path(s), name, expected)
    if points.shape != (len(s), 3):
        raise ShapeError(name, expected, points.shape)
    points = points.astype(float)
    bad = ~(np.abs(points) <= MAX_MAGNITUDE)
    if bad.any():
        row = int(np.flatnonzero(bad.any(axis=1))[0])
        check_entries(points[row], f"{name}(s={float(s[row])!r})")
    return points


def find_boundary_contacts(
    arm: SRSArm,
    path: WristPath,
    s_start: float,
    s_end: float,
    *,
    samples: int = 4001,
    touch: float = 1e-9,
) -> list[BoundaryContact]:
    """The contacts of ``path`` on [s_start, s_end] with both boundaries, in path order.

    g is sampled at ``samples`` points and read as +1 (> ``touch``), -1 (< -touch) or 0 (on the
    boundary to within round-off: g is a difference of squares of ~1 m, so a tangent path
    grazes it with values of either sign around 1e-16). A change between +1 and -1 is a
    transversal contact (located to the last bits by regula falsi); a local minimum of g, or a
    run of 0s, between +1s whose minimum (golden-section search) is within ``touch`` of 0 is a
    tangent contact if g grows quadratically on both sides of it (g at one grid step against g
    at an eighth of it: 64 for a double zero, 8 for a simple one), a turning one otherwise.
    Contacts closer than the sampling step can be missed; raise ``samples`` for fine paths.

    Raises:
        InvalidParameterError: a bad arm, range, samples (an integer in [3, 1e7]) or touch,
            or a ``path`` that is not callable.
        InvalidInputError: ``path`` returns anything but finite points (N, 3) (the error names
            the first bad parameter, ``path(s=...)``).
    """
    check_arm(arm)
    if not callable(path):
        raise InvalidParameterError("path", path, "must be callable: s (N,) -> points (N, 3)")
    s_start = check_real(s_start, "s_start", minimum=-math.inf)
    s_end = check_real(s_end, "s_end", minimum=s_start)
    samples = check_integer(samples, "samples", 3, 10**7)
    touch = check_real(touch, "touch", minimum=0.0, allow_minimum=True)
    grid = np.linspace(s_start, s_end, samples)
    contacts = []
    for boundary in BOUNDARIES:
        if boundary == "inner" and arm.inner_reach == 0.0:
            continue  # d3 = d5: the inner boundary is the shoulder point itself

        def g(s: np.ndarray, boundary: str = boundary) -> np.ndarray:
            return boundary_function(arm, path_points(path, np.atleast_1d(s)), boundary)

        values = g(grid)
        side = np.where(values > touch, 1, np.where(values < -touch, -1, 0))
        contacts += _transversal_contacts(g, grid, side, boundary)
        contacts += _touching_contacts(g, grid, values, side, boundary, touch)
    return sorted(contacts, key=lambda contact: contact.s)


def _transversal_contacts(
    g: Callable[[np.ndarray], np.ndarray], grid: np.ndarray, side: np.ndarray, boundary: str
) -> list[BoundaryContact]:
    """The changes of ``side`` (+1/-1 of g on ``grid``, 0s skipped), each located by regula
    falsi."""
    off = np.flatnonzero(side)
    return [
        BoundaryContact(_transversal_root(g, grid[a], grid[b]), "transversal", boundary)
        for a, b in zip(off[:-1], off[1:], strict=True)
        if side[a] != side[b]
    ]


def _touch_candidates(values: np.ndarray, side: np.ndarray) -> list[tuple[int, int]]:
    """Grid index ranges (low, high) that may hold a touching contact: interior local minima of
    g, minima in the first or last grid interval, and runs of 0s."""
    minima = np.flatnonzero((values[1:-1] <= values[:-2]) & (values[1:-1] <= values[2:]))
    # A minimum inside a run of 0s (round-off along a flat contact) is that run's.
    candidates = [(int(i), int(i) + 2) for i in minima if side[i + 1] != 0]
    # A minimum in the first or last grid interval (a contact next to an end of the range).
    last = len(values) - 1
    candidates += [(0, 1)] if values[0] <= values[1] and side[0] != 0 else []
    candidates += [(last - 1, last)] if values[last] <= values[last - 1] and side[last] != 0 else []
    return candidates + _zero_runs(side)


def _touching_contacts(
    g: Callable[[np.ndarray], np.ndarray],
    grid: np.ndarray,
    values: np.ndarray,
    side: np.ndarray,
    boundary: str,
    touch: float,
) -> list[BoundaryContact]:
    """The tangent and turning contacts: candidates with +1 on both sides whose minimum
    (golden-section search) is within ``touch`` of 0, at least two grid steps apart."""
    spacing = grid[1] - grid[0]
    found: list[float] = []
    contacts = []
    for low, high in _touch_candidates(values, side):
        left = side[: low + 1][side[: low + 1] != 0]
        right = side[high:][side[high:] != 0]
        if (left.size and left[-1] < 0) or (right.size and right[0] < 0):
            continue  # next to a stretch outside the workspace: transversal contacts
        s = _golden_minimum(g, grid[low], grid[high])
        if abs(float(g(np.array([s]))[0])) <= touch and all(
            abs(s - other) > 2.0 * spacing for other in found
        ):
            found.append(s)
            kind = _touch_kind(g, s, spacing, grid[0], grid[-1])
            contacts.append(BoundaryContact(s, kind, boundary))
    return contacts


#: g(s0 + d) / g(s0 + d / 8) is 64 on a side where g grows quadratically (a tangent contact;
#: 4096 for a flat, 4th-order one) and 8 where it grows linearly (a corner); the split is the
#: geometric mean of 64 and 8.
_QUADRATIC_GROWTH = math.sqrt(64.0 * 8.0)

#: The growth test reads g where it is at least this (far above its ~1e-16 round-off, so that
#: neither round-off nor the contact's own location error, ~1e-8 in s at a double zero, can
#: decide it).
_GROWTH_LEVEL = 1e-8


def _touch_kind(
    g: Callable[[np.ndarray], np.ndarray], s: float, spacing: float, s_start: float, s_end: float
) -> str:
    """``"tangent"`` if g grows at least quadratically on both sides of its zero at s,
    ``"turning"`` if it grows linearly on one (a corner on the boundary, the path continuing
    inside), ``"transversal"`` if the contact ends the range and g grows linearly on its one
    side (the path arrives with a radial speed and stops there).

    On each side d starts at the grid step and doubles until g(s +- d) >= _GROWTH_LEVEL."""
    linear_sides, sides = 0, 0
    for side in (-1.0, 1.0):
        room = (s - s_start) if side < 0 else (s_end - s)
        distance = spacing
        while distance < room and float(g(np.array([s + side * distance]))[0]) < _GROWTH_LEVEL:
            distance *= 2.0
        if distance > room:
            continue  # the contact is (next to) an end of the range: judge the other side
        sides += 1
        g_far, g_near = (
            float(v) for v in g(np.array([s + side * distance, s + side * distance / 8]))
        )
        if g_near > 0.0 and g_far / g_near < _QUADRATIC_GROWTH:
            linear_sides += 1
    if linear_sides == 0:
        return "tangent"
    return "turning" if sides == 2 else "transversal"


def _zero_runs(side: np.ndarray) -> list[tuple[int, int]]:
    """(index before, index after) of each run of 0s in ``side`` (clipped to the ends)."""
    runs, start = [], None
    for i, value in enumerate(side):
        if value == 0 and start is None:
            start = i
        elif value != 0 and start is not None:
            runs.append((max(start - 1, 0), i))
            start = None
    if start is not None:
        runs.append((max(start - 1, 0), len(side) - 1))
    return runs


def _transversal_root(g: Callable[[np.ndarray], np.ndarray], low: float, high: float) -> float:
    """The zero of g between grid points of opposite signs, to a few units of the last bit."""

    def value(s: float) -> float:
        return float(g(np.array([s]))[0])

    width = 4.0 * np.finfo(float).eps * max(1.0, abs(low), abs(high))
    return bracket_root(value, low, high, value(low), value(high), width=width)


def _golden_minimum(g: Callable[[np.ndarray], np.ndarray], low: float, high: float) -> float:
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = low, high
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    gc, gd = float(g(np.array([c]))[0]), float(g(np.array([d]))[0])
    for _ in range(200):
        if b - a <= 4.0 * np.finfo(float).eps * max(1.0, abs(a), abs(b)):
            break
        if gc < gd:
            b, d, gd = d, c, gc
            c = b - ratio * (b - a)
            gc = float(g(np.array([c]))[0])
        else:
            a, c, gc = c, d, gd
            d = a + ratio * (b - a)
            gd = float(g(np.array([d]))[0])
    return 0.5 * (a + b)


class TangentFactor:
    """The path's own singular factor at a tangent contact (module docstring).

    Args:
        arm: The arm.
        path: The wrist path, parameters (N,) -> points (N, 3).
        contact: A tangent contact of ``path`` (:func:`find_boundary_contacts`).
        s4_sign: sigma: the sign of S4 for s > contact.s (the elbow branch after the contact).
        derivative: dp/ds, parameters (N,) -> (N, 3); central differences of ``path`` if None.
        band: Half-width (in s) of the interval around the contact where h' is interpolated
            from four accurate values outside it (there g is at round-off level); when None,
            the smallest with g >= 1e-6 at its edges (1e-8 or 1e-10 next to another contact).
        s_range: Where ``path`` is defined; the band is sought within it (default: anywhere).
    """

    def __init__(
        self,
        arm: SRSArm,
        path: WristPath,
        contact: BoundaryContact,
        s4_sign: int,
        *,
        derivative: WristPath | None = None,
        band: float | None = None,
        s_range: tuple[float, float] | None = None,
    ) -> None:
        check_arm(arm)
        if not callable(path):
            raise InvalidParameterError("path", path, "must be callable: s (N,) -> points (N, 3)")
        if not isinstance(contact, BoundaryContact) or contact.kind != "tangent":
            raise InvalidParameterError("contact", contact, "must be a tangent BoundaryContact")
        _check_sign(s4_sign)
        if derivative is not None and not callable(derivative):
            raise InvalidParameterError("derivative", derivative, "must be callable or None")
        if s_range is not None:
            try:
                low, high = s_range
            except (TypeError, ValueError):
                raise InvalidParameterError("s_range", s_range, "must be (low, high)") from None
            low = check_real(low, "s_range[0]", minimum=-math.inf)
            s_range = (low, check_real(high, "s_range[1]", minimum=low))
        if band is not None:
            band = check_real(band, "band", minimum=0.0)
        self.arm, self.path, self.contact, self.s4_sign = arm, path, contact, int(s4_sign)
        self._derivative = derivative
        self.s_range = (-math.inf, math.inf) if s_range is None else s_range
        if band is None:
            band, edge = self._band()
        else:
            edge = self.contact.s + band * np.array([-2.0, -1.0, 1.0, 2.0])
        self.band = check_real(band, "band", minimum=0.0)
        self._edge_nodes, self._edge_slopes = edge, self._root_slope_outside(edge)

    def _band(self) -> tuple[float, np.ndarray]:
        """(d, the four interpolation nodes): the smallest d with g >= 1e-6 (else 1e-8, 1e-10:
        a contact with another one close by) at s0 +- d and s0 +- 2 d, found by doubling from
        1e-9 and bisecting on g >= level, so any order of contact (g ~ c (s - s0)^2, or
        flatter). Within ``s_range`` only: a contact with room on one side only (an end of the
        range, or another contact) gets four nodes there (s0 + d, 2 d, 3 d, 4 d), and the path
        is never read outside the range."""
        g = self._boundary_value
        s0 = self.contact.s
        low_end, high_end = self.s_range
        rooms = {-1.0: min(0.5, s0 - low_end), 1.0: min(0.5, high_end - s0)}
        for level in (1e-6, 1e-8, 1e-10):
            distances = {}
            for side, room in rooms.items():
                low, high = 0.0, min(1e-9, room)
                while high < room and g(s0 + side * high) < level:
                    low, high = high, min(2.0 * high, room)
                excess = g(s0 + side * high) - level
                if excess < 0.0:
                    continue  # not within the room on this side
                distances[side] = high if excess == 0.0 else self._band_edge(side, level, low, high)
            if len(distances) == 2:
                band = max(distances.values())
                nodes = s0 + band * np.array([-2.0, -1.0, 1.0, 2.0])
            elif len(distances) == 1:  # an end of the range (or another contact) on one side
                ((side, band),) = distances.items()
                nodes = s0 + side * band * np.array([1.0, 2.0, 3.0, 4.0])
            else:
                continue
            if np.all((nodes >= low_end) & (nodes <= high_end)) and all(
                g(float(node)) > 0.0 for node in nodes
            ):
                return band, nodes
        raise InvalidParameterError(
            "contact",
            self.contact,
            "g does not grow to 1e-10 within 0.5 of s around it (a path this short or this "
            "flat cannot use its factor; PathFollower(..., path_factor=False) follows it with "
            "the SC scale)",
        )

    def _boundary_value(self, s: float) -> float:
        """g at the path's point s."""
        point = self.path(np.array([s]))
        return float(boundary_function(self.arm, point, self.contact.boundary)[0])

    def _band_edge(self, side: float, level: float, low: float, high: float) -> float:
        """The distance d in (low, high] from the contact, on ``side``, past which g reaches
        ``level`` (40 halvings of the bracket: to 1e-12 of d), given g < level at low and
        g > level at high."""

        def reached(distance: float) -> float:
            return -1.0 if self._boundary_value(self.contact.s + side * distance) < level else 1.0

        return bracket_root(reached, low, high, -1.0, 1.0, width=0.0, iterations=40, illinois=False)

    def _velocity(self, s: np.ndarray) -> np.ndarray:
        if self._derivative is not None:
            return np.asarray(self._derivative(s), dtype=float)
        step = 1e-6 * max(1.0, float(np.max(np.abs(s))))
        return (self.path(s + step) - self.path(s - step)) / (2.0 * step)

    def _root_slope_outside(
        self,
        s: np.ndarray,
        points: np.ndarray | None = None,
        velocities: np.ndarray | None = None,
    ) -> np.ndarray:
        """h'(s) = g'(s) / (2 h(s)) where g is well above round-off, (N,); the path's points
        and dp/ds at s are evaluated unless given."""
        arm, outer = self.arm, self.contact.boundary == "outer"
        relative = (self.path(s) if points is None else points) - arm.shoulder
        velocities = self._velocity(s) if velocities is None else velocities
        slope = 2.0 * np.sum(relative * velocities, axis=-1) / (arm.d_se * arm.d_ew)
        g_slope = -slope if outer else slope  # g' = -+ 2 (p - p_S) . p' / (d3 d5)
        g = boundary_function(arm, relative + arm.shoulder, self.contact.boundary)
        root = np.sign(s - self.contact.s) * np.sqrt(np.maximum(g, 0.0))
        return g_slope / (2.0 * root)

    def root_slope(
        self,
        s: np.ndarray,
        points: np.ndarray | None = None,
        velocities: np.ndarray | None = None,
    ) -> np.ndarray:
        """h'(s), (N,): from g' / (2 h) outside the band, a cubic through its values at +-band
        and +-2 band inside it. ``points`` and ``velocities`` (N, 3): the path and dp/ds at s,
        if the caller has them."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        inside = np.abs(s - self.contact.s) < self.band
        slope = np.empty_like(s)
        if np.any(~inside):
            given = points is not None and velocities is not None
            slope[~inside] = self._root_slope_outside(
                s[~inside],
                points[~inside] if given else None,  # type: ignore[index]
                velocities[~inside] if given else None,  # type: ignore[index]
            )
        if np.any(inside):
            nodes, values = self._edge_nodes, self._edge_slopes
            slope[inside] = _lagrange(nodes, values, s[inside])
        return slope

    def elbow_index(self, s: np.ndarray) -> np.ndarray:
        """S4 along the path, sigma h(s) sqrt((1 +- C4) / 2), (N,)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        points = self.path(s)
        g = boundary_function(self.arm, points, self.contact.boundary)
        root = np.sign(s - self.contact.s) * np.sqrt(np.maximum(g, 0.0))
        return self.s4_sign * root * self._half_cosine(points)

    def _half_cosine(self, points: np.ndarray) -> np.ndarray:
        """sqrt((1 + C4) / 2) = |cos(q4/2)| (outer) or sqrt((1 - C4) / 2) (inner)."""
        other = "inner" if self.contact.boundary == "outer" else "outer"  # 1 +- C4 = g_other / 2
        return np.sqrt(np.maximum(boundary_function(self.arm, points, other), 0.0) / 4.0)

    def radial_velocity_over_s4(
        self,
        s: np.ndarray,
        s_rate: float | np.ndarray,
        points: np.ndarray | None = None,
        velocities: np.ndarray | None = None,
    ) -> np.ndarray:
        """r-dot / S4 along the path at path speed ``s_rate`` (ds/dt), m/s, (N,): finite at
        the contact. The path-factor rule's ``radial_velocity_over_s4``. ``points`` and
        ``velocities`` (N, 3): the path and dp/ds at s, if the caller has them (saves their
        evaluation)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        arm = self.arm
        points = self.path(s) if points is None else np.reshape(points, (len(s), 3))
        if velocities is not None:
            velocities = np.reshape(velocities, (len(s), 3))
        r = np.linalg.norm(points - arm.shoulder, axis=-1)
        sign = -1.0 if self.contact.boundary == "outer" else 1.0
        product = arm.d_se * arm.d_ew
        return (
            sign
            * self.s4_sign
            * product
            * self.root_slope(s, points, velocities)
            * np.asarray(s_rate, dtype=float)
            / (r * self._half_cosine(points))
        )

    def compiled_form(self) -> dict[str, object]:
        """What :meth:`radial_velocity_over_s4_at` reads besides the arm, by name (the compiled
        follower's copy): the contact's s, whether it is on the outer boundary, the band, the
        band's interpolation nodes and slopes (4,), the sign of S4."""
        return {
            "contact": self.contact.s,
            "outer": self.contact.boundary == "outer",
            "band": self.band,
            "nodes": self._edge_nodes,
            "slopes": self._edge_slopes,
            "s4_sign": self.s4_sign,
        }

    def radial_velocity_over_s4_at(
        self, s: float, point: np.ndarray, velocity: np.ndarray, s_rate: float
    ) -> float:
        """:meth:`radial_velocity_over_s4` at one s, from the path's point (3,) and dp/ds (3,)
        there, in scalar arithmetic (a control loop calls it at every stage)."""
        arm = self.arm
        product = arm.d_se * arm.d_ew
        relative = point - arm.shoulder
        r2 = float(relative @ relative)
        outer_g = (arm.outer_reach**2 - r2) / product
        inner_g = (r2 - arm.inner_reach**2) / product
        outer = self.contact.boundary == "outer"
        g, other = (outer_g, inner_g) if outer else (inner_g, outer_g)
        offset = s - self.contact.s
        if abs(offset) < self.band:  # the band is tiny: the vector form's cubic is cheap enough
            slope = float(_lagrange(self._edge_nodes, self._edge_slopes, np.array([s]))[0])
        else:
            g_slope = 2.0 * float(relative @ velocity) / product * (-1.0 if outer else 1.0)
            slope = g_slope / (2.0 * math.copysign(math.sqrt(max(g, 0.0)), offset))
        half_cosine = math.sqrt(max(other, 0.0) / 4.0)
        sign = -1.0 if outer else 1.0
        return sign * self.s4_sign * product * slope * s_rate / (math.sqrt(r2) * half_cosine)


def _lagrange(nodes: np.ndarray, values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The polynomial through (nodes, values), evaluated at x."""
    total = np.zeros_like(x)
    for i, (node, value) in enumerate(zip(nodes, values, strict=True)):
        weight = np.ones_like(x)
        for j, other in enumerate(nodes):
            if j != i:
                weight *= (x - other) / (node - other)
        total += value * weight
    return total


@dataclass(frozen=True)
class TangentWindow:
    """Where the arm passes a tangent contact on the path's own factor: s_low < s < s_high
    around it (the path's |S4| is below the SC region's threshold there, and no other contact).

    The one way through a tangent contact: :class:`TangentWristPath` (a command for
    :func:`srsik.simulate`) is one window over its whole range, and :class:`srsik.PathFollower`
    switches to the path-factor rule inside each window of its path. Both take the radial
    wrist speed over S4 from :meth:`radial_velocity_over_s4` and the branch after the contact
    from :meth:`sign_after`.
    """

    contact: BoundaryContact
    s_low: float
    s_high: float
    factor: TangentFactor  # built with s4_sign = +1; the ratio is linear in the sign

    def contains(self, s: float) -> bool:
        """s strictly inside the window."""
        return self.s_low < s < self.s_high

    def sign_after(self, s: float, s4: float, branch: int) -> int:
        """sigma, the sign of S4 after the contact, for an arm at path parameter s with elbow
        index s4 (model S4) that follows ``branch`` (the model sign of S4) forwards: S4 keeps
        its sign on the side of the contact it is on, and at the contact itself the branch
        after it is the other one."""
        side = s - self.contact.s
        if side != 0.0 and s4 != 0.0:
            return (1 if side > 0.0 else -1) * (1 if s4 > 0.0 else -1)
        return -branch

    def radial_velocity_over_s4(
        self, sigma: int, s: float, point: np.ndarray, velocity: np.ndarray, s_rate: float
    ) -> float:
        """r-dot / S4 at s on the branch of sign ``sigma`` after the contact, from the wrist
        path's point (3,) and dp/ds (3,) there at path speed ``s_rate``, m/s (the path-factor
        rule's ``radial_velocity_over_s4``; :meth:`TangentFactor.radial_velocity_over_s4_at`)."""
        return sigma * self.factor.radial_velocity_over_s4_at(s, point, velocity, s_rate)


def tangent_windows(
    arm: SRSArm,
    path: WristPath,
    contacts: list[BoundaryContact],
    threshold: float,
    s_range: tuple[float, float],
    *,
    derivative: WristPath | None = None,
    samples: int = 4001,
) -> tuple[TangentWindow, ...]:
    """The window of each tangent contact among ``contacts`` (in path order) of ``path`` on
    ``s_range``: the grid interval around it where the path's |S4| = sqrt(g_out g_in) / 2 is
    below ``threshold``, one grid step wider on each side, cut halfway to the neighbouring
    contacts; a window that reaches an end of the range extends past it (open intervals).

    Raises:
        InvalidParameterError: a bad arm, ``path`` not callable, ``contacts`` not a sequence of
            BoundaryContact, ``threshold`` not in (0, 1], ``s_range`` not two finite increasing
            numbers, ``samples`` not an integer in [3, 1e7].
    """
    check_arm(arm)
    if not callable(path):
        raise InvalidParameterError("path", path, "must be callable: s (N,) -> points (N, 3)")
    if not isinstance(contacts, (list, tuple)) or not all(
        isinstance(c, BoundaryContact) for c in contacts
    ):
        raise InvalidParameterError("contacts", contacts, "must be a list of BoundaryContact")
    threshold = check_real(threshold, "threshold", minimum=0.0, maximum=1.0)
    if not (isinstance(s_range, tuple) and len(s_range) == 2):
        raise InvalidParameterError("s_range", s_range, "must be (s_start, s_end)")
    start = check_real(s_range[0], "s_range", minimum=-math.inf)
    check_real(s_range[1], "s_range", minimum=start)
    samples = check_integer(samples, "samples", 3, 10**7)
    grid = np.linspace(s_range[0], s_range[1], samples)
    points = path_points(path, grid)
    g_out = np.maximum(boundary_function(arm, points, "outer"), 0.0)
    g_in = np.maximum(boundary_function(arm, points, "inner"), 0.0)
    inside = np.sqrt(g_out * g_in) / 2.0 < threshold
    windows = []
    for k, contact in enumerate(contacts):
        if contact.kind != "tangent":
            continue
        center = int(np.clip(np.searchsorted(grid, contact.s), 0, samples - 1))
        low, high = center, center
        while low > 0 and inside[low - 1]:
            low -= 1
        while high < samples - 1 and inside[high + 1]:
            high += 1
        s_low = grid[low - 1] if low > 0 else -math.inf
        s_high = grid[high + 1] if high < samples - 1 else math.inf
        if k > 0:
            s_low = max(s_low, 0.5 * (contacts[k - 1].s + contact.s))
        if k + 1 < len(contacts):
            s_high = min(s_high, 0.5 * (contacts[k + 1].s + contact.s))
        factor = TangentFactor(arm, path, contact, 1, derivative=derivative, s_range=s_range)
        windows.append(TangentWindow(contact, float(s_low), float(s_high), factor))
    return tuple(windows)


class TangentWristPath:
    """A wrist path through one tangent contact, as a command for the path-factor rule.

    The generalisation of :class:`srsik.CircularWristPath` to any path: ``path(s)`` is run from
    ``s_start`` to ``s_end`` at constant speed in ``duration`` seconds, and
    ``command(t, q)`` returns the wrist velocity with the path's own factor
    (:class:`TangentFactor`), so that :class:`srsik.PositioningSolver` with
    ``rule="path_factor"`` follows it through S4 = 0 at full speed.

    Args:
        arm: The arm.
        path, derivative: The wrist path and dp/ds, parameters (N,) -> (N, 3), world frame.
        s_start, s_end: The path's parameter range; it must contain exactly one contact with
            a boundary, a tangent one.
        duration: Seconds from s_start to s_end.
        s4_sign: The sign of S4 after the contact (the branch the arm moves onto); before it
            S4 has the other sign (:meth:`start` puts the arm there).
        samples: Samples of the contact search (:func:`find_boundary_contacts`).

    Raises:
        InvalidParameterError: a range without exactly one contact, or with a transversal one.
    """

    def __init__(
        self,
        arm: SRSArm,
        path: WristPath,
        derivative: WristPath,
        s_start: float,
        s_end: float,
        duration: float,
        s4_sign: int = -1,
        *,
        samples: int = 4001,
    ) -> None:
        _check_sign(s4_sign)
        if not callable(derivative):
            raise InvalidParameterError("derivative", derivative, "must be callable")
        contacts = find_boundary_contacts(arm, path, s_start, s_end, samples=samples)
        if len(contacts) != 1 or contacts[0].kind != "tangent":
            raise InvalidParameterError(
                "path",
                path,
                f"needs exactly one tangent contact on [s_start, s_end], has {contacts}",
            )
        self.arm, self.path, self.derivative = arm, path, derivative
        self.s_start, self.s_end = float(s_start), float(s_end)
        self.duration = check_real(duration, "duration", minimum=0.0)
        self.s_rate = (self.s_end - self.s_start) / self.duration
        self.contact, self.s4_sign = contacts[0], int(s4_sign)
        # The whole range is one tangent window (the follower's mechanism, module docstring).
        factor = TangentFactor(arm, path, self.contact, 1, derivative=derivative)
        self.window = TangentWindow(self.contact, -math.inf, math.inf, factor)

    @cached_property
    def factor(self) -> TangentFactor:
        """The path's factor with sigma = s4_sign (for plots of S4 and the ratio along it)."""
        return TangentFactor(
            self.arm, self.path, self.contact, self.s4_sign, derivative=self.derivative
        )

    def s(self, t: float) -> float:
        """Path parameter at time t (s), held at the ends outside [0, duration]."""
        fraction = min(max(t / self.duration, 0.0), 1.0)
        return self.s_start + fraction * (self.s_end - self.s_start)

    def start(self) -> np.ndarray:
        """Robot joints 1-4 (4,) with the wrist at path(s_start), on the branch before the
        contact (S4 of sign -s4_sign), q3 = 0."""
        point = self.path(np.array([self.s_start]))[0]
        branch = -self.s4_sign * self.arm.joint_signs[3]  # S4's sign -> the branch
        return self.arm.wrist_position_ik(point, elbow_sign=branch)

    def __call__(self, t: float, q: np.ndarray) -> CommandSample:
        """The wrist velocity and its radial factor at time t (zero outside [0, duration])."""
        if not 0.0 <= t <= self.duration:
            return CommandSample(np.zeros(3), 0.0)
        s = self.s(t)
        point, tangent = self.path(np.array([s]))[0], self.derivative(np.array([s]))[0]
        ratio = self.window.radial_velocity_over_s4(self.s4_sign, s, point, tangent, self.s_rate)
        return CommandSample(tangent * self.s_rate, ratio)
