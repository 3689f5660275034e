"""ArmAngleInterval: the requested arm-angle rate against the feasible intervals (the ends
checked by the closed-form IK and the joint limits on either side), the wrap at +-pi, the
refusals, and the demonstration on the KUKA iiwa 14 with its real limits: along the same
constant twist the default avoidance parks a joint on its limit while the interval policy
keeps every joint away from its limits, the flange exact in both runs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.model import arm_angle
from srsik.motion.metrics import directional_errors
from srsik.paths.commands import CommandSample, ConstantTwist
from srsik.position_ik import ArmAngleInterval, branch, feasible_arm_angles, ik
from srsik.position_ik.policy import ArmAngleCommand, arc_target, arcs

ARM = srsik.SRSArm.kuka_iiwa14()
LOW, HIGH = ARM.lower_limits, ARM.upper_limits
#: Its feasible set, [(-pi, -0.875), (-0.426, pi)], is one arc through psi = pi.
Q_WRAP = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 0.2])


def _limit_distance(q: np.ndarray) -> float:
    """Smallest distance (rad) of any joint of q to its position limits (< 0 outside)."""
    return float(np.min(np.minimum(q - LOW, HIGH - q)))


def _at(q: np.ndarray, psi: float) -> np.ndarray:
    """The joints of q's pose and branch at arm angle psi (closed form)."""
    return ik(ARM, ARM.fk(q), psi, branch(ARM, q))


def _interval_and_ends(q: np.ndarray) -> tuple[float, float]:
    """The arc (start, end) holding Q_WRAP's psi, end > pi where it passes pi, with its ends
    checked against the joint limits: feasible just inside, infeasible just outside."""
    intervals = feasible_arm_angles(ARM, ARM.fk(q), branch(ARM, q))
    assert intervals[0][0] == -math.pi and intervals[-1][1] == math.pi and len(intervals) == 2
    start, end = intervals[1][0], intervals[0][1] + 2 * math.pi
    for edge, inward in ((start, 1.0), (end, -1.0)):
        assert _limit_distance(_at(q, edge + inward * 1e-4)) > 0.0
        assert _limit_distance(_at(q, edge - inward * 1e-4)) < 0.0
    return start, end


def test_far_from_the_ends_no_rate_is_requested_also_across_pi() -> None:
    start, end = _interval_and_ends(Q_WRAP)
    policy = ArmAngleInterval(ARM, margin=0.2, gain=4.0)
    for psi in (0.5, 2.0, math.pi - 1e-3, -math.pi + 1e-3, end - 2 * math.pi - 0.25):
        q = _at(Q_WRAP, psi)
        assert arm_angle(ARM, q) == pytest.approx(psi, abs=1e-9)
        assert policy.rate(q) == 0.0


@pytest.mark.parametrize("depth", [0.02, 0.1, 0.19])
def test_near_an_end_the_rate_points_inwards(depth: float) -> None:
    """At depth d < margin inside an end, the rate is gain (margin - d) towards the inside, and
    a small step along it increases the distance of the joints from their limits."""
    start, end = _interval_and_ends(Q_WRAP)
    policy = ArmAngleInterval(ARM, margin=0.2, gain=4.0)
    for edge, inward in ((start, 1.0), (end, -1.0)):
        psi = math.remainder(edge + inward * depth, 2 * math.pi)
        q = _at(Q_WRAP, psi)
        rate = policy.rate(q)
        assert rate == pytest.approx(inward * 4.0 * (0.2 - depth), rel=1e-6)
        step = 0.01 * math.copysign(1.0, rate)
        assert _limit_distance(_at(Q_WRAP, psi + step)) > _limit_distance(q)


def test_outside_every_interval_the_rate_points_to_the_nearest() -> None:
    """In the gap (-0.875, -0.426) joints are outside their limits; the rate aims margin
    inside the nearer end, the short way."""
    start, end = _interval_and_ends(Q_WRAP)
    gap_low, gap_high = end - 2 * math.pi, start
    policy = ArmAngleInterval(ARM, margin=0.1, gain=2.0)
    for psi in (gap_low + 0.05, gap_high - 0.05, 0.5 * (gap_low + gap_high) + 0.01):
        q = _at(Q_WRAP, psi)
        assert _limit_distance(q) < 0.0
        if psi - gap_low < gap_high - psi:
            expected = -2.0 * (psi - gap_low + 0.1)
        else:
            expected = 2.0 * (gap_high - psi + 0.1)
        assert policy.rate(q) == pytest.approx(expected, rel=1e-9)


