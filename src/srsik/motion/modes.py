"""The path follower's boundary behaviour: its modes, the three policies, the state machine.

The follower (:class:`srsik.PathFollower`) is in one :class:`Phase` between two samples:

* ``FORWARD``: the SC rule, s runs forwards along the path (b > 0);
* ``REFLECTED``: the SC rule after b turned negative, s runs back (the paper's reflection);
* ``TANGENT``: inside a tangent window (:class:`srsik.paths.boundary.TangentWindow`), the
  path-factor rule at full speed through S4 = 0;
* ``HELD``: stopped at the boundary (final).

:class:`ModeMachine` makes the transitions at a sample (or at a located elbow crossing
inside a step): into and out of tangent windows, and at a degenerate contact, where b
reaches 0 outside a window, what the ``at_boundary`` policy says (:class:`Reflect`,
:class:`Hold`, :class:`Pass`; one :class:`BoundaryPolicy` protocol).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from srsik.paths.boundary import BoundaryContact, TangentWindow


class Phase(enum.Enum):
    """What the follower does between two samples (module docstring)."""

    FORWARD = "forward"
    REFLECTED = "reflected"
    TANGENT = "tangent"
    HELD = "held"


@dataclass(frozen=True)
class FollowEvent:
    """Something the follower did at the boundary, at ``time`` (s) and path parameter ``s``.

    ``kind``: ``"tangent"`` (entered a tangent window: path factor, full speed),
    ``"tangent_done"`` (left it, now on elbow branch ``branch``), ``"reflect"`` (b turned
    negative: s runs back, or turned positive again: forwards), ``"hold"`` (stopped at the
    boundary), ``"pass"`` (crossed a turning contact onto elbow branch ``branch``).
    ``contact``: the contact's s, if one is involved.
    """

    time: float
    s: float
    kind: str
    branch: int
    contact: float | None = None


@dataclass
class FollowMode:
    """The follower's discrete state, fixed during an integration step."""

    branch: int  # model sign of S4 on the branch the path runs forward on
    phase: Phase = Phase.FORWARD
    window: TangentWindow | None = None  # the window while TANGENT
    sigma: int = 1  # sign of S4 after the window's contact (TangentWindow.sign_after)
    direction: int = 1  # +1 forward, -1 backward along s inside a window
    passed: set[float] = field(default_factory=set)  # turning contacts already resolved
    ends: bool = True  # stop at the path's ends (off inside the sub-step that reaches one)
    segment: int | None = None  # a CompositePath's segment the step reads (continued past it)

    @property
    def held(self) -> bool:
        return self.phase is Phase.HELD


@dataclass(frozen=True)
class Transition:
    """What a policy does where b reaches 0 outside a window: an event ``kind`` and the phase
    after it; ``crossing``: the turning contact the arm crosses ("pass")."""

    kind: str
    phase: Phase
    crossing: float | None = None


@runtime_checkable
class BoundaryPolicy(Protocol):
    """What the follower does where b reaches 0 (or turns negative) outside a tangent window."""

    name: str

    def at_boundary(self, turning: float | None, b: float) -> Transition | None:
        """The transition at scale b <= 0; ``turning``: the turning contact there, if any.
        None: carry on in the present phase."""
        ...


class Reflect:
    """The paper: b turns negative and s runs back along the path."""

    name = "reflect"

    def at_boundary(self, turning: float | None, b: float) -> Transition | None:
        return Transition("reflect", Phase.REFLECTED) if b < 0.0 else None


class Hold:
    """Stop where b reaches 0, with zero joint rates, and report it."""

    name = "hold"

    def at_boundary(self, turning: float | None, b: float) -> Transition | None:
        return Transition("hold", Phase.HELD)


class Pass:
    """At a turning contact cross onto the other elbow branch and continue forwards; at a
    transversal one, where no path continues, hold."""

    name = "pass"

    def at_boundary(self, turning: float | None, b: float) -> Transition | None:
        if turning is None:
            return Transition("hold", Phase.HELD)
        return Transition("pass", Phase.FORWARD, turning)


#: The ``at_boundary`` policies by name.
BOUNDARY_POLICIES: dict[str, Callable[[], BoundaryPolicy]] = {
    "reflect": Reflect,
    "hold": Hold,
    "pass": Pass,
}


