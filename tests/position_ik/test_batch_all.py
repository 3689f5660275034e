"""ik_all_batch and feasible_arm_angles_batch, both backends, row by row against the per-pose
ik_all and feasible_arm_angles (NumPy reference) on every preset, the mapped arm with a tool and
random joint boxes: reachable and unreachable poses (the same reasons), the same bits on 1 and
2 threads, and the refusals."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, PRESETS, random_configurations
from srsik._validation import POSE_TOLERANCE
from srsik.exceptions import InvalidParameterError, SrsikError, UnreachableError
from srsik.model.rotations import exp_so3
from srsik.position_ik import BRANCHES, arm_angle, feasible_arm_angles, ik_all
from srsik.position_ik import compiled as compiled_module
from srsik.position_ik.batch import (
    STATUS,
    feasible_arm_angles_batch,
    ik_all_batch,
    ik_batch,
)

BACKENDS = ["numpy", "compiled"]  # numba is a dependency: both always run

TOOL = np.eye(4)
TOOL[:3, :3] = exp_so3(np.array([0.3, -0.5, 0.6]))
TOOL[:3, 3] = [0.01, -0.03, 0.12]


def boxed(base: srsik.SRSArm, seed: int) -> srsik.SRSArm:
    """``base`` with random joint limits (narrow to more than a full turn, some infinite)."""
    rng = np.random.default_rng(seed)
    middle = rng.uniform(-math.pi, math.pi, 7)
    half = rng.choice([0.3, 1.0, 2.0, 2.9, 4.0], size=7)
    lower, upper = middle - half, middle + half
    lower[rng.uniform(size=7) < 0.1] = -math.inf
    limits = tuple(zip(lower, upper, strict=True))
    return dataclasses.replace(base, position_limits=limits, velocity_limits=None)


PRESETS = {
    **PRESETS,
    "mapped_tool": MAPPED.with_tool(TOOL),
}
BOXED = {
    "paper_box_1": boxed(srsik.SRSArm.paper(), 91),
    "paper_box_2": boxed(srsik.SRSArm.paper(), 92),
    "mapped_tool_box_1": boxed(MAPPED.with_tool(TOOL), 93),
    "mapped_tool_box_2": boxed(MAPPED.with_tool(TOOL), 94),
}


def cases(arm: srsik.SRSArm, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses (count, 4, 4) of random configurations (inside the limits where the arm has
    them; those of joint 4 kept off 0 so that the arm angle is defined) and their arm angles."""
    q = random_configurations(count, seed=seed)
    if arm.position_limits is not None:
        low = np.clip(arm.lower_limits, -4.0, 4.0)
        q = np.random.default_rng(seed).uniform(low, np.clip(arm.upper_limits, low, 4.0), q.shape)
    model = np.array(arm.joint_signs) * q + np.array(arm.joint_offsets)
    q = q[np.abs(np.sin(model[:, 3])) > 1e-3]
    return arm.fk_batch(q), np.array([arm_angle(arm, row) for row in q])


def _world(arm: srsik.SRSArm, model_flange: np.ndarray) -> np.ndarray:
    """The world TCP pose of a model flange pose (base pose, tip rotation, tool), as arm.fk."""
    pose = model_flange.copy()
    if arm.tip_rotation is not None:
        pose[:3, :3] = pose[:3, :3] @ np.array(arm.tip_rotation)
    if arm.base_pose is not None:
        pose = np.array(arm.base_pose) @ pose
    if arm.tool_pose is not None:
        pose = pose @ np.array(arm.tool_pose)
    return pose