def test_a_narrow_interval_is_aimed_at_its_middle() -> None:
    assert arc_target([(0.0, 0.3)], 0.05, 0.2) == pytest.approx(0.1)
    assert arc_target([(0.0, 0.3)], 0.29, 0.2) == pytest.approx(-0.14)
    assert arc_target([(0.0, 0.3)], 0.15, 0.2) == 0.0
    # Across the wrap: the arc (3.0, 0.5) runs to 3.5 - 2 pi = -2.783.
    end = 3.5 - 2 * math.pi
    assert arc_target([(3.0, 0.5)], -2.8, 0.1) == pytest.approx(end - 0.1 + 2.8)
    assert arc_target([(3.0, 0.5)], 3.05, 0.1) == pytest.approx(0.05)
    assert arc_target([(3.0, 0.5)], -2.0, 0.1) == pytest.approx(-(-2.0 - end + 0.1))
    assert arc_target([(-1.0, 0.2), (2.0, 1.0)], 1.5, 0.3) == pytest.approx(0.8)
    assert arc_target([], 0.0, 0.1) is None
    assert arcs([(-math.pi, -1.0), (2.0, math.pi)]) == [(2.0, pytest.approx(2 * math.pi - 3.0))]
    assert arcs([(-math.pi, math.pi)]) == [(-math.pi, 2 * math.pi)]


def test_an_empty_or_whole_set_makes_no_request_and_max_rate_clips() -> None:
    elbow_out = Q_WRAP.copy()
    elbow_out[3] = HIGH[3] + 0.1  # joint 4 does not depend on psi: no feasible arm angle
    assert feasible_arm_angles(ARM, ARM.fk(elbow_out), branch(ARM, elbow_out)) == []
    assert ArmAngleInterval(ARM).rate(elbow_out) is None  # the solver's own policy acts
    free = dataclasses.replace(ARM, position_limits=None)
    assert ArmAngleInterval(free).intervals(Q_WRAP) == [(-math.pi, math.pi)]
    assert ArmAngleInterval(free).rate(Q_WRAP) is None
    start, _ = _interval_and_ends(Q_WRAP)
    q = _at(Q_WRAP, start + 0.01)
    assert ArmAngleInterval(ARM, margin=0.3, gain=10.0, max_rate=0.5).rate(q) == 0.5
    assert ArmAngleInterval(ARM, margin=0.3, gain=10.0).rate(q) == pytest.approx(2.9)


@pytest.mark.parametrize(
    ("keyword", "value"),
    [
        ("margin", -0.1),
        ("margin", math.pi),
        ("margin", math.nan),
        ("margin", "0.2"),
        ("gain", 0.0),
        ("gain", -1.0),
        ("gain", math.inf),
        ("gain", True),
        ("max_rate", 0.0),
        ("max_rate", -1.0),
        ("max_rate", math.nan),
    ],
)
def test_bad_parameters_are_refused_naming_them(keyword: str, value: object) -> None:
    with pytest.raises(InvalidParameterError) as caught:
        ArmAngleInterval(ARM, **{keyword: value})  # type: ignore[arg-type]
    assert caught.value.parameter == keyword


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(InvalidParameterError) as caught:
        ArmAngleInterval("iiwa")  # type: ignore[arg-type]
    assert caught.value.parameter == "arm"
    policy = ArmAngleInterval(ARM)
    with pytest.raises(InvalidInputError) as caught_input:
        policy.rate(np.zeros(6))
    assert caught_input.value.argument == "q"
    with pytest.raises(InvalidParameterError) as caught:
        policy.command(42)  # type: ignore[arg-type]
    assert caught.value.parameter == "command"
    with pytest.raises(InvalidParameterError) as caught:
        ArmAngleCommand("policy", ConstantTwist(np.zeros(6)))  # type: ignore[arg-type]
    assert caught.value.parameter == "policy"
    twice = policy.command(lambda t, q: CommandSample(np.zeros(6), arm_angle_rate=0.1))
    with pytest.raises(InvalidParameterError) as caught:
        twice(0.0, Q_WRAP)
    assert caught.value.parameter == "command"


