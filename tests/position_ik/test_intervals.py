"""The feasible arm-angle intervals against dense sampling of the closed form, the narrow-box
case, the undefined points and the wrap at +-pi."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, random_configurations
from srsik.position_ik import arm_angle, branch, feasible_arm_angles, ik
from srsik.position_ik.closed_form import self_motion

#: Samples closer than this (rad of psi) to an interval end may fall on either side: the ends
#: are roots of the limit-crossing equations, exact to ~1e-15, ~sqrt(eps) at a tangency.
MARGIN = 1e-7
SAMPLES = 20001


def inside_by_shift(theta: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Whether every joint of each row has some 2 pi shift in [lower, upper] (brute force)."""
    shifts = 2 * math.pi * np.arange(-3, 4)
    moved = theta[:, :, None] + shifts
    return np.all(np.any((moved >= lower[:, None]) & (moved <= upper[:, None]), axis=2), axis=1)


def sampled_feasibility(arm, pose, signs, psi):
    """Joint angles of the branch at every psi (checked against fk, and against the public ik
    on a subset), and whether each is inside the limits."""
    theta, _ = self_motion(arm, pose, signs).robot_joints(psi)
    assert np.max(np.abs(arm.fk_batch(theta) - pose)) <= 1e-9
    for k in range(0, len(psi), 997):
        assert np.allclose(ik(arm, pose, psi[k], signs), theta[k], atol=1e-12)
    return inside_by_shift(theta, arm.lower_limits, arm.upper_limits)


def check_against_samples(arm, pose, signs):
    intervals = feasible_arm_angles(arm, pose, signs)
    psi = np.linspace(-math.pi, math.pi, SAMPLES)
    feasible = sampled_feasibility(arm, pose, signs, psi)
    member = np.zeros(SAMPLES, dtype=bool)
    for low, high in intervals:
        assert -math.pi <= low < high <= math.pi
        member |= (psi >= low) & (psi <= high)
    ends = np.array([end for interval in intervals for end in interval] + [np.inf])
    near = np.min(np.abs(psi[:, None] - ends[None, :]), axis=1) <= MARGIN
    assert np.all((feasible == member) | near)
    assert all(a[1] <= b[0] for a, b in zip(intervals, intervals[1:], strict=False))
    return intervals, feasible


def random_box_arm(base: srsik.SRSArm, q: np.ndarray, rng) -> srsik.SRSArm:
    """``base`` with random joint boxes around q (some narrow, some wide, one a full turn)."""
    widths = rng.choice([0.05, 0.3, 1.0, 2.0, 3.0, 7.0], size=(7, 2))
    lower, upper = q - widths[:, 0] * rng.uniform(0, 1, 7), q + widths[:, 1] * rng.uniform(0, 1, 7)
    upper = np.maximum(upper, lower + 1e-3)
    limits = tuple(zip(lower, upper, strict=True))
    return dataclasses.replace(base, position_limits=limits, velocity_limits=None)


@pytest.mark.parametrize("preset", ["kuka_iiwa14", "kuka_iiwa7", "kuka_lwr4"])
def test_preset_limits_against_dense_sampling(preset):
    arm = getattr(srsik.SRSArm, preset)()
    rng = np.random.default_rng(31)
    nonempty = 0
    for _ in range(15):
        q = rng.uniform(arm.lower_limits, arm.upper_limits)
        pose = arm.fk(q)
        for signs in ((1, 1, 1), (-1, 1, -1), branch(arm, q)):
            intervals, feasible = check_against_samples(arm, pose, signs)
            nonempty += bool(intervals)
        assert any(lo <= arm_angle(arm, q) <= hi for lo, hi in intervals)
    assert nonempty >= 15


