"""The result of one servo cycle: :class:`ServoStep`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from srsik._kernels import servo_layout as L
from srsik.servo.status import ServoStatus

_WORDS = range(2 * max(flag.value for flag in ServoStatus))  # every status word
_STATUS = {word: ServoStatus(word) for word in _WORDS}


class ServoStep:
    """One :meth:`srsik.Servo.step` (read-only; backed by the cycle's result array).

    Attributes:
        qdot: Joint rates to command this cycle, (7,), rad/s (robot convention).
        q_next: The joint angles one period later, q + dt qdot, (7,), rad: the position
            command for the next cycle.
        scale: Achieved over commanded twist, the one factor along the direction (solver
            scale b and kappa, hold factor, time scaling); 0 while the servo brakes the
            previous motion (``DECELERATING`` to a stop, ``REDIRECTING``) and at rest.
        status: :class:`ServoStatus` flags of what limited or stopped the motion.
        limiting_joint: The joint (0-based) whose bound set the motion, or None.
        abs_s4: |sin q4|, the elbow index (0 at full extension).
        wrist_distance: Shoulder-wrist distance r, metres.
        hold_distance: r_hold - r, metres: how far the wrist centre is from the hold margin
            (negative past it).
        time_scale: lambda, the acceleration time scaling (mu, the brake factor, while
            braking).
        hold: The hold factor h in [0, 1] (1 without the hold rule or for inward commands;
            in a slide, the fade times the hold check of the slid twist).
        twist: The TCP twist [v; omega] (6,), world frame, the cycle followed (the command
            converted from its frame and reference point, after the filter; in a slide
            (``ELBOW_SLIDE``) with its outward wrist component cut; zeros when no motion was
            wanted): J(q) qdot = scale * twist, unless ``SOLVER_INEXACT`` is set (the
            identity is then the solver's to keep, and it does not: a DLS solver's damping).
        directional_error: rad, the angle between the motion and the commanded TCP twist
            (world frame, after the filter), both as 6-vectors [v; omega] (for a command
            with rotation it mixes m/s and rad/s): in a slide the angle between :attr:`twist`
            and the command (at most about 2 * ``hold_slide_angle`` for a command without
            rotation); with ``SOLVER_INEXACT`` the angle between J(q) qdot and the command,
            measured from the solution on first access (a numpy Jacobian, about 50 us);
            0 otherwise. While the servo brakes (scale 0) the
            motion follows the previous rates, not :attr:`twist`, and it is 0.
    """

    __slots__ = ("_out", "_twist", "_inexact")

    def __init__(
        self, out: np.ndarray, twist: np.ndarray, inexact: tuple[Any, np.ndarray] | None = None
    ) -> None:
        self._out, self._twist = out, twist  # out is the servo's no more
        self._inexact = inexact  # (the solution, the commanded TCP twist) of SOLVER_INEXACT

    def _view(self, start: int) -> np.ndarray:
        view = self._out[start : start + 7]
        view.flags.writeable = False
        return view

    def __repr__(self) -> str:
        return (
            f"ServoStep(scale={self.scale:.6g}, status={self.status!r}, "
            f"limiting_joint={self.limiting_joint}, abs_s4={self.abs_s4:.4g})"
        )

    @property
    def qdot(self) -> np.ndarray:
        return self._view(L.QDOT)

    @property
    def q_next(self) -> np.ndarray:
        return self._view(L.Q_NEXT)

    @property
    def twist(self) -> np.ndarray:
        twist = self._twist
        if twist.flags.writeable:
            twist = twist.copy()
            twist.flags.writeable = False
            self._twist = twist
        return twist

    @property
    def scale(self) -> float:
        return float(self._out[L.SCALE])

    @property
    def status(self) -> ServoStatus:
        return _STATUS[int(self._out[L.STATUS])]

    @property
    def limiting_joint(self) -> int | None:
        joint = int(self._out[L.LIMITING_JOINT])
        return None if joint < 0 else joint

    @property
    def abs_s4(self) -> float:
        return float(self._out[L.ABS_S4])

    @property
    def wrist_distance(self) -> float:
        return float(self._out[L.WRIST_DISTANCE])

    @property
    def hold_distance(self) -> float:
        return float(self._out[L.HOLD_DISTANCE])

    @property
    def time_scale(self) -> float:
        return float(self._out[L.TIME_SCALE])

    @property
    def hold(self) -> float:
        return float(self._out[L.HOLD])

    @property
    def directional_error(self) -> float:
        if self._inexact is not None:  # measured on first access: J(q) u, numpy, ~50 us
            solution, commanded = self._inexact
            self._out[L.DIRECTIONAL_ERROR] = measured_angle(solution.achieved, commanded)
            self._inexact = None
        return float(self._out[L.DIRECTIONAL_ERROR])


def measured_angle(achieved: np.ndarray, commanded: np.ndarray) -> float:
    """The angle (rad) between the achieved and the commanded twist (6,) as 6-vectors; pi
    where the achieved one is negligible (below 1e-9 of the command)."""
    size, reference = math.sqrt(achieved.dot(achieved)), math.sqrt(commanded.dot(commanded))
    if size <= 1e-9 * reference:
        return math.pi
    a, b = achieved / size, commanded / reference
    d, s = a - b, a + b
    return 2.0 * math.atan2(math.sqrt(d.dot(d)), math.sqrt(s.dot(s)))
