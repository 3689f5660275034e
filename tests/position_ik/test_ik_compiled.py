"""The compiled backend of srsik.position_ik (srsik._kernels.ik_kernels) against the NumPy
reference: ik, ik_all, feasible_arm_angles and ik_batch on every preset to 1e-12, rows without an
answer with the same status, the refusals the same errors, the batch the same on 1 and 2 threads."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, PRESETS, random_configurations
from srsik._validation import POSE_TOLERANCE
from srsik.exceptions import InvalidInputError, InvalidParameterError, SrsikError
from srsik.model.rotations import exp_so3
from srsik.position_ik import BRANCHES, arm_angle, feasible_arm_angles, ik, ik_all, ik_batch
from srsik.position_ik.compiled import BRANCH_NUMBERS, TOLERANCE_MARGIN, kernels, parameters

TOOL = np.eye(4)
TOOL[:3, :3] = exp_so3(np.array([-0.4, 0.2, 0.7]))
TOOL[:3, 3] = [0.02, 0.04, 0.11]


def boxed(base: srsik.SRSArm, rng: np.random.Generator) -> srsik.SRSArm:
    """``base`` with random joint limits (narrow to more than a full turn, some infinite)."""
    middle = rng.uniform(-math.pi, math.pi, 7)
    half = rng.choice([0.2, 1.0, 2.0, 2.9, 4.0], size=7)
    lower, upper = middle - half, middle + half
    lower[rng.uniform(size=7) < 0.1] = -math.inf
    limits = tuple(zip(lower, upper, strict=True))
    return dataclasses.replace(base, position_limits=limits, velocity_limits=None)


_RNG = np.random.default_rng(71)
ARMS = {
    **PRESETS,
    "iiwa14_tool": srsik.SRSArm.kuka_iiwa14().with_tool(TOOL),
    "mapped_tool": MAPPED.with_tool(TOOL),
    "mapped_boxed": boxed(MAPPED, _RNG),
    "paper_boxed": boxed(srsik.SRSArm.paper(), _RNG),
}


def cases(arm: srsik.SRSArm, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses (count, 4, 4) of random configurations (inside the limits where the arm has
    them) and their arm angles (count,)."""
    q = random_configurations(count, seed=seed)
    if arm.position_limits is not None:
        low = np.clip(arm.lower_limits, -4.0, 4.0)
        q = np.random.default_rng(seed).uniform(low, np.clip(arm.upper_limits, low, 4.0), q.shape)
    return arm.fk_batch(q), np.array([arm_angle(arm, row) for row in q])


def without_answer(arm: srsik.SRSArm) -> tuple[np.ndarray, np.ndarray]:
    """Poses with no answer on branch (1, 1, 1) for each reason, and a reachable one. The
    positions are of the model wrist centre; a pose is mapped to the world like arm.fk does."""
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    reach, inner = arm.d_se + arm.d_ew, abs(arm.d_se - arm.d_ew)
    wrists = [
        shoulder + [1.1 * reach, 0.0, 0.1],  # out of reach
        shoulder + [0.5 * inner, 0.0, 0.0] if inner > 0 else shoulder + [1e-3, 0, 0],
        shoulder,  # the wrist centre at the shoulder
        shoulder + [0.0, 0.0, 0.5 * reach],  # on the joint-1 axis
        shoulder + [reach, 0.0, 0.0],  # elbow straight
    ]
    model = []
    for wrist in wrists:
        pose = np.eye(4)
        pose[:3, 3] = wrist + [0.0, 0.0, arm.d_wf]
        model.append(pose)
    singular = np.array([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0])  # model q2 = 0
    poses = [_world(arm, pose) for pose in model]
    robot = np.array(arm.joint_signs) * (singular - np.array(arm.joint_offsets))
    poses += [arm.fk(robot), arm.fk(random_configurations(1, seed=72)[0])]
    psi = np.array([0.3] * 5 + [arm_angle(arm, robot), 0.3])
    return np.array(poses), psi


def _world(arm: srsik.SRSArm, model_flange: np.ndarray) -> np.ndarray:
    """The world TCP pose of a model flange pose (base pose, tip rotation, tool)."""
    pose = model_flange.copy()
    if arm.tip_rotation is not None:
        pose[:3, :3] = pose[:3, :3] @ np.array(arm.tip_rotation)
    if arm.base_pose is not None:
        pose = np.array(arm.base_pose) @ pose
    if arm.tool_pose is not None:
        pose = pose @ np.array(arm.tool_pose)
    return pose