def test_the_command_carries_the_rate_and_keeps_the_path() -> None:
    policy = ArmAngleInterval(ARM, margin=0.2, gain=4.0)
    inner = ConstantTwist([0.1, 0.0, 0.0, 0.0, 0.0, 0.2])
    command = policy.command(inner)
    start, _ = _interval_and_ends(Q_WRAP)
    for q in (Q_WRAP, _at(Q_WRAP, start + 0.05)):
        sample = command(0.0, q)
        np.testing.assert_array_equal(sample.value, inner.twist)
        assert sample.arm_angle_rate == policy.rate(q)
    assert command(0.0, _at(Q_WRAP, start + 0.05)).arm_angle_rate > 0.0
    pose = ARM.fk(Q_WRAP)
    np.testing.assert_array_equal(
        command.reference_pose(pose, 0.3), inner.reference_pose(pose, 0.3)
    )
    radial = policy.command(lambda t, q: CommandSample(np.ones(3), 0.25))(0.0, Q_WRAP)
    assert radial.radial_velocity_over_s4 == 0.25 and radial.arm_angle_rate == 0.0


#: The demonstration (examples/arm_angle_within_limits.py; found by a seeded search over
#: starts within 70 % of the limits and constant twists of 0.1 m/s and 0.2 rad/s).
DEMO_Q0 = np.array([1.526, 0.387, 1.289, -0.464, 0.181, -0.891, 2.122])
DEMO_TWIST = np.array([0.093, -0.006, -0.036, 0.033, -0.043, 0.193])


def _end_distance(q: np.ndarray) -> float:
    """Distance (rad) of psi from the nearest end of the feasible set (the +-pi cut is none)."""
    psi = arm_angle(ARM, q)
    intervals = feasible_arm_angles(ARM, ARM.fk(q), branch(ARM, q))
    assert any(low <= psi <= high for low, high in intervals)  # inside the set
    ends = [x for pair in intervals for x in pair if abs(x) != math.pi]
    return min(abs(math.remainder(psi - end, 2 * math.pi)) for end in ends)


def test_the_interval_policy_keeps_off_the_limit_the_default_parks_on() -> None:
    """Measured (RK4, 5 ms, 3 s): the default avoidance swivels psi from 0.86 down to 0.49 rad
    and joint 7 sits within 1e-3 rad of its limit for 0.75 s (closest 5.4e-7 rad) with b = 1;
    the policy pushes psi up ahead of the moving infeasible band (0.86 -> 2.03 rad), every joint
    stays >= 0.31 rad from its limits and psi >= 0.41 rad from the set's ends (margin 0.5 less the
    feedback's lag behind the moving end). In both runs the
    flange moves at b = 1 with directional errors ~2e-15 rad and stays within 4e-11 m, 3e-10 rad
    of the commanded curve."""
    command = ConstantTwist(DEMO_TWIST)
    policy = ArmAngleInterval(ARM, margin=0.5, gain=10.0)
    runs = [
        srsik.simulate(
            srsik.SingularityConsistentSolver(ARM), DEMO_Q0, c, 3.0, 5e-3, progress=False
        )
        for c in (command, policy.command(command))
    ]
    for run in runs:
        assert run.completed and np.all(run.scale == 1.0)
        errors = directional_errors(run)
        assert errors["linear"].max_against_scaled < 1e-12
        assert errors["angular"].max_against_scaled < 1e-12
        position, orientation = command.deviations(run.flange_pose[0], run.flange_pose)
        assert position.max() < 1e-9 and orientation.max() < 1e-8
    distance = [np.minimum(run.q - LOW, HIGH - run.q) for run in runs]
    nearest = [d.min(axis=1) for d in distance]
    parked = nearest[0][:-1] < 1e-3
    assert np.diff(runs[0].time)[parked].sum() >= 0.7
    assert nearest[0].min() < 1e-5 and np.argmin(distance[0].min(axis=0)) == 6
    assert nearest[1].min() > 0.3
    psi = [np.unwrap([arm_angle(ARM, q) for q in run.q]) for run in runs]
    assert psi[0].min() < psi[0][0] - 0.3 and psi[1][-1] > psi[1][0] + 1.0
    assert min(_end_distance(q) for q in runs[1].q) > 0.4


def test_where_the_branch_is_undefined_no_rate_is_requested_and_a_run_goes_on() -> None:
    """A home pose with q6 = 0 (the wrist branch undefined) or q2 = 0: the policy makes no
    request (None), the command's samples carry none, and simulate runs from there with the
    solver's own joint-limit policy."""
    policy = ArmAngleInterval(ARM)
    for joint in (1, 5):
        q = Q_WRAP.copy()
        q[joint] = 0.0
        assert policy.rate(q) is None
        command = policy.command(srsik.ConstantTwist([0.02, 0.0, 0.01, 0.0, 0.0, 0.05]))
        assert command(0.0, q).arm_angle_rate is None
        run = srsik.simulate(srsik.SingularityConsistentSolver(ARM), q, command, 0.2, 1e-2)
        assert run.completed