def without_answer(arm: srsik.SRSArm) -> tuple[np.ndarray, np.ndarray]:
    """Poses without an answer for each reason of a pose (model wrist centres out of reach,
    inside the inner boundary or at the shoulder, on the joint-1 axis, on the outer boundary),
    a configuration with model q2 = 0 (the shoulder singular at its own arm angle) and one
    with model q6 = 0; their arm angles."""
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    reach, inner = arm.d_se + arm.d_ew, abs(arm.d_se - arm.d_ew)
    wrists = [
        shoulder + [1.1 * reach, 0.0, 0.1],
        shoulder + ([0.5 * inner, 0.0, 0.0] if inner > 0 else [1e-3, 0.0, 0.0]),
        shoulder,
        shoulder + [0.0, 0.0, 0.5 * reach],
        shoulder + [reach, 0.0, 0.0],
    ]
    poses = []
    for wrist in wrists:
        pose = np.eye(4)
        pose[:3, 3] = wrist + [0.0, 0.0, arm.d_wf]
        poses.append(_world(arm, pose))
    psi = [0.3] * len(poses)
    for model in ([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0], [0.4, 0.5, 0.3, 1.1, -0.2, 0.0, 0.6]):
        robot = np.array(arm.joint_signs) * (np.array(model) - np.array(arm.joint_offsets))
        poses.append(arm.fk(robot))
        psi.append(arm_angle(arm, robot))
    return np.array(poses), np.array(psi)


def tolerance(arm: srsik.SRSArm, q: np.ndarray) -> np.ndarray:
    """1e-12 rad per row of robot angles q (n, 7), more near sin q2 = 0 or sin q6 = 0, where
    q1, q3 (q5, q7) are atan2 of entries of size |sin q2| and their ~1e-16 round-off turns into
    ~1e-16 / |sin q2| rad."""
    model = np.array(arm.joint_signs) * q + np.array(arm.joint_offsets)
    span = np.min(np.abs(np.sin(model[:, [1, 5]])), axis=1)
    return (1e-12 * np.maximum(1.0, 1e-2 / span))[:, None]


def outcome(function, *args, **kwargs):
    """function(*args, **kwargs), or the UnreachableError's reason."""
    try:
        return function(*args, **kwargs)
    except UnreachableError as error:
        return error.reason


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", list(PRESETS) + list(BOXED))
def test_ik_all_batch_rows_equal_ik_all(name, backend):
    arm = {**PRESETS, **BOXED}[name]
    poses, psi = cases(arm, 150, seed=81)
    odd_poses, odd_psi = without_answer(arm)
    poses, psi = np.concatenate([poses, odd_poses]), np.concatenate([psi, odd_psi])
    result = ik_all_batch(arm, poses, psi, backend=backend)
    assert result.q.shape == (len(poses), 8, 7) and result.status.shape == (len(poses), 8)
    assert np.array_equal(np.isnan(result.q).all(axis=2), ~result.ok)
    assert not np.isnan(result.q[result.ok]).any()
    seen = set()
    for row, (pose, angle) in enumerate(zip(poses, psi, strict=True)):
        expected = outcome(ik_all, arm, pose, float(angle), backend="numpy")
        if isinstance(expected, str):  # the pose has no answer: its reason on all eight
            assert result.reasons()[row] == [expected] * 8
            seen.add(expected)
            continue
        got = result.solutions(row)
        assert [b for b, _ in got] == [b for b, _ in expected]
        for (_, a), (_, b) in zip(got, expected, strict=True):
            assert np.all(np.abs(a - b) <= tolerance(arm, b[None]))
        seen |= set(result.reasons()[row])
    # Each branch's status is that of the one-branch batch (which checks the shoulder first).
    for k, signs in enumerate(BRANCHES):
        assert np.array_equal(result.status[:, k], ik_batch(arm, poses, psi, signs).status)
    expected_reasons = {"ok", "out_of_reach", "wrist_at_shoulder", "reference_plane_undefined"}
    expected_reasons |= {"shoulder_singular", "wrist_singular"}
    if arm.base_pose is None:  # else the mapped wrist centre is off the boundary by round-off
        expected_reasons |= {"elbow_straight"}
    assert expected_reasons <= seen


@pytest.mark.parametrize("backend", BACKENDS)
def test_ik_all_batch_one_arm_angle_for_all_and_backends_alike(backend):
    arm = PRESETS["mapped_tool"]
    poses, _ = cases(arm, 40, seed=82)
    one = ik_all_batch(arm, poses, -2.1, backend=backend)
    many = ik_all_batch(arm, poses, np.full(len(poses), -2.1), backend=backend)
    assert np.array_equal(one.q, many.q, equal_nan=True)
    other = ik_all_batch(arm, poses, -2.1, backend="numpy")
    assert np.array_equal(one.status, other.status)
    ok = other.ok
    assert np.all(np.abs(one.q[ok] - other.q[ok]) <= tolerance(arm, other.q[ok]))


