"""The elbow boundary as the servo sees it: the shoulder-wrist distance r, its rate, and the
hold rule that stops an outward command at a margin from full extension.

With d3 = d_se, d5 = d_ew and the model elbow angle q4 (0 stretched),
r^2 = d3^2 + d5^2 + 2 d3 d5 cos q4, so dr/dt = -d3 d5 sin(q4) q4dot / r: the wrist centre's
radial speed follows from the elbow rate alone (the self-motion leaves q4 unchanged).
"""

from __future__ import annotations

import math

#: The boundary rules of :class:`srsik.Servo` (``boundary=``).
BOUNDARIES = ("hold", "reflect", "pass")


def elbow_geometry(d_se: float, d_ew: float, q4_model: float) -> tuple[float, float]:
    """(r, S4): the shoulder-wrist distance (m) and sin q4 at the model elbow angle."""
    c4 = math.cos(q4_model)
    r = math.sqrt(max(d_se * d_se + d_ew * d_ew + 2.0 * d_se * d_ew * c4, 0.0))
    return r, math.sin(q4_model)


def radial_speed(d_se: float, d_ew: float, r: float, s4: float, q4_model_rate: float) -> float:
    """dr/dt (m/s, > 0 outwards) of the wrist centre for the model elbow rate (rad/s)."""
    if r <= 0.0:
        return 0.0
    return -d_se * d_ew * s4 * q4_model_rate / r


def hold_factor(distance: float, radial: float, gain: float) -> float:
    """h in [0, 1]: min(1, gain * distance / radial) for an outward radial speed, 1 otherwise.

    ``distance`` = r_hold - r (m, negative past the hold), ``radial`` = dr/dt of the full
    command (m/s), ``gain`` 1/s. Continuous in the command wherever distance > 0: h tends to 1
    as the outward speed tends to zero, so noise about a tangential command does not chatter.
    The approach is exponential, r_hold - r decaying at ``gain``.
    """
    if radial <= 0.0:
        return 1.0
    if distance <= 0.0:
        return 0.0
    return min(1.0, gain * distance / radial)


def tangential(radial: float, bound: float, tolerance: float) -> float:
    """The radial speed (m/s), or 0 where its size is at most ``tolerance`` times ``bound`` (a
    bound of the wrist speed, m/s): the round-off of a tangential motion (``ROUND_OFF``)."""
    return 0.0 if abs(radial) <= tolerance * bound else radial


def slide_fade(outward: float, hold: float, sin1: float, sin2: float) -> float:
    """f in [hold, 1]: the slide's speed factor at the outward fraction ``outward`` = v_r / |v_w|
    (c) of the wrist motion: 1 for c <= sin1, linear down to the exact hold's ``hold`` at
    c = sin2 (sin1 = sin(angle), sin2 = sin(2 angle) of ``hold_slide_angle``)."""
    if outward <= sin1:
        return 1.0
    return 1.0 - (1.0 - hold) * min(1.0, (outward - sin1) / (sin2 - sin1))


def slide_cut(radial: float, allowed: float, fade: float, scale: float) -> float:
    """delta (m/s): what the slide takes off the commanded flange velocity along e_r so that
    ``fade`` times the cut motion moves outwards at ``allowed`` (m/s; negative: inwards): the
    solver's rates for the command move the wrist outwards at ``radial`` = scale (e_r . v_w)."""
    return (radial - allowed / fade) / scale


def inward_keep(outward: float, distance: float, reach: float, sin1: float, sin2: float) -> float:
    """k in [0, 1]: the share of an inward radial speed the slide keeps at the outward fraction
    ``outward`` (c < 0) and ``distance`` = r_hold - r (m): 0 for -c <= sin1 at the hold, 1
    from -c = sin2 or from ``distance`` = ``reach`` (m) on, linear in both between."""
    across = min(1.0, max(0.0, (-outward - sin1) / (sin2 - sin1)))
    near = min(1.0, max(0.0, 1.0 - distance / reach))
    return 1.0 - (1.0 - across) * near
