"""The servo at 1 kHz on the iiwa 14 with its position and velocity limits: the outward push
to full extension (hold), a step input, a command that stops arriving, a command turning
tangential or inwards at the boundary, a joint limit, and 60 s of random smooth
teleoperation. Each run is checked from its own qdot sequence: velocity and acceleration
limits, positions inside the limits, no NaN, the direction of J(q) qdot (the arm's Jacobian)
against the commanded twist, and the joint-4 rate's sign flips."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik import ServoStatus

ARM = srsik.SRSArm.kuka_iiwa14()
DT = 0.001
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
BRAKING = ServoStatus.REDIRECTING


def servo(**options) -> srsik.Servo:
    solver = srsik.SingularityConsistentSolver(ARM, backend=options.pop("backend", "compiled"))
    return srsik.Servo(solver, DT, **options)


def outward(q: np.ndarray, speed: float = 0.2) -> np.ndarray:
    """A TCP twist moving the wrist centre straight away from the shoulder."""
    d = ARM.wrist_center(q) - ARM.shoulder
    return np.concatenate([speed * d / np.linalg.norm(d), np.zeros(3)])


def about_shoulder(q: np.ndarray, rate: float = 0.4) -> np.ndarray:
    """A rigid rotation of the flange about a horizontal axis through the shoulder,
    perpendicular to the shoulder-wrist line: it keeps r (tangential to the boundary)."""
    d = ARM.wrist_center(q) - ARM.shoulder
    axis = np.cross(d, [0.0, 0.0, 1.0])
    if np.linalg.norm(axis) < 1e-6:
        axis = np.cross(d, [1.0, 0.0, 0.0])
    omega = rate * axis / np.linalg.norm(axis)
    return np.concatenate([np.cross(omega, ARM.fk(q)[:3, 3] - ARM.shoulder), omega])


class Run:
    """A recorded servo run: per cycle q, the commanded TCP twist, qdot, scale, status."""

    def __init__(self, servo_: srsik.Servo, q0: np.ndarray, command, steps: int) -> None:
        self.servo = servo_
        q, last = np.array(q0, dtype=float), np.full(6, np.nan)
        rows = {"q": [], "twist": [], "qdot": [], "scale": [], "status": [], "hold": []}
        rows |= {"followed": [], "error": []}
        for k in range(steps):
            twist = command(k, q)
            step = servo_.step(q, twist)
            rows["q"].append(q)
            last = last if twist is None else twist  # None: the servo keeps the last one
            rows["twist"].append(last)
            rows["qdot"].append(step.qdot.copy())
            rows["scale"].append(step.scale)
            rows["status"].append(step.status)
            rows["hold"].append(step.hold_distance)
            rows["followed"].append(step.twist)
            rows["error"].append(step.directional_error)
            q = step.q_next.copy()
        self.q_end = q
        self.q = np.array(rows["q"])
        self.twist = np.array(rows["twist"])
        self.qdot = np.array(rows["qdot"])
        self.scale = np.array(rows["scale"])
        self.status = rows["status"]
        self.hold = np.array(rows["hold"])
        self.followed = np.array(rows["followed"])
        self.error = np.array(rows["error"])
        self.slide = np.array([ServoStatus.ELBOW_SLIDE in s for s in self.status])

    def check_limits(self) -> None:
        servo_ = self.servo
        assert np.all(np.isfinite(self.qdot)) and np.all(np.isfinite(self.q))
        speeds, accelerations = servo_.velocity_limits, servo_.acceleration_limits
        assert np.all(np.abs(self.qdot) <= speeds * (1.0 + 1e-9))
        previous = np.vstack([np.zeros(7), self.qdot[:-1]])
        change = np.abs(self.qdot - previous) / DT
        assert np.all(change <= accelerations * (1.0 + 1e-9) + 1e-9)
        q = np.vstack([self.q, self.q_end])
        assert np.all(q >= ARM.lower_limits) and np.all(q <= ARM.upper_limits)

    def exact(self) -> np.ndarray:
        """Cycles that follow the command (not braking a previous motion)."""
        return np.array([s != 0.0 for s in self.scale])

    def check_direction(self) -> float:
        """Largest angle (rad) between J(q) qdot and scale * twist where the command is
        followed outside a slide; J(q) qdot = scale * twist to 1e-9 relative there, and
        J(q) qdot = scale * step.twist in a slide, off the command by directional_error."""
        followed = np.flatnonzero(self.exact())
        achieved = np.einsum(
            "nij,nj->ni", ARM.jacobian_batch(self.q[followed]), self.qdot[followed]
        )
        wanted = self.scale[followed, None] * self.followed[followed]
        error = np.linalg.norm(achieved - wanted, axis=1) / np.linalg.norm(wanted, axis=1)
        assert error.max(initial=0.0) <= 1e-9
        commanded = self.twist[followed]
        unit = commanded / np.linalg.norm(commanded, axis=1)[:, None]
        along = np.einsum("ni,ni->n", wanted, unit)
        off = np.arctan2(np.linalg.norm(wanted - along[:, None] * unit, axis=1), along)
        np.testing.assert_allclose(self.error[followed], off, rtol=1e-6, atol=1e-12)
        assert np.all(self.error[~self.slide] == 0.0)
        rows = np.flatnonzero(self.exact() & ~self.slide)
        assert rows.size > 0
        achieved = np.einsum("nij,nj->ni", ARM.jacobian_batch(self.q[rows]), self.qdot[rows])
        wanted = self.scale[rows, None] * self.twist[rows]
        error = np.linalg.norm(achieved - wanted, axis=1) / np.linalg.norm(wanted, axis=1)
        assert error.max() <= 1e-9
        unit = wanted / np.linalg.norm(wanted, axis=1)[:, None]
        along = np.einsum("ni,ni->n", achieved, unit)
        across = np.linalg.norm(achieved - along[:, None] * unit, axis=1)
        return float(np.arctan2(across, along).max())

    def check_braking(self) -> None:
        """Where the servo brakes, qdot is the previous qdot times mu in [0, 1)."""
        for k in np.flatnonzero(~self.exact()):
            before = self.qdot[k - 1] if k > 0 else np.zeros(7)
            now = self.qdot[k]
            if not np.any(before):
                assert not np.any(now)
                continue
            mu = float(now @ before) / float(before @ before)
            assert 0.0 <= mu < 1.0
            assert np.allclose(now, mu * before, rtol=0.0, atol=1e-15)

    def joint4_flips(self) -> int:
        rate = self.qdot[:, 3]
        signs = np.sign(rate[np.abs(rate) > 1e-12])
        return int(np.sum(signs[1:] != signs[:-1]))

    def check(self) -> None:
        self.check_limits()
        assert self.check_direction() <= 1e-9
        self.check_braking()


@pytest.mark.parametrize(("speed", "acceleration"), [(0.2, None), (1.0, 1.0)])
def test_constant_outward_push_stops_at_the_hold_margin_without_chatter(speed, acceleration):
    options = {} if acceleration is None else {"acceleration_limits": acceleration}
    run = Run(servo(**options), Q0, lambda k, q: outward(q, speed), 3000)
    run.check()
    assert run.joint4_flips() == 0
    margin = run.servo.hold_margin
    assert abs(math.sin(abs(run.q_end[3]))) >= math.sin(margin) - 1e-6
    assert run.hold.min() >= -1e-6  # at most a micrometre past the hold distance
    assert ServoStatus.ELBOW_HOLD in run.status[-1]
    # settled: the last second barely moves, its speed only decreasing
    speed = np.linalg.norm(run.qdot[-1000:], axis=1)
    assert speed[-1] < 1e-9 and np.all(np.diff(speed) <= 1e-15)
    assert np.all(run.scale[-1000:] >= 0.0)


def test_step_input_ramps_up_with_the_direction_exact_and_a_reversal_brakes_first():
    step = np.array([0.0, 0.25, 0.0, 0.0, 0.0, 0.0])
    run = Run(servo(), Q0, lambda k, q: step if k < 600 else -step, 1500)
    run.check()
    assert ServoStatus.ACCELERATING in run.status[0]
    rising = run.scale[:50]
    assert np.all(np.diff(rising) > 0.0) and rising[0] < 0.05
    assert 0.99 < run.scale[599] <= 1.0 + 1e-12
    assert ServoStatus.REDIRECTING in run.status[600]  # the reversal: brake, then follow
    first = next(k for k in range(600, 1500) if run.scale[k] != 0.0)
    assert first > 601 and all(ServoStatus.REDIRECTING in s for s in run.status[600:first])
    assert 0.99 < run.scale[-1] <= 1.0 + 1e-12
    assert run.joint4_flips() <= 1  # the reversal's own


@pytest.mark.parametrize("timeout", [0.1, 0.0])
def test_a_command_that_stops_arriving_is_kept_for_the_timeout_then_brakes(timeout):
    step = np.array([0.0, 0.2, 0.0, 0.0, 0.0, 0.1])
    run = Run(servo(timeout=timeout), Q0, lambda k, q: step if k < 400 else None, 1200)
    run.check()
    kept = int(round(timeout / DT))
    assert all(ServoStatus.COMMAND_TIMEOUT not in s for s in run.status[: 400 + kept])
    assert np.all(run.scale[400 : 400 + kept] > 0.99)
    stopped = run.status[400 + kept :]
    assert all(ServoStatus.COMMAND_TIMEOUT in s for s in stopped)
    assert ServoStatus.DECELERATING in stopped[0]
    assert np.all(run.qdot[-100:] == 0.0)
    # the stop takes at most the time the slowest-braking joint needs from its speed
    needed = np.max(np.abs(run.qdot[399 + kept]) / run.servo.acceleration_limits)
    moving = np.flatnonzero(np.any(run.qdot[400 + kept :] != 0.0, axis=1))
    assert (moving.max() + 1) * DT <= needed + 2 * DT


def test_servo_time_from_now_timestamps():
    s = servo(timeout=0.05)
    step = np.array([0.0, 0.2, 0.0, 0.0, 0.0, 0.0])
    q = Q0.copy()
    for k in range(200):
        q = s.step(q, step, now=k * 0.002).q_next.copy()
    assert ServoStatus.COMMAND_TIMEOUT not in s.step(q, None, now=0.398 + 0.04).status
    assert ServoStatus.COMMAND_TIMEOUT in s.step(q, None, now=0.398 + 0.06).status


@pytest.mark.parametrize("turn", ["tangential", "inwards"])
def test_at_the_hold_a_tangential_or_inward_command_moves_on_at_once(turn):
    def command(k: int, q: np.ndarray) -> np.ndarray:
        if k < 2000:
            return outward(q)
        return about_shoulder(q) if turn == "tangential" else -outward(q)

    run = Run(servo(), Q0, command, 2400)
    run.check()
    assert ServoStatus.ELBOW_HOLD in run.status[1999]
    assert run.scale[1999] < 1e-6
    after = run.status[2000:]
    assert all(ServoStatus.ELBOW_HOLD not in s for s in after)
    # only the acceleration ramp: the solver's own scale b (inside the SC region) or a
    # velocity limit within 0.2 s
    assert run.scale[2000] > 0.0
    b = srsik.SingularityConsistentSolver(ARM).solve(run.q[2200], run.twist[2200]).scale
    assert run.scale[2200] > 0.99 * b or ServoStatus.VELOCITY_LIMITED in after[200]
    if turn == "tangential":  # r is kept: the wrist stays at the hold distance
        assert np.abs(run.hold[2000:]).max() < 1e-6
    assert run.joint4_flips() <= (0 if turn == "tangential" else 1)


def test_a_joint_limit_is_approached_with_the_braking_distance_and_never_passed():
    q0 = np.radians([150.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
    omega = np.array([0.0, 0.0, 1.0])  # the whole arm about the base z: joint 1 to +170 deg

    def turn(k: int, q: np.ndarray) -> np.ndarray:
        return np.concatenate([np.cross(omega, ARM.fk(q)[:3, 3]), omega])

    run = Run(servo(), q0, turn, 2000)
    run.check()
    assert run.q[:, 0].max() <= ARM.upper_limits[0]
    assert run.q_end[0] > ARM.upper_limits[0] - math.radians(2.0)
    assert any(ServoStatus.POSITION_LIMITED in s for s in run.status)
    assert np.linalg.norm(run.qdot[-1]) < 1e-3


def smooth_signal(seed: int, duration: float) -> np.ndarray:
    """(N, 6) TCP twists: each component a sum of slow sinusoids (0.05 to 0.6 Hz)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration / DT))) * DT
    frequencies = rng.uniform(0.05, 0.6, (6, 4))
    phases = rng.uniform(0.0, 2.0 * np.pi, (6, 4))
    amplitudes = np.array([0.12, 0.12, 0.12, 0.3, 0.3, 0.3])[:, None] * rng.uniform(
        0.2, 0.6, (6, 4)
    )
    waves = amplitudes[:, :, None] * np.sin(
        2.0 * np.pi * frequencies[:, :, None] * t + phases[:, :, None]
    )
    return waves.sum(axis=1).T


def test_sixty_seconds_of_random_smooth_teleoperation():
    signal = smooth_signal(3, 60.0)
    run = Run(servo(), Q0, lambda k, q: signal[k], signal.shape[0])
    run.check()
    assert run.joint4_flips() == _commanded_flips(run)
    statuses = set().union(*({f for f in ServoStatus if f in s} for s in run.status))
    assert ServoStatus.ELBOW_HOLD in statuses or ServoStatus.POSITION_LIMITED in statuses
    assert np.mean(run.exact()) > 0.95


def _commanded_flips(run: Run) -> int:
    """Sign changes of the joint-4 rate the solver itself asks for (the command's own)."""
    solver = srsik.SingularityConsistentSolver(ARM)
    pairs = zip(run.q, run.twist, strict=True)
    u4 = np.array([solver.solve(q, t).qdot[3] for q, t in pairs])
    return int(np.sum(np.diff(np.sign(u4[np.abs(u4) > 1e-12])) != 0))
