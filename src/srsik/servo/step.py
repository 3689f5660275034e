"""The result of one servo cycle: :class:`ServoStep`."""

from __future__ import annotations

import numpy as np

from srsik._kernels import servo_layout as L
from srsik.servo.status import ServoStatus

_STATUS = {flag_value: ServoStatus(flag_value) for flag_value in range(128)}


class ServoStep:
    """One :meth:`srsik.Servo.step` (read-only; backed by the cycle's result array).

    Attributes:
        qdot: Joint rates to command this cycle, (7,), rad/s (robot convention).
        q_next: The joint angles one period later, q + dt qdot, (7,), rad: the position
            command for the next cycle.
        scale: Achieved over commanded twist, the one factor along the exact direction
            (solver scale b and kappa, hold factor, time scaling); 0 while the servo brakes
            the previous motion (``DECELERATING`` to a stop, ``REDIRECTING``).
        status: :class:`ServoStatus` flags of what limited or stopped the motion.
        limiting_joint: The joint (0-based) whose bound set the motion, or None.
        abs_s4: |sin q4|, the elbow index (0 at full extension).
        wrist_distance: Shoulder-wrist distance r, metres.
        hold_distance: r_hold - r, metres: how far the wrist centre is from the hold margin
            (negative past it).
        time_scale: lambda, the acceleration time scaling (mu, the brake factor, while
            braking).
        hold: The hold factor h in [0, 1] (1 without the hold rule or for inward commands).
        twist: The TCP twist [v; omega] (6,), world frame, the cycle followed (the command
            converted from its frame and reference point, after the filter; zeros when no
            motion was wanted): J(q) qdot = scale * twist.
    """

    __slots__ = ("_out", "_twist")

    def __init__(self, out: np.ndarray, twist: np.ndarray) -> None:
        out.flags.writeable = False
        self._out, self._twist = out, twist

    def __repr__(self) -> str:
        return (
            f"ServoStep(scale={self.scale:.6g}, status={self.status!r}, "
            f"limiting_joint={self.limiting_joint}, abs_s4={self.abs_s4:.4g})"
        )

    @property
    def qdot(self) -> np.ndarray:
        return self._out[L.QDOT : L.QDOT + 7]

    @property
    def q_next(self) -> np.ndarray:
        return self._out[L.Q_NEXT : L.Q_NEXT + 7]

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