def tolerance(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    """1e-12 rad per row of robot angles q (n, 7), more near the sets where joint 2 or 6 is at
    sin = 0: there q1, q3 (q5, q7) are atan2 of entries of size |sin q2| (|sin q6|), and the
    round-off of those entries (~1e-16) turns into ~1e-16 / |sin q2| rad."""
    model = np.array(arm.joint_signs) * q + np.array(arm.joint_offsets)
    span = np.min(np.abs(np.sin(model[:, [1, 5]])), axis=1)
    return (1e-12 * np.maximum(1.0, 1e-2 / span))[:, None]


def outcome(function, *args, **kwargs):
    """function(*args, **kwargs), or the error's (type, argument, reason)."""
    try:
        return function(*args, **kwargs)
    except SrsikError as error:
        return (type(error), getattr(error, "argument", None), getattr(error, "reason", None))


@pytest.mark.parametrize("name", list(ARMS))
def test_batch_compiled_equals_numpy(name):
    arm = ARMS[name]
    poses, psi = cases(arm, 400, seed=73)
    odd_poses, odd_psi = without_answer(arm)
    poses, psi = np.concatenate([poses, odd_poses]), np.concatenate([psi, odd_psi])
    reasons = set()
    for signs in BRANCHES:
        compiled = ik_batch(arm, poses, psi, signs, backend="compiled")
        reference = ik_batch(arm, poses, psi, signs, backend="numpy")
        assert np.array_equal(compiled.status, reference.status)
        assert np.array_equal(np.isnan(compiled.q), np.isnan(reference.q))
        ok = reference.ok
        error = np.abs(compiled.q[ok] - reference.q[ok])
        assert np.all(error <= tolerance(arm, reference.q[ok]))
        reasons |= set(reference.reasons())
    # Every reason of a pose, and the shoulder singularity, is among the rows compared.
    expected = {"ok", "out_of_reach", "wrist_at_shoulder", "reference_plane_undefined"}
    expected |= {"shoulder_singular"}
    if arm.base_pose is None:  # else the mapped wrist centre is off the boundary by round-off
        expected |= {"elbow_straight"}
    assert expected <= reasons


@pytest.mark.parametrize("name", list(ARMS))
def test_one_pose_compiled_equals_numpy(name):
    arm = ARMS[name]
    poses, psi = cases(arm, 40, seed=74)
    odd_poses, odd_psi = without_answer(arm)
    for pose, angle in zip(np.concatenate([poses, odd_poses]), [*psi, *odd_psi], strict=True):
        angle = float(angle)
        for signs in BRANCHES[::3]:
            compiled = outcome(ik, arm, pose, angle, signs, backend="compiled")
            reference = outcome(ik, arm, pose, angle, signs, backend="numpy")
            if isinstance(reference, tuple):
                assert compiled == reference
            else:
                assert np.all(np.abs(compiled - reference) <= tolerance(arm, reference[None]))
        compiled = outcome(ik_all, arm, pose, angle, backend="compiled")
        reference = outcome(ik_all, arm, pose, angle, backend="numpy")
        if isinstance(reference, tuple):
            assert compiled == reference
            continue
        assert [s for s, _ in compiled] == [s for s, _ in reference]
        for (_, a), (_, b) in zip(compiled, reference, strict=True):
            assert np.all(np.abs(a - b) <= tolerance(arm, b[None]))


@pytest.mark.parametrize(
    "name", ["kuka_iiwa14", "kuka_iiwa7", "kuka_lwr4", "iiwa14_tool", "mapped_boxed", "paper_boxed"]
)
def test_intervals_compiled_equal_numpy(name):
    arm = ARMS[name]
    poses, _ = cases(arm, 30, seed=75)
    odd_poses, _ = without_answer(arm)
    nonempty = 0
    for pose in np.concatenate([poses, odd_poses]):
        for signs in BRANCHES:
            compiled = outcome(feasible_arm_angles, arm, pose, signs, backend="compiled")
            reference = outcome(feasible_arm_angles, arm, pose, signs, backend="numpy")
            if isinstance(reference, tuple):
                assert compiled == reference
                continue
            assert len(compiled) == len(reference)
            if reference:
                nonempty += 1
                assert np.max(np.abs(np.subtract(compiled, reference))) <= 1e-12
    assert nonempty >= 10


def test_singular_arm_angle_leaves_branches_out_alike():
    arm = srsik.SRSArm.paper()
    q = np.array([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0])
    pose, psi = arm.fk(q), arm_angle(arm, q)
    compiled = ik_all(arm, pose, psi, backend="compiled")
    reference = ik_all(arm, pose, psi, backend="numpy")
    assert [s for s, _ in compiled] == [s for s, _ in reference]
    assert len(reference) < 8


def test_refusals_and_inputs_the_kernels_do_not_take():
    arm = ARMS["mapped_tool"]
    poses, psi = cases(arm, 6, seed=76)
    bad = poses.copy()
    bad[2, 0, 0] += 1e-3  # not a rotation
    with pytest.raises(InvalidInputError) as info:
        ik_batch(arm, bad, psi, (1, 1, 1), backend="compiled")
    assert info.value.argument == "poses[2]"
    bad[2, 0, 0], bad[4, 1, 3] = poses[2, 0, 0], np.nan
    with pytest.raises(InvalidInputError) as info:
        ik_batch(arm, bad, psi, (1, 1, 1), backend="compiled")
    assert info.value.argument.startswith("poses")
    # A rotation error just below srsik's tolerance: the kernels leave it to the reference
    # check, which takes it.
    edge = poses.copy()
    edge[1, :3, :3] *= 1.0 + 0.49999975 * POSE_TOLERANCE
    rotation = edge[1, :3, :3]
    error = np.max(np.abs(rotation @ rotation.T - np.eye(3)))
    assert (1.0 - TOLERANCE_MARGIN) * POSE_TOLERANCE < error <= POSE_TOLERANCE
    compiled = ik_batch(arm, edge, psi, (1, -1, 1), backend="compiled")
    reference = ik_batch(arm, edge, psi, (1, -1, 1), backend="numpy")
    assert compiled.ok.all() and np.max(np.abs(compiled.q - reference.q)) <= 1e-12
    a = ik(arm, edge[1], float(psi[1]), (1, -1, 1), backend="compiled")
    assert np.max(np.abs(a - reference.q[1])) <= 1e-12
    # Lists, ints and NumPy arrays as inputs: the same answer as the fast path.
    fast = ik(arm, poses[0], float(psi[0]), (-1, 1, -1))
    slow = ik(arm, poses[0].tolist(), psi[0].item(), [-1, 1, -1])
    assert np.max(np.abs(slow - fast)) <= 1e-12
    for call in (
        lambda: ik(arm, poses[0], 0.1, (1, 1, 1), backend="fast"),
        lambda: ik_all(arm, poses[0], 0.1, backend=None),
        lambda: feasible_arm_angles(arm, poses[0], (1, 1, 1), backend=3),
        lambda: ik_batch(arm, poses, psi, (1, 1, 1), backend="c"),
        lambda: ik_batch(arm, poses, psi, (1, 1, 1), threads=0),
        lambda: ik_batch(arm, poses, psi, (1, 1, 1), backend="numpy", threads=1.5),
    ):
        with pytest.raises(InvalidParameterError):
            call()
    for call in (
        lambda: ik(arm, poses[0], math.inf, (1, 1, 1)),
        lambda: ik(arm, poses[0], 0.1, (1, True, 1)),
        lambda: ik_all(arm, poses[0] * np.nan, 0.1),
        lambda: feasible_arm_angles(arm, bad[4], (1, 1, 1)),
    ):
        with pytest.raises(InvalidInputError):
            call()


def test_batch_threads_give_the_same_bits():
    arm = ARMS["iiwa14_tool"]
    poses, psi = cases(arm, 3000, seed=77)
    one = ik_batch(arm, poses, psi, (1, 1, -1), backend="compiled", threads=1)
    two = ik_batch(arm, poses, psi, (1, 1, -1), backend="compiled", threads=2)
    auto = ik_batch(arm, poses, psi, (1, 1, -1), backend="compiled")
    assert np.array_equal(one.q, two.q) and np.array_equal(one.q, auto.q)
    assert np.array_equal(one.status, two.status)
    serial_q, serial_status = np.empty((len(poses), 7)), np.empty(len(poses), dtype=np.int8)
    number = BRANCH_NUMBERS[(1, 1, -1)]
    kernels().ik_rows_serial(poses, psi, number, parameters(arm), serial_q, serial_status)
    assert np.array_equal(serial_q, one.q) and np.array_equal(serial_status, one.status)
