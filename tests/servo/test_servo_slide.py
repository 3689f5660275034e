"""The slide band at the elbow hold: swept across the outward fraction c of a command at the
hold, the followed twist, its angle to the command and the wrist's outward speed, measured
with the arm's Jacobian and wrist centre (not the servo's own figures); the exact hold with
hold_slide_angle=0; and the option's refusals."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import srsik
from srsik import ServoStatus
from srsik.exceptions import InvalidParameterError

ARM = srsik.SRSArm.kuka_iiwa14()
DT = 0.001
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
SPEED = 0.15


def _radial(q: np.ndarray) -> np.ndarray:
    d = ARM.wrist_center(q) - ARM.shoulder
    return d / np.linalg.norm(d)


def _held(angle: float, backend: str) -> tuple[srsik.Servo, np.ndarray]:
    """A servo and q after 2.5 s of an outward push: the wrist at the hold."""
    solver = srsik.SingularityConsistentSolver(ARM, n=4, backend=backend)
    servo = srsik.Servo(solver, DT, hold_slide_angle=angle)
    q = Q0.copy()
    for _ in range(2500):
        q = servo.step(q, np.r_[0.2 * _radial(q), 0.0, 0.0, 0.0]).q_next.copy()
    return servo, q


def _command(q: np.ndarray, c: float) -> np.ndarray:
    """A TCP translation at SPEED with outward fraction c at the wrist centre (sideways)."""
    e_r = _radial(q)
    side = np.cross([0.0, 0.0, 1.0], e_r)
    side /= np.linalg.norm(side)
    return np.r_[SPEED * (c * e_r + math.sqrt(1.0 - c * c) * side), 0.0, 0.0, 0.0]


def _sweep(servo: srsik.Servo, q0: np.ndarray, fractions: np.ndarray, cycles: int = 250):
    """Per c, from a copy of the held servo after ``cycles`` cycles of that command (c kept
    as the arm moves): (angle of the achieved TCP velocity to the command, the wrist's
    outward speed from finite differences of the wrist centre, the reported error, the
    status, the step, q)."""
    rows = []
    for c in fractions:
        s, q = copy.deepcopy(servo), q0.copy()
        for _ in range(cycles):
            command = _command(q, c)
            step = s.step(q, command)
            q_at, q = q, step.q_next.copy()
        h = 1e-7
        wrist = ARM.wrist_center(q_at + h * step.qdot) - ARM.wrist_center(q_at - h * step.qdot)
        achieved = ARM.jacobian(q_at) @ step.qdot
        across = np.linalg.norm(np.cross(achieved[:3], command[:3]))
        angle = math.atan2(across, achieved[:3] @ command[:3])
        rows.append((angle, wrist @ _radial(q_at) / (2 * h), step.directional_error, step.status))
        rows[-1] += (step, q_at)
    return rows


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_the_slide_band_is_bounded_and_continuous_in_the_outward_fraction(backend):
    angle = math.radians(3.0)
    servo, q = _held(angle, backend)
    r_hold = ARM.shoulder_wrist_distance(servo.hold_margin)
    distance = r_hold - np.linalg.norm(ARM.wrist_center(q) - ARM.shoulder)
    assert abs(distance) < 1e-6  # at the hold
    r_max = max(
        np.linalg.norm(ARM.wrist_center(r[5]) - ARM.shoulder) for r in _sweep(servo, q, [0.1])
    )
    assert r_max <= r_hold + 1e-9
    fractions = (
        np.linspace(-0.2, 0.2, 81) if backend == "compiled" else np.linspace(-0.12, 0.12, 41)
    )
    rows = _sweep(servo, q, fractions)
    measured = np.array([r[0] for r in rows])
    outward = np.array([r[1] for r in rows])
    reported = np.array([r[2] for r in rows])
    sin2 = math.sin(2 * angle)
    # the achieved direction (arm's Jacobian) is the reported angle off the command
    moving = np.array([r[4].scale > 0 for r in rows])
    np.testing.assert_allclose(measured[moving], reported[moving], atol=1e-6)
    assert reported.max() <= 2 * angle + 1e-9
    assert np.all(reported[np.abs(fractions) > sin2 + 1e-9] == 0.0)  # exact outside the band
    inside = (np.abs(fractions) < math.sin(angle)) & (fractions != 0.0)
    assert all(ServoStatus.ELBOW_SLIDE in r[3] for r, i in zip(rows, inside, strict=True) if i)
    # never outwards faster than the hold allows (g * distance, ~0 here)
    assert outward.max() <= 1e-6
    # continuous in c: the achieved TCP velocity changes little between neighbouring c
    # the fade takes the speed from all to none over sin(2 angle) - sin(angle): per grid step
    # at most that share of it, twice for margin; the exact hold jumps by all of it (below)
    grid = fractions[1] - fractions[0]
    assert _largest_jump(q, rows) < 2.0 * grid / (sin2 - math.sin(angle))


def _largest_jump(q: np.ndarray, rows) -> float:
    """The largest change of the achieved TCP velocity (arm's Jacobian) between neighbouring
    c, relative to the largest achieved speed of the sweep."""
    velocity = np.array([ARM.jacobian(r[5]) @ r[4].qdot for r in rows])
    jumps = np.linalg.norm(np.diff(velocity, axis=0), axis=1)
    return float(jumps.max() / np.linalg.norm(velocity, axis=1).max())


def test_the_exact_hold_switches_at_the_hold_with_no_band():
    servo, q = _held(0.0, "compiled")
    rows = _sweep(servo, q, np.array([-0.01, 0.01]))
    inward, outward = rows[0][4], rows[1][4]
    assert inward.scale > 0.0 and rows[0][2] == 0.0 and rows[1][2] == 0.0
    assert outward.scale < 1e-6 and ServoStatus.ELBOW_HOLD in outward.status
    assert ServoStatus.ELBOW_SLIDE not in outward.status
    assert _largest_jump(q, rows) > 0.9  # the switch the band removes


@pytest.mark.parametrize("value", [-0.1, 1.0, math.nan, "3"])
def test_a_bad_slide_angle_is_refused_by_name(value):
    with pytest.raises(InvalidParameterError, match="hold_slide_angle"):
        srsik.Servo(srsik.SingularityConsistentSolver(ARM), DT, hold_slide_angle=value)


def test_a_noisy_sideways_command_at_the_hold_slides_at_the_commanded_speed():
    """Pushed to the hold, then 1 s sideways with 1 mm/s of noise: the arm slides along the
    hold sphere (ELBOW_SLIDE) within the band's angle, never past the hold, and covers the
    commanded 0.15 m to within 15 %."""
    servo = srsik.Servo(srsik.SingularityConsistentSolver(ARM, n=4), DT)

    def radial(q):
        d = ARM.wrist_center(q) - ARM.shoulder
        return d / np.linalg.norm(d)

    q = Q0.copy()
    for _ in range(2500):
        q = servo.step(q, np.r_[0.2 * radial(q), 0, 0, 0]).q_next
    start = ARM.fk(q)[:3, 3]
    rng = np.random.default_rng(0)
    for _ in range(1000):
        side = np.cross([0, 0, 1], radial(q))
        v = 0.15 * side / np.linalg.norm(side) + rng.normal(0, 1e-3, 3)
        step = servo.step(q, np.r_[v, 0, 0, 0])
        q = step.q_next
        assert step.hold_distance > -1e-9
    moved = np.linalg.norm(ARM.fk(q)[:3, 3] - start)
    assert ServoStatus.ELBOW_SLIDE in step.status
    assert step.directional_error <= 2 * servo.hold_slide_angle
    assert moved > 0.13
