"""Time scaling of the servo: one factor lambda for the whole motion inside the acceleration,
velocity and braking-distance bounds, so the direction stays exact.

qdot = lambda * u; joint i allows |lambda u_i - qdot_prev_i| <= a_i dt, an interval of lambda
per joint, intersected over the joints (no per-joint clipping). Braking keeps the direction
too: lambda falls at most at rho = min_j a_j / |u_j| per second, so joint i decelerates at
a_eff_i = rho |u_i| <= a_i and stops within d_i (its distance to the limit) when its speed is
at most :func:`braking_speed` (d_i, a_eff_i, dt).
"""

from __future__ import annotations

import math

import numpy as np

#: Relative slack of the interval test (round-off of lambda u_i against qdot_prev_i).
SLACK = 1e-12


def acceleration_interval(
    target: np.ndarray, previous: np.ndarray, step: np.ndarray
) -> tuple[float, float, int]:
    """(low, high, joint): the lambdas >= 0 with |lambda target_i - previous_i| <= step_i
    (step = a dt, rad/s) for every joint, and the joint that sets ``high`` (-1: none). Empty
    when low > high."""
    low, high, joint = 0.0, math.inf, -1
    for i in range(target.shape[0]):
        t, p, s = float(target[i]), float(previous[i]), float(step[i])
        s = s + SLACK * (abs(p) + s)
        if t == 0.0:
            if abs(p) > s:
                return 1.0, 0.0, i  # this joint cannot reach 0: empty
            continue
        a, b = (p - s) / t, (p + s) / t
        if a > b:
            a, b = b, a
        low = max(low, a)
        if b < high:
            high, joint = b, i
    return low, high, joint


def braking_speed(distance: float, deceleration: float, dt: float) -> float:
    """Largest speed (rad/s) from which Euler steps of ``dt`` decelerating by
    ``deceleration * dt`` each travel at most ``distance`` (rad) including this step:
    v^2 + a dt v <= 2 a d."""
    if distance <= 0.0:
        return 0.0
    ad = deceleration * dt
    return 0.5 * (math.sqrt(ad * ad + 8.0 * deceleration * distance) - ad)


def braking_rate(target: np.ndarray, accelerations: np.ndarray) -> float:
    """rho = min_j a_j / |target_j| (1/s), how fast lambda may fall; inf for a zero target."""
    rho = math.inf
    for i in range(target.shape[0]):
        t = abs(float(target[i]))
        if t > 0.0:
            rho = min(rho, float(accelerations[i]) / t)
    return rho


def braking_cap(
    target: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rho: float,
    dt: float,
) -> tuple[float, int]:
    """(cap, joint): the largest lambda with which every joint moving towards a limit
    (``lower``, ``upper`` with the servo's margin) can still stop before it, and the joint
    that sets it (-1: none)."""
    cap, joint = math.inf, -1
    for i in range(target.shape[0]):
        t = float(target[i])
        if t > 0.0:
            distance = float(upper[i]) - float(q[i])
        elif t < 0.0:
            distance = float(q[i]) - float(lower[i])
        else:
            continue
        if not math.isfinite(distance):
            continue
        speed = abs(t)
        bound = braking_speed(distance, rho * speed, dt) / speed
        if bound < cap:
            cap, joint = bound, i
    return cap, joint


def velocity_cap(target: np.ndarray, speeds: np.ndarray) -> tuple[float, int]:
    """(cap, joint): the largest lambda with |lambda target_i| <= speeds_i for every joint."""
    cap, joint = math.inf, -1
    for i in range(target.shape[0]):
        t = abs(float(target[i]))
        if t > 0.0 and float(speeds[i]) / t < cap:
            cap, joint = float(speeds[i]) / t, i
    return cap, joint


def brake_factor(previous: np.ndarray, step: np.ndarray) -> float:
    """mu in [0, 1): the previous rates times mu slow every joint by at most step_i = a_i dt,
    as fast as the joint with the least margin allows (0: a stop within one step)."""
    fraction = math.inf
    for i in range(previous.shape[0]):
        p = abs(float(previous[i]))
        if p > 0.0:
            fraction = min(fraction, float(step[i]) / p)
    return max(0.0, 1.0 - fraction)
