"""One servo cycle after the solve, the numpy reference of
``srsik._kernels.servo_kernels.servo_cycle``: the hold rule, the time scaling, the braking,
the Euler step and the status, written into the flat result array of
``srsik._kernels.servo_layout``."""

from __future__ import annotations

import math

import numpy as np

from srsik._kernels import servo_layout as L
from srsik.motion.integrator import euler_step
from srsik.servo.boundary import elbow_geometry, hold_factor, radial_speed, tangential
from srsik.servo.timescale import (
    acceleration_interval,
    brake_factor,
    braking_cap,
    braking_rate,
    braking_speed,
    velocity_cap,
)


def servo_cycle(
    q: np.ndarray,
    u: np.ndarray,
    solver_scale: float,
    stop: bool,
    previous: np.ndarray,
    p: np.ndarray,
    out: np.ndarray,
    twist: np.ndarray,
    slide: float,
) -> None:
    """Fill ``out`` (OUTPUT_SIZE,) for robot angles q (7,), the solver's rates u (7,) for the
    TCP twist ``twist`` ((6,), world) with its scale, ``stop`` (no motion wanted) and the
    previous rates (7,), which it then sets to this cycle's.

    ``slide``: -1, the cycle may ask for a slide (``out[SLIDE]`` = -1: it then returns before
    any motion, ``previous`` untouched, for :class:`srsik.Servo` to solve the cut command);
    0, the exact hold; f > 0, u are the rates of the slid twist, moved at f times them."""
    dt = p[L.DT]
    r, s4 = elbow_geometry(p[L.D_SE], p[L.D_EW], p[L.SIGN4] * q[3] + p[L.OFFSET4])
    distance = p[L.R_HOLD] - r
    out[L.ABS_S4], out[L.WRIST_DISTANCE], out[L.HOLD_DISTANCE] = abs(s4), r, distance
    factor = slide if slide > 0.0 else 1.0
    bound = abs(solver_scale) * factor * _wrist_speed_bound(twist, p[L.WRIST_LEVER])
    radial = factor * radial_speed(p[L.D_SE], p[L.D_EW], r, s4, p[L.SIGN4] * u[3])
    radial = tangential(radial, bound, L.ROUND_OFF)
    flags, joint, h = 0, -1, 1.0
    out[L.RADIAL], out[L.SLIDE], out[L.DIRECTIONAL_ERROR] = radial, 0.0, 0.0
    if p[L.HOLD_ON] != 0.0 and not stop:
        h = hold_factor(distance, radial, p[L.HOLD_GAIN])
        if slide < 0.0 and _asks_slide(radial, bound, solver_scale, distance, h, p):
            out[L.SLIDE] = -1.0
            return
        if slide > 0.0:
            flags |= L.ELBOW_SLIDE
            out[L.SLIDE] = slide
        if h * factor < 1.0 - L.HOLD_FLAG_TOLERANCE:
            flags |= L.ELBOW_HOLD
    if not stop and abs(solver_scale) < 1.0 - L.SCALED_TOLERANCE:
        flags |= L.SOLVER_SCALED
    target = np.zeros(7) if stop else (h * factor) * u
    accelerations = p[L.ACCELERATIONS : L.ACCELERATIONS + 7]
    lam, scale, braking = 0.0, 0.0, True
    if np.any(target != 0.0):
        lam, more, joint, braking = _time_scale(q, target, previous, radial * h, r, p)
        flags |= more
        scale = 0.0 if braking else solver_scale * factor * h * lam
    if braking:
        lam = brake_factor(previous, accelerations * dt)
        qdot = lam * previous
        if np.any(previous != 0.0):
            flags |= L.REDIRECTING if np.any(target != 0.0) else L.DECELERATING
    else:
        qdot = lam * target
    flags, joint = _bound_flags(q, u, qdot, p, flags, joint)
    out[L.QDOT : L.QDOT + 7] = qdot
    out[L.Q_NEXT : L.Q_NEXT + 7] = euler_step(q, dt, qdot)
    out[L.SCALE], out[L.STATUS], out[L.LIMITING_JOINT] = scale, flags, joint
    out[L.TIME_SCALE], out[L.HOLD] = lam, h * factor
    previous[:] = qdot


