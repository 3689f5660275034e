"""The one integrator of :func:`srsik.simulate` and :class:`srsik.PathFollower`.

A state x is a 1-D float array (simulate: the joint angles q; the follower: [q, s], the joint
angles and the path parameter) and ``rates(t, x)`` its time derivative. :func:`rk4_step` and
:func:`euler_step` advance it by a fixed step. :func:`located_step` is an RK4 step split where
the motion changes character inside it: where the *signature* of the rates (the joint limits'
active set, :func:`srsik.motion.events.limit_signature`) changes, the rates have a kink or a
jump and RK4 across it is only first or second order. The sub-step length at which it changes
is located with the library's root finder (:func:`srsik.method.roots.bracket_root`, on a
two-valued function), the state is taken just past it, and RK4 restarts there with fresh rates
for the rest of the step. The follower splits its steps at its own events (a path's end or
joint, the elbow crossing S4 = 0) with the same root finder on the sub-step length.

Where the rates point into a switching surface from both sides (the exact motion slides along
it) no split restores the order; there RK4's stages straddle the surface and its samples settle
next to it, and each step makes at most ``MAX_LIMIT_SPLITS`` splits.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from srsik.method.roots import bracket_root
from srsik.motion.events import LIMIT_EVENT_WIDTH, MAX_LIMIT_SPLITS

#: rates(t, x) -> dx/dt, both (n,).
Rates = Callable[[float, np.ndarray], np.ndarray]


def rk4_step(rates: Rates, t: float, x: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
    """Classic fourth-order Runge-Kutta from (t, x) over h, given k1 = rates(t, x)."""
    k2 = rates(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = rates(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = rates(t + h, x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(x: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
    """Explicit Euler over h, given k1 = rates(t, x)."""
    return x + h * k1


@dataclass(frozen=True, eq=False)
class Point:
    """A state at which the rates were evaluated.

    Attributes:
        time: s (for an autonomous system, from the start of the step).
        x: The state (n,).
        rates: dx/dt there (n,).
        signature: What a change of marks an event (e.g. the joint limits' active set).
        payload: What the caller keeps from the evaluation (a solution, a command).
    """

    time: float
    x: np.ndarray
    rates: np.ndarray
    signature: Hashable
    payload: Any = None


class EventSystem(Protocol):
    """What :func:`located_step` asks of the system it integrates."""

    def advance(self, point: Point, length: float) -> np.ndarray:
        """The state ``length`` after ``point`` (an RK4 step from it with its rates)."""
        ...

    def evaluate(self, time: float, x: np.ndarray) -> Point:
        """The rates and signature at the end of a step (the next sample's)."""
        ...

    def probe(self, time: float, x: np.ndarray) -> Point:
        """The rates and signature at a trial point inside a step (may check and raise)."""
        ...


def located_step(
    system: EventSystem,
    start: Point,
    h: float,
    end_time: float,
    *,
    end: np.ndarray | None = None,
) -> tuple[Point, int]:
    """One RK4 step of length h from ``start``, split where the signature changes (module
    docstring); ``end``: the plain step's end state, if already computed. Returns the point at
    the step's end (evaluated at ``end_time``) and the number of splits made."""
    width = LIMIT_EVENT_WIDTH * h
    point, splits = start, 0
    x_end = system.advance(point, h) if end is None else end
    for _ in range(MAX_LIMIT_SPLITS):
        after = system.evaluate(end_time, x_end)
        if after.signature == point.signature:
            return after, splits
        found = locate_change(system, point, h - (point.time - start.time), width)
        if found is None:  # the change is at the step's very end: the next step's start
            return after, splits
        point, splits = found, splits + 1
        remaining = h - (point.time - start.time)
        x_end = system.advance(point, remaining)
        if remaining <= width:
            break
    # Too many changes in one step (or the last one at its end): the step finishes plainly.
    return system.evaluate(end_time, x_end), splits


def locate_change(system: EventSystem, point: Point, length: float, width: float) -> Point | None:
    """The point a sub-step length in (0, length) after ``point`` just past which (within
    ``width``) the signature first differs from ``point``'s; None if that is within ``width``
    of ``length`` itself."""
    tried: dict[float, Point] = {}

    def changed(sub: float) -> float:
        found = system.probe(point.time + sub, system.advance(point, sub))
        tried[sub] = found
        return 1.0 if found.signature == point.signature else -1.0

    sub = bracket_root(changed, 0.0, length, 1.0, -1.0, width=width)
    return tried.get(sub)
