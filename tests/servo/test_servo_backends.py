"""The servo's two backends: every stage of ``srsik.servo.boundary`` / ``timescale`` against
its twin in ``srsik._kernels.servo_kernels`` on random inputs, and whole runs cycle by cycle
(numpy reference against the compiled twin) over long motions through the boundary and the
limits; the status bits of the kernels' layout are the ServoStatus flags."""

from __future__ import annotations

import numpy as np
import pytest

import srsik
from srsik import ServoStatus
from srsik._kernels import load_servo
from srsik._kernels import servo_layout as L
from srsik.servo import boundary, timescale

ARM = srsik.SRSArm.kuka_iiwa14()
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
KERNELS = load_servo()


def test_the_layout_status_bits_are_the_servo_status_flags():
    for name in ("ACCELERATING", "DECELERATING", "VELOCITY_LIMITED", "POSITION_LIMITED"):
        assert getattr(L, name) == ServoStatus[name].value
    for name in ("ELBOW_HOLD", "COMMAND_TIMEOUT", "REDIRECTING", "ELBOW_SLIDE"):
        assert getattr(L, name) == ServoStatus[name].value
    assert KERNELS.SLACK == timescale.SLACK


def test_every_stage_matches_its_twin():
    rng = np.random.default_rng(7)
    for _ in range(300):
        target = rng.normal(size=7) * rng.integers(0, 2, 7)
        previous = rng.normal(size=7) * rng.integers(0, 2, 7)
        step, a = rng.uniform(0.0, 2.0, 7), rng.uniform(0.5, 10.0, 7)
        q = rng.uniform(-3, 3, 7)
        lower, upper = q - rng.uniform(0, 0.5, 7), q + rng.uniform(0, 0.5, 7)
        x, y, z = rng.uniform(-1, 1, 3)
        pairs = [
            ("acceleration_interval", (target, previous, step)),
            ("braking_rate", (target, a)),
            ("braking_cap", (target, q, lower, upper, 3.0, 0.001)),
            ("velocity_cap", (target, a)),
            ("brake_factor", (previous, step)),
            ("braking_speed", (abs(x), abs(y) * 10, 0.001)),
        ]
        for name, arguments in pairs:
            expected = getattr(timescale, name)(*arguments)
            np.testing.assert_allclose(getattr(KERNELS, name)(*arguments), expected, rtol=1e-14)
        for name, arguments in [
            ("elbow_geometry", (0.42, 0.4, 3 * x)),
            ("radial_speed", (0.42, 0.4, 0.5 + abs(y), z, x)),
            ("hold_factor", (x * 0.01, y, 20.0)),
            ("tangential", (y * 10.0 ** rng.integers(-12, 0), abs(z), 1e-9)),
        ]:
            expected = getattr(boundary, name)(*arguments)
            np.testing.assert_allclose(getattr(KERNELS, name)(*arguments), expected, rtol=1e-14)


def _signal(seed: int, steps: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(steps)[:, None] * 0.001
    return 0.2 * np.sin(2 * np.pi * rng.uniform(0.1, 0.8, 6) * t + rng.uniform(0, 6, 6))


def _commands(kind: str, steps: int):
    signal = _signal(5, steps)

    noise = np.random.default_rng(11).normal(0.0, 1e-3, (steps, 3))

    def command(k: int, q: np.ndarray):
        if kind == "slide":  # out to the hold, then sideways along it with 1 mm/s of noise
            d = ARM.wrist_center(q) - ARM.shoulder
            d = d / np.linalg.norm(d)
            side = np.cross([0.0, 0.0, 1.0], d)
            v = 0.2 * d if k < 900 else 0.15 * side / np.linalg.norm(side) + noise[k]
            return np.concatenate([v, np.zeros(3)])
        if kind == "outward":
            d = ARM.wrist_center(q) - ARM.shoulder
            return np.concatenate([0.3 * d / np.linalg.norm(d), [0.0, 0.0, 0.1]])
        if kind == "gaps" and k % 50 > 30:
            return None  # gaps longer than the timeout: stops and restarts
        return signal[k]

    return command


def _solver(kind: str, backend: str):
    if kind == "dls":
        return srsik.DampedLeastSquaresSolver(ARM, backend=backend)
    return srsik.SingularityConsistentSolver(ARM, backend=backend)


@pytest.mark.parametrize(
    ("kind", "options"),
    [
        ("outward", {}),
        ("smooth", {"frame": "tool", "reference_point": [0.0, 0.05, 0.1]}),
        ("gaps", {"timeout": 0.01, "acceleration_limits": 4.0}),
        ("dls", {}),
        ("slide", {"hold_margin": 0.1}),
    ],
)
def test_the_backends_agree_cycle_by_cycle_over_long_runs(kind, options):
    steps = 400 if kind == "dls" else 1500  # the numpy DLS is slow
    command = _commands("smooth" if kind == "dls" else kind, steps)
    servos = [srsik.Servo(_solver(kind, b), 0.001, **options) for b in ("numpy", "compiled")]
    assert [s.backend for s in servos] == ["numpy", "compiled"]
    q = [Q0.copy(), Q0.copy()]
    worst, slides = 0.0, 0
    for k in range(steps):
        twist = command(k, q[0])
        steps_ = [servo.step(q[j], twist) for j, servo in enumerate(servos)]
        q = [s.q_next.copy() for s in steps_]
        reference, compiled = steps_
        assert reference.status == compiled.status
        assert reference.limiting_joint == compiled.limiting_joint
        worst = max(worst, float(np.max(np.abs(reference._out - compiled._out))))
        worst = max(worst, float(np.max(np.abs(reference.twist - compiled.twist))))
        slides += ServoStatus.ELBOW_SLIDE in reference.status
    assert worst <= 1e-12
    assert (slides > 100) == (kind == "slide")
