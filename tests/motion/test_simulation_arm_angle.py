"""CommandSample.arm_angle_rate through srsik.simulate: passed to the solver's solve, checked
by finite differences of the arm angle along the integrated trajectory; without it every run
is the one of the plain command vector."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model import arm_angle
from srsik.motion.simulation import simulate
from srsik.paths.commands import CommandSample, ConstantTwist

Q0 = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.2])
DIRECTION = np.array([0.6, -0.48, 0.64])
TWIST = np.concatenate([0.1 * DIRECTION, np.zeros(3)])


def _psi(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    return np.unwrap([arm_angle(arm, row) for row in q])


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize("rate", [0.3, -0.2, 0.0])
def test_a_constant_rate_turns_psi_at_that_rate(backend: str, rate: float) -> None:
    """Measured: the differences of psi match the rate to ~1e-12 rad/s (RK4 is exact for a
    linear psi(t)), the flange stays on its line to ~1e-12 m."""
    arm = srsik.SRSArm.kuka_iiwa14()
    solver = srsik.SingularityConsistentSolver(arm, backend=backend)
    command = ConstantTwist(TWIST)
    run = simulate(
        solver,
        Q0,
        lambda t, q: CommandSample(command(t, q), arm_angle_rate=rate),
        1.0,
        0.01,
        progress=False,
    )
    assert run.completed and not run.limit_active.any()
    psi = _psi(arm, run.q)
    np.testing.assert_allclose(np.diff(psi) / np.diff(run.time), rate, atol=1e-9)
    assert psi[-1] - psi[0] == pytest.approx(rate * 1.0, abs=1e-9)
    position, orientation = command.deviations(run.flange_pose[0], run.flange_pose)
    assert position.max() < 1e-10 and orientation.max() < 1e-10
    moved = (run.flange_pose[-1, :3, 3] - run.flange_pose[0, :3, 3]) @ DIRECTION
    assert moved == pytest.approx(0.1, abs=1e-9)  # b = 1 here: the flange at full speed


def test_without_a_rate_a_sample_runs_as_the_plain_vector() -> None:
    """CommandSample(value) with arm_angle_rate None gives the same trajectory, bit for bit,
    as the bare vector (the default avoidance self-motion swivels psi in both)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    runs = [
        simulate(srsik.SingularityConsistentSolver(arm), Q0, command, 0.5, 0.01, progress=False)
        for command in (lambda t, q: TWIST, lambda t, q: CommandSample(TWIST))
    ]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].qdot, runs[1].qdot)
    psi = _psi(arm, runs[0].q)
    assert abs(psi[-1] - psi[0]) > 1e-3  # the heuristic moves psi: the rate above is not idle


def test_a_solver_without_the_parameter_is_refused_naming_the_command() -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    sample = CommandSample(TWIST, arm_angle_rate=0.1)
    with pytest.raises(InvalidParameterError) as caught:
        simulate(srsik.PseudoinverseSolver(arm), Q0, lambda t, q: sample, 0.1, 0.01, progress=False)
    assert caught.value.parameter == "command"
    positioning = CommandSample(TWIST[:3], arm_angle_rate=0.1)
    with pytest.raises(InvalidParameterError) as caught:
        simulate(
            srsik.PositioningSolver(arm),
            Q0[:4],
            lambda t, q: positioning,
            0.1,
            0.01,
            progress=False,
        )
    assert caught.value.parameter == "command"


@pytest.mark.parametrize("rate", [math.nan, math.inf, "0.1", True, [0.1]])
def test_bad_arm_angle_rate_in_a_sample_is_refused(rate: object) -> None:
    with pytest.raises(InvalidParameterError) as caught:
        CommandSample(TWIST, arm_angle_rate=rate)  # type: ignore[arg-type]
    assert caught.value.parameter == "arm_angle_rate"
    assert CommandSample(TWIST, arm_angle_rate=1).arm_angle_rate == 1.0
