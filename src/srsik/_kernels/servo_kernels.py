"""Compiled (numba) twin of the servo cycle: :func:`servo_cycle`, the twin of
``srsik.servo.cycle.servo_cycle`` (the hold rule, the time scaling with its acceleration
interval, velocity and braking-distance caps, the brake, the Euler step (inline, the twin of
``srsik.motion.integrator.euler_step``) and the status), with
its stages twins of ``srsik.servo.boundary`` and ``srsik.servo.timescale`` functions of the
same names. ``tests/servo/test_servo_backends.py`` compares them.

The solve itself is the solver's (its compiled step in ``srsik._kernels.kernels``); this file
calls no function of another file, so numba's per-file cache can never run a stale copy of a
callee.

Importing this module imports numba; ``srsik._kernels.load_servo`` does so on first use only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from srsik._kernels.servo_layout import (
    ABS_S4,
    ACCELERATING,
    ACCELERATIONS,
    AT_BOUND,
    BRAKE_LOWER,
    BRAKE_UPPER,
    D_EW,
    D_SE,
    DECELERATING,
    DIRECTIONAL_ERROR,
    DT,
    ELBOW_HOLD,
    ELBOW_SLIDE,
    HOLD,
    HOLD_DISTANCE,
    HOLD_FLAG_TOLERANCE,
    HOLD_GAIN,
    HOLD_ON,
    LIMITING_JOINT,
    LOWER,
    OFFSET4,
    POSITION_GAIN,
    POSITION_LIMITED,
    Q_NEXT,
    QDOT,
    R_HOLD,
    RADIAL,
    REDIRECTING,
    ROUND_OFF,
    SCALE,
    SCALED_TOLERANCE,
    SIGN4,
    SLIDE,
    SLIDE_SIN2,
    SOLVER_SCALED,
    SPEEDS,
    STATUS,
    TIME_SCALE,
    UPPER,
    VELOCITY_LIMITED,
    WRIST_DISTANCE,
    WRIST_LEVER,
)

SLACK = 1e-12  # srsik.servo.timescale.SLACK


@njit(cache=True, inline="always")
def elbow_geometry(d_se: float, d_ew: float, q4_model: float) -> tuple[float, float]:
    """Twin of ``srsik.servo.boundary.elbow_geometry``."""
    c4 = math.cos(q4_model)
    r = math.sqrt(max(d_se * d_se + d_ew * d_ew + 2.0 * d_se * d_ew * c4, 0.0))
    return r, math.sin(q4_model)


@njit(cache=True, inline="always")
def radial_speed(d_se: float, d_ew: float, r: float, s4: float, q4_model_rate: float) -> float:
    """Twin of ``srsik.servo.boundary.radial_speed``."""
    if r <= 0.0:
        return 0.0
    return -d_se * d_ew * s4 * q4_model_rate / r


@njit(cache=True, inline="always")
def hold_factor(distance: float, radial: float, gain: float) -> float:
    """Twin of ``srsik.servo.boundary.hold_factor``."""
    if radial <= 0.0:
        return 1.0
    if distance <= 0.0:
        return 0.0
    return min(1.0, gain * distance / radial)


@njit(cache=True, inline="always")
def tangential(radial: float, bound: float, tolerance: float) -> float:
    """Twin of ``srsik.servo.boundary.tangential``."""
    return 0.0 if abs(radial) <= tolerance * bound else radial


@njit(cache=True)
def acceleration_interval(
    target: np.ndarray, previous: np.ndarray, step: np.ndarray
) -> tuple[float, float, int]:
    """Twin of ``srsik.servo.timescale.acceleration_interval``."""
    low, high, joint = 0.0, math.inf, -1
    for i in range(target.shape[0]):
        t, p, s = target[i], previous[i], step[i]
        s = s + SLACK * (abs(p) + s)
        if t == 0.0:
            if abs(p) > s:
                return 1.0, 0.0, i
            continue
        a, b = (p - s) / t, (p + s) / t
        if a > b:
            a, b = b, a
        low = max(low, a)
        if b < high:
            high, joint = b, i
    return low, high, joint


@njit(cache=True, inline="always")
def braking_speed(distance: float, deceleration: float, dt: float) -> float:
    """Twin of ``srsik.servo.timescale.braking_speed``."""
    if distance <= 0.0:
        return 0.0
    ad = deceleration * dt
    return 0.5 * (math.sqrt(ad * ad + 8.0 * deceleration * distance) - ad)


@njit(cache=True)
def braking_rate(target: np.ndarray, accelerations: np.ndarray) -> float:
    """Twin of ``srsik.servo.timescale.braking_rate``."""
    rho = math.inf
    for i in range(target.shape[0]):
        t = abs(target[i])
        if t > 0.0:
            rho = min(rho, accelerations[i] / t)
    return rho


@njit(cache=True)
def braking_cap(
    target: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rho: float,
    dt: float,
) -> tuple[float, int]:
    """Twin of ``srsik.servo.timescale.braking_cap``."""
    cap, joint = math.inf, -1
    for i in range(target.shape[0]):
        t = target[i]
        if t > 0.0:
            distance = upper[i] - q[i]
        elif t < 0.0:
            distance = q[i] - lower[i]
        else:
            continue
        if not math.isfinite(distance):
            continue
        speed = abs(t)
        bound = braking_speed(distance, rho * speed, dt) / speed
        if bound < cap:
            cap, joint = bound, i
    return cap, joint


@njit(cache=True)
def velocity_cap(target: np.ndarray, speeds: np.ndarray) -> tuple[float, int]:
    """Twin of ``srsik.servo.timescale.velocity_cap``."""
    cap, joint = math.inf, -1
    for i in range(target.shape[0]):
        t = abs(target[i])
        if t > 0.0 and speeds[i] / t < cap:
            cap, joint = speeds[i] / t, i
    return cap, joint


@njit(cache=True)
def brake_factor(previous: np.ndarray, step: np.ndarray) -> float:
    """Twin of ``srsik.servo.timescale.brake_factor``."""
    fraction = math.inf
    for i in range(previous.shape[0]):
        p = abs(previous[i])
        if p > 0.0:
            fraction = min(fraction, step[i] / p)
    return max(0.0, 1.0 - fraction)


@njit(cache=True)
def _time_scale(
    q: np.ndarray,
    target: np.ndarray,
    previous: np.ndarray,
    radial: float,
    r: float,
    p: np.ndarray,
) -> tuple[float, int, int, bool]:
    """Twin of ``srsik.servo.cycle._time_scale``."""
    dt = p[DT]
    accelerations = p[ACCELERATIONS : ACCELERATIONS + 7]
    low, high, accelerating_joint = acceleration_interval(target, previous, accelerations * dt)
    rho = braking_rate(target, accelerations)
    lower, upper = p[BRAKE_LOWER : BRAKE_LOWER + 7], p[BRAKE_UPPER : BRAKE_UPPER + 7]
    position, position_joint = braking_cap(target, q, lower, upper, rho, dt)
    speed, speed_joint = velocity_cap(target, p[SPEEDS : SPEEDS + 7])
    hold = math.inf
    if p[HOLD_ON] != 0.0 and radial > 0.0:
        hold = braking_speed(p[R_HOLD] - r, rho * radial, dt) / radial
    cap, flags, joint = 1.0, 0, -1
    if speed < cap:
        cap, flags, joint = speed, VELOCITY_LIMITED, speed_joint
    if position < cap:
        cap, flags, joint = position, POSITION_LIMITED, position_joint
    if hold < cap:
        cap, flags, joint = hold, ELBOW_HOLD, -1
    if low <= min(high, cap):
        if high < cap:
            return high, ACCELERATING, accelerating_joint, False
        return cap, flags, joint, False
    if low <= high and low <= min(speed, position):
        return low, DECELERATING, -1, False
    return 0.0, 0, -1, True


@njit(cache=True)
def _bound_flags(
    q: np.ndarray, u: np.ndarray, qdot: np.ndarray, p: np.ndarray, flags: int, joint: int
) -> tuple[int, int]:
    """Twin of ``srsik.servo.cycle._bound_flags``."""
    gain = p[POSITION_GAIN]
    for i in range(7):
        rate = qdot[i]
        if rate == 0.0:
            continue
        if abs(rate) >= (1.0 - AT_BOUND) * p[SPEEDS + i]:
            flags |= VELOCITY_LIMITED
            joint = i if joint < 0 else joint
        limit = p[UPPER + i] - q[i] if rate > 0.0 else q[i] - p[LOWER + i]
        if gain > 0.0 and math.isfinite(limit) and abs(u[i]) >= (1.0 - AT_BOUND) * gain * limit:
            flags |= POSITION_LIMITED
            joint = i if joint < 0 else joint
    return flags, joint


@njit(cache=True)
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
    """Twin of ``srsik.servo.cycle.servo_cycle``: one cycle after the solve into ``out``."""
    dt = p[DT]
    r, s4 = elbow_geometry(p[D_SE], p[D_EW], p[SIGN4] * q[3] + p[OFFSET4])
    distance = p[R_HOLD] - r
    out[ABS_S4], out[WRIST_DISTANCE], out[HOLD_DISTANCE] = abs(s4), r, distance
    factor = slide if slide > 0.0 else 1.0
    v = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
    w = math.sqrt(twist[3] * twist[3] + twist[4] * twist[4] + twist[5] * twist[5])
    bound = abs(solver_scale) * factor * (v + p[WRIST_LEVER] * w)
    radial = factor * radial_speed(p[D_SE], p[D_EW], r, s4, p[SIGN4] * u[3])
    radial = tangential(radial, bound, ROUND_OFF)
    flags, joint, h = 0, -1, 1.0
    out[RADIAL], out[SLIDE], out[DIRECTIONAL_ERROR] = radial, 0.0, 0.0
    if p[HOLD_ON] != 0.0 and not stop:
        h = hold_factor(distance, radial, p[HOLD_GAIN])
        sin2 = p[SLIDE_SIN2]
        if slide < 0.0 and sin2 > 0.0 and solver_scale > 0.0 and abs(radial) <= sin2 * bound:
            if (radial > 0.0 and h < 1.0) or (
                radial < 0.0 and distance * p[HOLD_GAIN] < sin2 * bound
            ):
                out[SLIDE] = -1.0
                return
        if slide > 0.0:
            flags |= ELBOW_SLIDE
            out[SLIDE] = slide
        if h * factor < 1.0 - HOLD_FLAG_TOLERANCE:
            flags |= ELBOW_HOLD
    if not stop and abs(solver_scale) < 1.0 - SCALED_TOLERANCE:
        flags |= SOLVER_SCALED
    target = np.empty(7)
    moving, was_moving = False, False
    for i in range(7):
        target[i] = 0.0 if stop else (h * factor) * u[i]
        moving = moving or target[i] != 0.0
        was_moving = was_moving or previous[i] != 0.0
    lam, scale, braking = 0.0, 0.0, True
    if moving:
        lam, more, joint, braking = _time_scale(q, target, previous, radial * h, r, p)
        flags |= more
        scale = 0.0 if braking else solver_scale * factor * h * lam
    qdot = np.empty(7)
    if braking:
        lam = brake_factor(previous, p[ACCELERATIONS : ACCELERATIONS + 7] * dt)
        for i in range(7):
            qdot[i] = lam * previous[i]
        if was_moving:
            flags |= REDIRECTING if moving else DECELERATING
    else:
        for i in range(7):
            qdot[i] = lam * target[i]
    flags, joint = _bound_flags(q, u, qdot, p, flags, joint)
    for i in range(7):
        out[QDOT + i] = qdot[i]
        out[Q_NEXT + i] = q[i] + dt * qdot[i]  # twin of srsik.motion.integrator.euler_step
        previous[i] = qdot[i]
    out[SCALE], out[STATUS], out[LIMITING_JOINT] = scale, flags, joint
    out[TIME_SCALE], out[HOLD] = lam, h * factor