@pytest.mark.parametrize("base", [srsik.SRSArm.paper(), MAPPED], ids=["paper", "mapped"])
def test_random_boxes_against_dense_sampling(base):
    rng = np.random.default_rng(32)
    for q in random_configurations(20, seed=33):
        arm = random_box_arm(base, q, rng)
        pose = arm.fk(q)
        intervals, _ = check_against_samples(arm, pose, branch(arm, q))
        assert any(lo <= arm_angle(arm, q) <= hi for lo, hi in intervals)
        check_against_samples(arm, pose, (-1, -1, -1))


@pytest.mark.parametrize("base", [srsik.SRSArm.kuka_iiwa14(), MAPPED], ids=["iiwa14", "mapped"])
def test_narrow_box(base):
    """Limits q +- 1e-4 rad: a non-empty set containing q's arm angle, and tiny."""
    for q in random_configurations(30, seed=34):
        box = tuple((x - 1e-4, x + 1e-4) for x in q)
        arm = dataclasses.replace(base, position_limits=box, velocity_limits=None)
        psi = arm_angle(arm, q)
        intervals = feasible_arm_angles(arm, arm.fk(q), branch(arm, q))
        assert len(intervals) in (1, 2)  # 2: split at +-pi
        assert any(lo < psi < hi for lo, hi in intervals)
        assert sum(hi - lo for lo, hi in intervals) < 0.1


def test_no_limits_whole_circle():
    arm = srsik.SRSArm.paper()
    for q in random_configurations(10, seed=35):
        for signs in ((1, 1, 1), (1, -1, -1)):
            assert feasible_arm_angles(arm, arm.fk(q), signs) == [(-math.pi, math.pi)]


def test_full_turn_limits_whole_circle_and_elbow_out_of_range_empty():
    q = np.array([0.1, 0.5, 0.3, 1.0, -0.2, 0.7, 0.0])
    wide = srsik.SRSArm(position_limits=[(-4.0, 4.0)] * 7)
    assert feasible_arm_angles(wide, wide.fk(q), (1, 1, 1)) == [(-math.pi, math.pi)]
    limits = [(-4.0, 4.0)] * 3 + [(0.0, 0.5)] + [(-4.0, 4.0)] * 3  # q4 = 1.0 outside
    narrow = srsik.SRSArm(position_limits=limits)
    assert feasible_arm_angles(narrow, narrow.fk(q), (1, 1, 1)) == []
    assert feasible_arm_angles(narrow, narrow.fk(q), (1, -1, 1)) == []  # q4 = -1.0


def test_undefined_branch_point_splits_the_circle():
    """Model q2 = 0: at this arm angle the elbow is on the joint-1 axis, the shoulder sign is
    undefined; without limits the set is the circle minus that point."""
    arm = srsik.SRSArm(d_bs=0.3, d_se=0.4, d_ew=0.35, d_wf=0.1)
    q = np.array([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0])
    psi = arm_angle(arm, q)
    for shoulder in (1, -1):
        intervals = feasible_arm_angles(arm, arm.fk(q), (shoulder, 1, 1))
        ends = [end for interval in intervals for end in interval]
        assert min(abs(end - psi) for end in ends) <= 1e-9
        assert sum(hi - lo for lo, hi in intervals) == pytest.approx(2 * math.pi, abs=1e-12)


def test_wrap_at_pi_splits():
    """A box around a configuration with psi near pi: one piece ends at pi, one starts at -pi,
    both feasible by sampling just inside."""
    base = srsik.SRSArm.paper()
    q0 = np.array([0.4, 0.8, 0.3, 1.1, -0.2, 0.7, 0.0])
    q = ik(base, base.fk(q0), math.pi - 0.01, branch(base, q0))
    arm = srsik.SRSArm(position_limits=tuple((x - 0.2, x + 0.2) for x in q), **_lengths(base))
    intervals = feasible_arm_angles(arm, arm.fk(q), branch(arm, q))
    assert intervals[0][0] == -math.pi and intervals[-1][1] == math.pi
    check_against_samples(arm, arm.fk(q), branch(arm, q))


def _lengths(arm):
    return {"d_bs": arm.d_bs, "d_se": arm.d_se, "d_ew": arm.d_ew, "d_wf": arm.d_wf}