def _wrist_speed_bound(twist: np.ndarray, lever: float) -> float:
    """|v| + lever |omega| >= |v_w| (m/s), the wrist centre's speed for the TCP twist."""
    v = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
    w = math.sqrt(twist[3] * twist[3] + twist[4] * twist[4] + twist[5] * twist[5])
    return v + lever * w


def _asks_slide(
    radial: float, bound: float, solver_scale: float, distance: float, hold: float, p: np.ndarray
) -> bool:
    """Whether the motion may lie in the slide band at the hold: the band is on, the solver
    moves along the command, |radial| / bound (a lower bound of |c|) is at most sin(2 angle),
    and the hold acts (outwards) or the wrist is within sin(2 angle) bound / gain of the hold
    (inwards)."""
    sin2 = p[L.SLIDE_SIN2]
    if sin2 <= 0.0 or solver_scale <= 0.0 or abs(radial) > sin2 * bound:
        return False
    if radial > 0.0:
        return hold < 1.0
    return radial < 0.0 and distance * p[L.HOLD_GAIN] < sin2 * bound


def _time_scale(
    q: np.ndarray,
    target: np.ndarray,
    previous: np.ndarray,
    radial: float,
    r: float,
    p: np.ndarray,
) -> tuple[float, int, int, bool]:
    """(lambda, flags, limiting joint, braking): the largest lambda inside the acceleration
    interval and the caps (1, velocity, braking distance to the limits and, from the
    shoulder-wrist distance r (m), to the hold);
    failing that the smallest the acceleration allows if it is within the safety caps
    (velocity, braking distance); failing that, braking (True)."""
    dt = p[L.DT]
    accelerations = p[L.ACCELERATIONS : L.ACCELERATIONS + 7]
    low, high, accelerating_joint = acceleration_interval(target, previous, accelerations * dt)
    rho = braking_rate(target, accelerations)
    lower, upper = p[L.BRAKE_LOWER : L.BRAKE_LOWER + 7], p[L.BRAKE_UPPER : L.BRAKE_UPPER + 7]
    position, position_joint = braking_cap(target, q, lower, upper, rho, dt)
    speed, speed_joint = velocity_cap(target, p[L.SPEEDS : L.SPEEDS + 7])
    hold = math.inf
    if p[L.HOLD_ON] != 0.0 and radial > 0.0:
        hold = braking_speed(p[L.R_HOLD] - r, rho * radial, dt) / radial
    cap, flags, joint = 1.0, 0, -1
    for value, flag, index in (
        (speed, L.VELOCITY_LIMITED, speed_joint),
        (position, L.POSITION_LIMITED, position_joint),
        (hold, L.ELBOW_HOLD, -1),
    ):
        if value < cap:
            cap, flags, joint = value, flag, index
    if low <= min(high, cap):
        if high < cap:
            return high, L.ACCELERATING, accelerating_joint, False
        return cap, flags, joint, False
    if low <= high and low <= min(speed, position):
        return low, L.DECELERATING, -1, False
    return 0.0, 0, -1, True


def _bound_flags(
    q: np.ndarray, u: np.ndarray, qdot: np.ndarray, p: np.ndarray, flags: int, joint: int
) -> tuple[int, int]:
    """Add VELOCITY_LIMITED where a rate is at its speed bound and POSITION_LIMITED where the
    solver's approach rate (position_gain times the distance) bounds a joint moving towards a
    limit; the first such joint is the limiting one when none is yet."""
    gain = p[L.POSITION_GAIN]
    for i in range(7):
        rate = float(qdot[i])
        if rate == 0.0:
            continue
        if abs(rate) >= (1.0 - L.AT_BOUND) * p[L.SPEEDS + i]:
            flags |= L.VELOCITY_LIMITED
            joint = i if joint < 0 else joint
        limit = p[L.UPPER + i] - q[i] if rate > 0.0 else q[i] - p[L.LOWER + i]
        if gain > 0.0 and math.isfinite(limit) and abs(u[i]) >= (1.0 - L.AT_BOUND) * gain * limit:
            flags |= L.POSITION_LIMITED
            joint = i if joint < 0 else joint
    return flags, joint