def _check_intervals(arm, poses, signs, batch) -> tuple[int, int]:
    """Every row of ``batch`` against feasible_arm_angles (NumPy) of its pose; the rows with
    one interval or more, and with two or more."""
    assert batch.offsets[0] == 0 and batch.offsets[-1] == len(batch.starts) == len(batch.ends)
    assert np.all(np.diff(batch.offsets) >= 0)
    nonempty = several = 0
    for row, pose in enumerate(poses):
        expected = outcome(feasible_arm_angles, arm, pose, signs, backend="numpy")
        got = batch.intervals(row)
        if isinstance(expected, str):
            assert batch.reasons()[row] == expected and got == []
            continue
        assert batch.status[row] == 0
        assert len(got) == len(expected)
        if expected:
            assert np.max(np.abs(np.subtract(got, expected))) <= 1e-12
            nonempty += 1
            several += len(expected) > 1
    return nonempty, several


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", list(PRESETS) + list(BOXED))
def test_feasible_batch_rows_equal_feasible_arm_angles(name, backend):
    arm = {**PRESETS, **BOXED}[name]
    poses, _ = cases(arm, 40, seed=83)
    odd_poses, _ = without_answer(arm)
    poses = np.concatenate([poses, odd_poses])
    nonempty = several = 0
    reasons = set()
    for signs in BRANCHES:
        batch = feasible_arm_angles_batch(arm, poses, signs, backend=backend)
        found = _check_intervals(arm, poses, signs, batch)
        nonempty, several = nonempty + found[0], several + found[1]
        reasons |= set(batch.reasons())
    assert nonempty >= 10
    if arm.position_limits is not None:
        assert several >= 3
    assert {"ok", "out_of_reach", "wrist_at_shoulder", "reference_plane_undefined"} <= reasons


def test_feasible_batch_without_limits_is_the_circle_split_at_undefined_points():
    arm = PRESETS["paper"]  # no position limits
    poses, _ = cases(arm, 30, seed=84)
    odd_poses, _ = without_answer(arm)
    for backend in BACKENDS:
        batch = feasible_arm_angles_batch(arm, np.concatenate([poses, odd_poses]), (1, 1, 1))
        assert batch.intervals(0) == [(-math.pi, math.pi)]
        assert batch.intervals(len(poses) + 5)[0][0] == -math.pi  # split at model q2 = 0
        assert len(batch.intervals(len(poses) + 5)) == 2, backend


def test_threads_give_the_same_bits(monkeypatch):
    arm = srsik.SRSArm.kuka_iiwa14().with_tool(TOOL)
    poses, psi = cases(arm, 3000, seed=85)
    one = ik_all_batch(arm, poses, psi, backend="compiled", threads=1)
    two = ik_all_batch(arm, poses, psi, backend="compiled", threads=2)
    assert np.array_equal(one.q, two.q, equal_nan=True)
    assert np.array_equal(one.status, two.status)
    kernels, p = compiled_module.kernels(), compiled_module.parameters(arm)
    q, status = np.empty((len(poses), 8, 7)), np.empty((len(poses), 8), dtype=np.int8)
    kernels.ik_all_rows_serial(poses, psi, p, q, status)
    assert np.array_equal(q, one.q, equal_nan=True) and np.array_equal(status, one.status)
    first = feasible_arm_angles_batch(arm, poses, (1, -1, 1), backend="compiled", threads=1)
    second = feasible_arm_angles_batch(arm, poses, (1, -1, 1), backend="compiled", threads=2)
    for field in ("starts", "ends", "offsets", "status"):
        assert np.array_equal(getattr(first, field), getattr(second, field))
    assert first.counts.sum() > len(poses) // 4
    out = np.empty((len(poses), kernels.MAX_EDGES, 2))
    counts = np.empty(len(poses), dtype=np.int64)
    kernels.feasible_rows_serial(poses, compiled_module.BRANCH_NUMBERS[(1, -1, 1)], p, out, counts)
    assert np.array_equal(np.maximum(counts, 0), first.counts)
    assert np.array_equal(out[:, :, 0][np.arange(out.shape[1]) < counts[:, None]], first.starts)
    # Chunks of the output buffer: the same intervals in the same order.
    monkeypatch.setattr(compiled_module, "FEASIBLE_CHUNK", 700)
    chunked = feasible_arm_angles_batch(arm, poses, (1, -1, 1), backend="compiled", threads=2)
    for field in ("starts", "ends", "offsets", "status"):
        assert np.array_equal(getattr(first, field), getattr(chunked, field))


