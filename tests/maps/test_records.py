"""Per-pose records against independent evidence: the configurations the poses came from, FK,
the Jacobian's SVD, and dense sampling of the arm angle with the closed-form IK."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, ShapeError
from srsik.maps.records import SIGMA_TIE, interval_summary, pose_records
from srsik.position_ik import BRANCHES, FeasibleBatch, arm_angle, branch, ik_batch

ARM = srsik.SRSArm.kuka_iiwa14()
LIMITS = np.array(ARM.position_limits)


def _configurations(count: int, seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).uniform(LIMITS[:, 0], LIMITS[:, 1], (count, 7))
    return q[np.abs(np.sin(q[:, [1, 3, 5]])).min(axis=1) > 1e-3]


def _inside(q: np.ndarray) -> np.ndarray:
    return np.all((LIMITS[:, 0] <= q) & (q <= LIMITS[:, 1]), axis=-1)


def test_poses_of_in_limit_configurations_are_reachable_on_their_branch() -> None:
    q = _configurations(300, 1)
    records = pose_records(ARM, ARM.fk_batch(q))
    for i, qi in enumerate(q):
        k = BRANCHES.index(branch(ARM, qi))
        assert records.reachable[i, k]
        psi = arm_angle(ARM, qi)
        pieces = records.intervals[k].intervals(i)
        assert any(low - 1e-9 <= psi <= high + 1e-9 for low, high in pieces)
        assert records.width[i, k] >= records.widest[i, k] > 0.0
        assert records.best_branch[i] >= 0 and records.reachable[i, records.best_branch[i]]
    # |S4| and the distance to the elbow boundary from the configurations themselves.
    np.testing.assert_allclose(records.elbow_margin, np.abs(np.sin(q[:, 3])), atol=1e-12)
    r = np.linalg.norm(ARM.wrist_center_batch(q) - ARM.shoulder, axis=1)
    distance = np.minimum(ARM.outer_reach - r, r - ARM.inner_reach)
    np.testing.assert_allclose(records.elbow_distance, distance, atol=1e-12)


def test_the_best_arm_angle_reaches_the_pose_inside_the_limits_with_its_sigma_min() -> None:
    q = _configurations(80, 2)
    poses = ARM.fk_batch(q)
    records = pose_records(ARM, poses)
    rows, branches = np.nonzero(records.reachable)
    solved = records.q[rows, branches]
    assert _inside(solved).all()
    np.testing.assert_allclose(ARM.fk_batch(solved), poses[rows], atol=1e-10)
    for row, k, qk in zip(rows, branches, solved, strict=True):
        assert branch(ARM, qk) == BRANCHES[k]
        assert abs(arm_angle(ARM, qk) - records.arm_angle[row, k]) < 1e-9
        expected = np.linalg.svd(ARM.jacobian(qk), compute_uv=False)[-1]
        assert abs(records.sigma_min[row, k] - expected) < 1e-9
    assert np.isnan(records.q[~records.reachable]).all()
    assert np.isnan(records.sigma_min[~records.reachable]).all()


def test_poses_beyond_the_outer_reach_are_not_reachable() -> None:
    rng = np.random.default_rng(3)
    poses = ARM.fk_batch(_configurations(50, 3))
    directions = poses[:, :3, 3] - ARM.shoulder
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    far = ARM.outer_reach + ARM.d_wf + rng.uniform(0.01, 0.5, len(poses))
    poses[:, :3, 3] = ARM.shoulder + far[:, None] * directions
    records = pose_records(ARM, poses)
    assert not records.reachable.any()
    assert (records.best_branch == -1).all()
    assert (records.elbow_distance < 0).all() and np.isnan(records.elbow_margin).all()
    assert (records.status != 0).all() and (records.width == 0).all()


def _runs(feasible: np.ndarray) -> tuple[int, int]:
    """(number of feasible samples, the longest circular run of them) of a (M,) bool row."""
    if feasible.all():
        return len(feasible), len(feasible)
    shift = int(np.flatnonzero(~feasible)[0])
    rolled = np.roll(feasible, -shift)
    longest = current = 0
    for value in rolled:
        current = current + 1 if value else 0
        longest = max(longest, current)
    return int(feasible.sum()), longest


def _bridged_widest(pieces: list[tuple[float, float]], gap: float) -> float:
    """The widest interval of ``pieces`` (sorted, within [-pi, pi]) once gaps shorter than
    ``gap`` are closed, around the circle: what a sampling at spacing ``gap`` can resolve."""
    if not pieces:
        return 0.0
    spans = [[low, high] for low, high in pieces]
    spans += [[low + 2 * math.pi, high + 2 * math.pi] for low, high in pieces]  # once around
    merged = [spans[0]]
    for low, high in spans[1:]:
        if low - merged[-1][1] < gap:
            merged[-1][1] = high
        else:
            merged.append([low, high])
    return min(2 * math.pi, max(high - low for low, high in merged))


def test_widths_agree_with_dense_sampling_of_the_arm_angle() -> None:
    q = _configurations(240, 4)
    poses = ARM.fk_batch(q)
    poses[::3, :3, 3] += np.random.default_rng(4).normal(0.0, 0.15, (len(poses[::3]), 3))
    records = pose_records(ARM, poses)
    samples = 1440
    spacing = 2.0 * math.pi / samples
    psi = -math.pi + spacing * (np.arange(samples) + 0.5)
    repeated = np.repeat(poses, samples, axis=0)
    angles = np.tile(psi, len(poses))
    checked = 0
    for k, signs in enumerate(BRANCHES):
        solved = ik_batch(ARM, repeated, angles, signs)
        feasible = (solved.ok & _inside(solved.q)).reshape(len(poses), samples)
        fk_rows = np.flatnonzero(solved.ok)[:: samples * 7]
        np.testing.assert_allclose(ARM.fk_batch(solved.q[fk_rows]), repeated[fk_rows], atol=1e-9)
        for i in range(len(poses)):
            total, longest = _runs(feasible[i])
            ends = 2 * int(records.interval_count[i, k]) + 2
            assert abs(total * spacing - records.width[i, k]) <= ends * spacing
            assert longest * spacing >= records.widest[i, k] - 2 * spacing - 1e-12
            bridged = _bridged_widest(records.intervals[k].intervals(i), spacing)
            assert longest * spacing <= bridged + 2 * spacing + 1e-12
            assert records.reachable[i, k] == (records.width[i, k] > 0)
            if total:
                assert records.reachable[i, k]
                checked += 1
    assert checked > 300


def test_a_set_through_pi_counts_as_one_interval() -> None:
    pi = math.pi
    feasible = FeasibleBatch(
        starts=np.array([-pi, 0.0, 2.0, -1.0, -pi]),
        ends=np.array([-2.5, 1.0, pi, 0.5, pi]),
        offsets=np.array([0, 3, 4, 5, 5]),
        status=np.zeros(4, dtype=np.int8),
    )
    total, widest, start, counts = interval_summary(feasible)
    np.testing.assert_allclose(total, [pi - 2.5 + 1.0 + pi - 2.0, 1.5, 2 * pi, 0.0])
    np.testing.assert_allclose(widest[:3], [pi - 2.0 + pi - 2.5, 1.5, 2 * pi])
    np.testing.assert_allclose(start[:3], [2.0, -1.0, -pi])
    assert counts.tolist() == [2, 1, 1, 0] and math.isnan(start[3]) and widest[3] == 0.0


def test_bad_poses_are_named() -> None:
    with pytest.raises(ShapeError, match="poses"):
        pose_records(ARM, np.eye(4))
    bad = np.repeat(np.eye(4)[None], 3, axis=0)
    bad[1, 0, 0] = 2.0
    with pytest.raises(InvalidInputError, match=r"poses\[1\]"):
        pose_records(ARM, bad)
    with pytest.raises(InvalidInputError, match="poses"):
        pose_records(ARM, np.full((2, 4, 4), np.nan))


def test_without_limits_every_branch_has_the_whole_circle() -> None:
    arm = srsik.SRSArm.paper()  # no joint limits: every arm angle but the undefined points
    q = np.random.default_rng(6).uniform(-3, 3, (100, 7))
    records = pose_records(arm, arm.fk_batch(q))
    assert records.reachable.all()
    np.testing.assert_allclose(records.width, 2 * math.pi, atol=1e-12)
    np.testing.assert_allclose(records.widest, 2 * math.pi, atol=1e-12)
    assert (records.interval_count == 1).all()
    # All widths tie at 2 pi (exactly, where the circle is whole): the larger sigma_min decides,
    # values within SIGMA_TIE of the largest (a wrist flip: the same singular values) the index.
    whole = (records.widest == records.widest.max(axis=1, keepdims=True)).all(axis=1)
    chosen = records.sigma_min[np.arange(100), records.best_branch]
    assert whole.sum() > 50
    largest = records.sigma_min[whole].max(axis=1)
    assert (chosen[whole] >= largest - SIGMA_TIE * np.maximum(largest, 1.0)).all()
    near = records.sigma_min[whole] >= (largest - SIGMA_TIE * np.maximum(largest, 1.0))[:, None]
    np.testing.assert_array_equal(records.best_branch[whole], np.argmax(near, axis=1))
    # A wrist flip (q5 + pi, -q6, q7 + pi) has the same singular values: a tie, the lower index.
    assert (records.best_branch[whole] % 2 == 0).all()
