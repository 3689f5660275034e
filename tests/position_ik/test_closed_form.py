"""The closed-form IK: round trips through the forward kinematics, the eight branches, the
wrapping into the limits, and an independent numerical IK that finds nothing it misses."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.optimize import least_squares

import srsik
from conftest import MAPPED, PRESETS, random_configurations
from srsik.model.rotations import exp_so3
from srsik.position_ik import BRANCHES, arm_angle, branch, feasible_arm_angles, ik, ik_all

TOOL = np.eye(4)
TOOL[:3, :3] = exp_so3(np.array([0.3, -0.5, 0.2]))
TOOL[:3, 3] = [0.03, -0.05, 0.12]

ARMS = {
    **PRESETS,
    "mapped": MAPPED,
    "iiwa14_tool": srsik.SRSArm.kuka_iiwa14().with_tool(TOOL),
    "mapped_tool": MAPPED.with_tool(TOOL),
}


def angle_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| modulo 2 pi, rad."""
    return float(np.max(np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))))


def pose_error(arm: srsik.SRSArm, q: np.ndarray, pose: np.ndarray) -> float:
    """Largest entry of fk(q) - pose (rotation entries and metres)."""
    return float(np.max(np.abs(arm.fk(q) - pose)))


@pytest.mark.parametrize("name", list(ARMS))
def test_round_trip(name):
    arm = ARMS[name]
    worst_q = worst_pose = 0.0
    for q in random_configurations(200, seed=11):
        pose = arm.fk(q)
        solution = ik(arm, pose, arm_angle(arm, q), branch(arm, q))
        worst_q = max(worst_q, angle_error(solution, q))
        worst_pose = max(worst_pose, pose_error(arm, solution, pose))
    assert worst_q <= 1e-9
    assert worst_pose <= 1e-10


@pytest.mark.parametrize("name", list(ARMS))
def test_all_eight(name):
    arm = ARMS[name]
    for q in random_configurations(25, seed=12):
        pose, psi = arm.fk(q), arm_angle(arm, q)
        solutions = ik_all(arm, pose, psi)
        assert [signs for signs, _ in solutions] == list(BRANCHES)
        for signs, solution in solutions:
            assert pose_error(arm, solution, pose) <= 1e-10
            assert angle_error(arm_angle(arm, solution), psi) <= 1e-9
            assert branch(arm, solution) == signs
            # The same elbow point (the arm angle fixes it), by the forward kinematics.
            assert np.allclose(arm.elbow(solution), arm.elbow(q), atol=1e-10)
        for (_, a), (_, b) in itertools.combinations(solutions, 2):
            assert angle_error(a, b) > 1e-6
        # The configuration itself is one of them.
        assert min(angle_error(s, q) for _, s in solutions) <= 1e-9


def test_arm_angle_turns_the_elbow_about_the_shoulder_wrist_line():
    """ik at psi + delta: the elbow is the old one turned by delta (right-handed) about the
    shoulder-wrist direction, the pose unchanged (Rodrigues' formula, forward kinematics)."""
    for name in ("paper", "mapped", "iiwa14_tool"):
        arm = ARMS[name]
        turns = np.linspace(-3, 3, 20)
        for q, delta in zip(random_configurations(20, seed=13), turns, strict=True):
            pose, psi, signs = arm.fk(q), arm_angle(arm, q), branch(arm, q)
            moved = ik(arm, pose, psi + delta, signs)
            shoulder, wrist = arm.shoulder, arm.wrist_center(q)
            axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
            expected = shoulder + exp_so3(delta * axis) @ (arm.elbow(q) - shoulder)
            assert np.allclose(arm.elbow(moved), expected, atol=1e-10)
            assert pose_error(arm, moved, pose) <= 1e-10
            assert angle_error(arm_angle(arm, moved), psi + delta) <= 1e-9
            assert branch(arm, moved) == signs


def test_joints_wrapped_into_the_limits():
    """Limits that hold no principal value of some angles: the answer is shifted by 2 pi
    into them, and is the same configuration."""
    limits = (
        (0.0, 2 * math.pi),
        (-2.0, 2.0),
        (-7.0, -0.5),
        (-3.0, 3.0),
        (1.0, 6.0),
        (-3, 3),
        (-4, 4),
    )
    arm = srsik.SRSArm(d_bs=0.3, d_se=0.4, d_ew=0.35, d_wf=0.1, position_limits=limits)
    lower, upper = arm.lower_limits, arm.upper_limits
    for q in random_configurations(100, seed=14):
        solution = ik(arm, arm.fk(q), arm_angle(arm, q), branch(arm, q))
        assert angle_error(solution, q) <= 1e-9
        # Inside wherever some 2 pi shift is (checked by brute force over shifts).
        for j in range(7):
            shifts = solution[j] + 2 * math.pi * np.arange(-3, 4)
            if np.any((shifts >= lower[j]) & (shifts <= upper[j])):
                assert lower[j] <= solution[j] <= upper[j]
            else:
                assert -math.pi < solution[j] <= math.pi


def _numerical_solutions(arm, pose, elbow, seeds):
    """Solutions of fk(q) = pose with the elbow at ``elbow`` (scipy least squares from the
    seeds): the pose and the elbow point alone, nothing of the closed form."""

    def residual(q):
        current = arm.fk(q)
        rotation = current[:3, :3].T @ pose[:3, :3] - np.eye(3)
        return np.concatenate(
            [current[:3, 3] - pose[:3, 3], rotation.ravel(), arm.elbow(q) - elbow]
        )

    found = []
    for seed in seeds:
        result = least_squares(residual, seed, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(residual(result.x))) <= 1e-11:
            found.append(result.x)
    return found


@pytest.mark.parametrize("name", ["paper", "kuka_iiwa14", "mapped_tool"])
def test_numerical_ik_finds_nothing_missed(name):
    arm = ARMS[name]
    rng = np.random.default_rng(15)
    for q in random_configurations(3, seed=16):
        pose, psi = arm.fk(q), arm_angle(arm, q)
        closed = [s for _, s in ik_all(arm, pose, psi)]
        found = _numerical_solutions(arm, pose, arm.elbow(q), rng.uniform(-np.pi, np.pi, (60, 7)))
        assert len(found) >= 20  # the search does converge
        for solution in found:
            assert min(angle_error(solution, c) for c in closed) <= 1e-6
        # and it reaches most of the eight from 60 seeds
        reached = {min(range(8), key=lambda i: angle_error(s, closed[i])) for s in found}
        assert len(reached) >= 6


def test_a_joint_without_a_lower_limit_is_shifted_below_its_upper_one():
    """Joint 7 limited only from above, at 1 rad: a principal value above it is moved down by
    2 pi (inside), on both backends, and feasible_arm_angles counts it as inside."""
    arm = dataclasses.replace(
        srsik.SRSArm.kuka_iiwa14(),
        position_limits=tuple([(-3.0, 3.0)] * 6 + [(-math.inf, 1.0)]),
    )
    q = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.7, 2.5])
    pose, psi, signs = arm.fk(q), arm_angle(arm, q), branch(arm, q)
    for backend in ("numpy", "compiled"):
        solution = ik(arm, pose, psi, signs, backend=backend)
        assert solution[6] == pytest.approx(2.5 - 2 * math.pi, abs=1e-9)
        intervals = feasible_arm_angles(arm, pose, signs, backend=backend)
        assert any(low <= psi <= high for low, high in intervals)