class ModeMachine:
    """The follower's transitions (module docstring).

    Args:
        policy: What to do at a degenerate contact.
        windows: The path's tangent windows, in path order.
        contacts: All the path's contacts (the events name the nearest degenerate one).
        turning: The turning contacts' s, sorted.
        pass_tolerance: A b sign change within this distance (in s) of a turning contact is
            that contact.
        hand_over: Called with the model sign of the branch the SC rule follows forwards
            after a passage (a window left, a turning contact passed).
    """

    def __init__(
        self,
        policy: BoundaryPolicy,
        windows: Sequence[TangentWindow],
        contacts: Sequence[BoundaryContact],
        turning: Sequence[float],
        pass_tolerance: float,
        hand_over: Callable[[int], None],
    ) -> None:
        self.policy, self.windows, self.turning = policy, tuple(windows), tuple(turning)
        self.degenerate = [c.s for c in contacts if c.kind != "tangent"]
        self.pass_tolerance, self.hand_over = pass_tolerance, hand_over

    def update(
        self, mode: FollowMode, s4: float, s: float, b: float, t: float, events: list[FollowEvent]
    ) -> tuple[float, bool]:
        """The transition at a sample at time t, path parameter s, model S4 = s4, scale b.

        Returns (s, changed): s may snap onto a turning contact that "pass" crosses; changed:
        the mode changed, so the rates there must be evaluated again."""
        if mode.phase is Phase.TANGENT:
            return self._in_window(mode, s4, s, t, events)
        for window in self.windows:
            if window.contains(s):
                self._enter(mode, window, s, s4, -1 if b < 0.0 else 1, t, events)
                return s, True
        if b > 0.0:
            if mode.phase is Phase.REFLECTED:  # a reflected motion turns forwards again
                events.append(FollowEvent(t, s, "reflect", mode.branch, self.nearest(s)))
            mode.phase = Phase.FORWARD
            return s, False
        if mode.phase is Phase.REFLECTED:
            return s, False  # still running back after a reflection
        transition = self.policy.at_boundary(self._turning_at(mode, s), b)
        return self._apply(mode, transition, s, t, events)

    def _turning_at(self, mode: FollowMode, s: float) -> float | None:
        """The unresolved turning contact within pass_tolerance of s, now resolved."""
        near = [c for c in self.turning if c not in mode.passed]
        near = [c for c in near if abs(c - s) <= self.pass_tolerance]
        if not near:
            return None
        mode.passed.add(near[0])  # the corner is resolved: no more waiting there
        return near[0]

    def _apply(
        self,
        mode: FollowMode,
        transition: Transition | None,
        s: float,
        t: float,
        events: list[FollowEvent],
    ) -> tuple[float, bool]:
        if transition is None:
            return s, False
        mode.phase = transition.phase
        if transition.crossing is not None:  # onto the other elbow branch, forwards
            contact = transition.crossing
            mode.branch = -mode.branch
            self.hand_over(mode.branch)
            # Just past the corner, so that the path's outgoing tangent is used (1e-9 of s:
            # the contact is located to round-off, the step is far below any tracking error).
            s_after = contact + 1e-9 * max(1.0, abs(contact))
            events.append(FollowEvent(t, s_after, transition.kind, mode.branch, contact))
            return s_after, True
        events.append(FollowEvent(t, s, transition.kind, mode.branch, self.nearest(s)))
        return s, transition.phase is Phase.HELD

    def _in_window(
        self, mode: FollowMode, s4: float, s: float, t: float, events: list[FollowEvent]
    ) -> tuple[float, bool]:
        """Inside a window: leave it once s is outside (the SC rule takes over on the branch
        the arm now runs on), straight into the next window if two meet."""
        window = mode.window
        assert window is not None
        if window.contains(s):
            return s, False
        mode.window = None
        mode.branch = mode.direction * (1 if s4 >= 0.0 else -1)
        self.hand_over(mode.branch)  # the window passed the boundary
        mode.phase = Phase.FORWARD if mode.direction > 0 else Phase.REFLECTED
        events.append(FollowEvent(t, s, "tangent_done", mode.branch, window.contact.s))
        for other in self.windows:
            if other is not window and other.s_low <= s <= other.s_high:
                self._enter(mode, other, s, s4, mode.direction, t, events)
        return s, True

    @staticmethod
    def _enter(
        mode: FollowMode,
        window: TangentWindow,
        s: float,
        s4: float,
        direction: int,
        t: float,
        events: list[FollowEvent],
    ) -> None:
        """Switch to the path factor of ``window``, moving in ``direction`` along s."""
        mode.phase, mode.window, mode.direction = Phase.TANGENT, window, direction
        mode.sigma = window.sign_after(s, s4, mode.branch)
        events.append(FollowEvent(t, s, "tangent", mode.branch, window.contact.s))

    def nearest(self, s: float) -> float | None:
        """The degenerate contact nearest s, or None."""
        degenerate = self.degenerate
        return min(degenerate, key=lambda c: abs(c - s)) if degenerate else None