def test_poses_at_the_edge_of_the_tolerance_go_to_the_reference():
    arm = PRESETS["kuka_med14"]
    poses, psi = cases(arm, 12, seed=86)
    edge = poses.copy()
    edge[[2, 7], :3, :3] *= 1.0 + 0.49999975 * POSE_TOLERANCE  # taken by srsik, not the kernels
    rotation = edge[2, :3, :3]
    error = np.max(np.abs(rotation @ rotation.T - np.eye(3)))
    assert (1.0 - compiled_module.TOLERANCE_MARGIN) * POSE_TOLERANCE < error <= POSE_TOLERANCE
    compiled = ik_all_batch(arm, edge, psi, backend="compiled")
    reference = ik_all_batch(arm, edge, psi, backend="numpy")
    assert np.array_equal(compiled.status, reference.status) and compiled.ok.any()
    ok = reference.ok
    assert np.all(np.abs(compiled.q[ok] - reference.q[ok]) <= tolerance(arm, reference.q[ok]))
    nonempty = 0
    for signs in BRANCHES:
        batch = feasible_arm_angles_batch(arm, edge, signs, backend="compiled")
        nonempty += _check_intervals(arm, edge, signs, batch)[0]
    assert nonempty >= 6


@pytest.mark.parametrize("backend", BACKENDS)
def test_refusals_name_the_argument(backend):
    arm = PRESETS["kuka_iiwa14"]
    poses, psi = cases(arm, 6, seed=87)
    not_rigid = poses.copy()
    not_rigid[3, 0, 0] += 1e-3
    nan = poses.copy()
    nan[4, 1, 3] = np.nan
    bottom = poses.copy()
    bottom[1, 3, 0] = 0.5
    bad_poses = [
        (poses[0], "poses"),
        (poses[:, :3], "poses"),
        (poses.astype(complex), "poses"),
        (not_rigid, "poses[3]"),
        (nan, "poses[4]"),
        (bottom, "poses[1]"),
    ]
    for bad, argument in bad_poses:
        for call in (
            lambda b=bad: ik_all_batch(arm, b, 0.2, backend=backend),
            lambda b=bad: feasible_arm_angles_batch(arm, b, (1, 1, 1), backend=backend),
        ):
            with pytest.raises(SrsikError) as info:
                call()
            assert info.value.argument == argument
    for angles in (psi[:3], np.nan, [0.1] * (len(psi) - 1) + [math.inf], "x"):
        with pytest.raises(SrsikError) as info:
            ik_all_batch(arm, poses, angles, backend=backend)
        assert info.value.argument.startswith("arm_angles")
    for signs in ((1, 1), (1, 0, 1), (1, True, 1), "abc", None):
        with pytest.raises(SrsikError) as info:
            feasible_arm_angles_batch(arm, poses, signs, backend=backend)
        assert info.value.argument == "branch"
    calls = []
    for threads in (0, 1.5, 10_000, "2"):
        calls.append(lambda t=threads: ik_all_batch(arm, poses, psi, backend=backend, threads=t))
        calls.append(
            lambda t=threads: feasible_arm_angles_batch(
                arm, poses, (1, 1, 1), backend=backend, threads=t
            )
        )
    for call in calls:
        with pytest.raises(InvalidParameterError) as info:
            call()
        assert info.value.parameter == "threads"
    for name in ("fast", None, 3):
        for call in (
            lambda n=name: ik_all_batch(arm, poses, psi, backend=n),
            lambda n=name: feasible_arm_angles_batch(arm, poses, (1, 1, 1), backend=n),
        ):
            with pytest.raises(InvalidParameterError) as info:
                call()
            assert info.value.parameter == "backend"
    assert STATUS[0] == "ok"
