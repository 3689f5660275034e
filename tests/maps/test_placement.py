"""Base placement against independent evidence: the closed-form IK and FK at the chosen base,
a task made from a known base, a dense grid against the optimiser, brute-force chains, dense
arm-angle sampling, and the 73-sample baseline."""

from __future__ import annotations

import importlib.util
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, InvalidParameterError, SrsikError
from srsik.maps.placement import (
    BASELINE_SAMPLES,
    base_grid,
    base_pose,
    place,
    score_bases,
    widest_chain,
)
from srsik.maps.records import pose_records
from srsik.maps.task import task_poses
from srsik.paths.flange import StraightPath
from srsik.position_ik import branch, feasible_arm_angles, ik, ik_batch

ARM = srsik.SRSArm.kuka_iiwa14()
LOWER, UPPER = np.array(ARM.lower_limits), np.array(ARM.upper_limits)
KNOWN_BASE = base_pose(0.3, -0.2, 0.5)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _joint_path(samples: int) -> np.ndarray:
    """A smooth in-limit joint path (samples, 7) of the iiwa 14 on one branch."""
    t = np.linspace(0.0, 1.0, samples)
    start = np.radians([10, 40, 0, 70, 0, -50, 0])
    swing = np.radians([30, 10, 20, 15, 20, 10, 30])
    return start + np.outer(np.sin(np.pi * t), swing)


def _known_task(samples: int = 24) -> tuple[np.ndarray, np.ndarray]:
    q = _joint_path(samples)
    assert np.all((LOWER < q) & (q < UPPER))
    return q, KNOWN_BASE @ ARM.fk_batch(q)


def _limit_margin(q: np.ndarray) -> np.ndarray:
    centre, half = 0.5 * (LOWER + UPPER), 0.5 * (UPPER - LOWER)
    return np.min(1.0 - np.abs(q - centre) / half, axis=1)


def _dense_runs(arm: srsik.SRSArm, poses: np.ndarray, signs, count: int) -> np.ndarray:
    """Feasible masks (N, count) of the closed form at ``count`` arm angles (in limits)."""
    psi = -math.pi + 2.0 * math.pi * np.arange(count) / count
    batch = ik_batch(arm, np.repeat(poses, count, axis=0), np.tile(psi, len(poses)), signs)
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    inside = batch.ok & np.all((batch.q >= lower) & (batch.q <= upper), axis=1)
    return inside.reshape(len(poses), count)


def _connected(masks: np.ndarray, start: int) -> bool:
    """Whether a run of feasible samples (circular) chains from ``start`` at row 0 to the last
    row, consecutive rows' runs sharing a sample (a flood fill, nothing of the placement)."""
    reach = np.zeros(masks.shape[1], dtype=bool)
    reach[start] = masks[0, start]
    for k, row in enumerate(masks):
        current = reach & row if k else reach.copy()
        for _ in range(masks.shape[1]):  # spread along runs of the row
            grown = current | (row & (np.roll(current, 1) | np.roll(current, -1)))
            if np.array_equal(grown, current):
                break
            current = grown
        reach = current
        if not reach.any():
            return False
    return True


# ------------------------------------------------------------------ the chosen base works
@pytest.fixture(scope="module")
def placed():
    _, task = _known_task()
    grid = base_grid(
        np.linspace(0.0, 0.6, 5), np.linspace(-0.5, 0.1, 5), np.radians(range(0, 360, 45))
    )
    return task, grid, place(ARM, task, grid)


def test_the_chosen_base_runs_the_task(placed) -> None:
    task, _, result = placed
    assert result.executable and result.score > 0.0
    m = result.margins
    local = np.linalg.inv(result.base) @ task
    for k, pose in enumerate(local):
        q = ik(ARM, pose, float(np.angle(np.exp(1j * m.arm_angle[k]))), result.branch)
        assert np.allclose(q, m.q[k], atol=1e-9)
        assert branch(ARM, q) == result.branch
        assert np.all((LOWER <= q) & (q <= UPPER))
        assert np.allclose(result.base @ ARM.fk(q), task[k], atol=1e-9)
        inside = feasible_arm_angles(ARM, pose, result.branch)
        psi = math.remainder(m.arm_angle[k], 2 * math.pi)
        assert any(low <= psi <= high for low, high in inside)
    assert np.all((m.arc_start <= m.arm_angle) & (m.arm_angle <= m.arc_start + m.width))
    # The margins from their definitions, outside the placement's code.
    assert np.allclose(m.limits, _limit_margin(m.q), atol=1e-12)
    records = pose_records(ARM, local)
    assert np.allclose(m.elbow, records.elbow_margin, atol=1e-9)
    assert np.allclose(m.elbow, np.abs(np.sin(m.q[:, 3])), atol=1e-12)
    assert result.score == pytest.approx(
        np.min(np.minimum(np.minimum(m.width / (2 * math.pi), m.elbow), m.limits))
    )
    # One branch, one continuous arm angle: a dense flood fill over 720 arm angles per sample.
    masks = _dense_runs(ARM, local, result.branch, 720)
    start = round((math.remainder(m.arm_angle[0], 2 * math.pi) + math.pi) / (math.pi / 360))
    assert _connected(masks, start % 720)
    # Each width is at least the dense run through the held arm angle.
    for k in range(len(local)):
        assert m.width[k] >= _run_through(masks[k], m.arm_angle[k]) - 1e-9


def _run_through(mask: np.ndarray, psi: float) -> float:
    """The length, rad, of the run of feasible samples of ``mask`` (circular, -pi first)
    through the sample nearest ``psi``; 0 if that sample is infeasible."""
    count = len(mask)
    spacing = 2 * math.pi / count
    index = int(round((math.remainder(psi, 2 * math.pi) + math.pi) / spacing)) % count
    if mask.all():
        return 2 * math.pi - spacing
    run = np.roll(mask, -index)
    if not run[0]:
        return 0.0
    ahead, behind = int(np.argmin(run)), int(np.argmin(run[::-1]))
    return (ahead + behind - 1) * spacing


def test_the_table_holds_every_candidate_and_the_best(placed) -> None:
    _, grid, result = placed
    table = result.table
    assert table.bases.shape == grid.shape and np.array_equal(table.bases, grid)
    assert result.score >= table.scores.max()
    assert table.executable.any() and not table.executable.all()
    assert np.all(table.scores[~table.executable] < 0.0)
    assert np.all(table.scores[table.executable] >= 0.0)
    ok = table.executable
    assert np.all(
        table.scores[ok] <= np.minimum(table.width[ok] / (2 * math.pi), table.elbow[ok]) + 1e-12
    )


def test_a_task_from_a_known_base_is_placed_at_least_as_well() -> None:
    q, task = _known_task()
    known = place(ARM, task, KNOWN_BASE, refine=False)
    # The known base runs the task (on the configurations' branch at least; maybe on a better).
    assert known.executable and known.score > 0.0
    grid = base_grid(
        np.linspace(0.0, 0.6, 4), np.linspace(-0.45, 0.15, 4), np.radians(range(0, 360, 60))
    )
    assert not np.any(np.all(np.isclose(grid, KNOWN_BASE), axis=(1, 2)))
    found = place(ARM, task, grid)
    assert found.score >= known.score


def test_the_optimiser_agrees_with_a_dense_grid() -> None:
    _, task = _known_task(10)
    x, y, yaw = np.linspace(0.1, 0.5, 9), np.linspace(-0.4, 0.0, 9), np.linspace(0.0, 1.0, 9)
    dense = place(ARM, task, base_grid(x, y, yaw), refine=False, criterion="width")
    coarse = base_grid(x[::4], y[::4], yaw[::4])
    refined = place(ARM, task, coarse, criterion="width", refine_step=(0.05, 0.125))
    assert refined.refined
    # The optimiser, from the coarse grid's best, reaches the dense grid's best score.
    assert refined.score >= dense.score - 0.02


# ------------------------------------------------------------------ the sampled baseline
def test_the_sampled_baseline_scores_above_the_exact_width_only_across_a_thin_gap(placed) -> None:
    task, grid, _ = placed
    exact, _ = score_bases(ARM, task, grid, "width")
    sampled, _ = score_bases(ARM, task, grid, "width", BASELINE_SAMPLES)
    step = 2 * math.pi / BASELINE_SAMPLES
    over = np.flatnonzero(sampled.scores > exact.scores + 1e-12)
    assert 0 < len(over) < np.count_nonzero(sampled.executable)
    for m in over:
        # A run of the baseline's feasible samples bridges an infeasible gap narrower than its
        # spacing: dense sampling finds joints outside their limits between two of its samples.
        local = np.linalg.inv(grid[m]) @ task
        signs = tuple(int(v) for v in sampled.branches[m])
        masks = _dense_runs(ARM, local, signs, 100 * BASELINE_SAMPLES)
        coarse = masks[:, ::100]
        between = coarse & np.roll(coarse, -1, axis=1)  # both neighbouring samples feasible
        hidden = ~masks.reshape(len(local), BASELINE_SAMPLES, 100).all(axis=2)
        assert np.any(between & hidden)
    # Everywhere else the baseline's width is at most the exact one, and within its spacing of it.
    rest = np.setdiff1d(np.flatnonzero(exact.executable & sampled.executable), over)
    assert np.all(exact.scores[rest] - sampled.scores[rest] <= 2 * step + 1e-12)
    assert np.all(sampled.scores[~exact.executable] <= exact.scores[~exact.executable] + 1e-12)


def test_sampling_misses_a_thin_feasible_set() -> None:
    step = 2.0 * math.pi / BASELINE_SAMPLES
    psi0 = -math.pi + 20.5 * step  # midway between two of the baseline's arm angles
    start = ARM.fk(np.radians([10, 40, 0, 70, 0, -50, 0]))
    end = start.copy()
    end[:3, 3] += [0.004, 0.002, -0.003]
    poses = task_poses(StraightPath(start, end), 8)
    signs = (1, 1, -1)
    q = np.array([ik(ARM, pose, psi0, signs) for pose in poses])
    narrow = srsik.SRSArm.kuka_iiwa14(
        position_limits=tuple(zip(q.min(axis=0) - 2e-3, q.max(axis=0) + 2e-3, strict=True))
    )
    exact = place(narrow, poses, np.eye(4), refine=False, criterion="width")
    sampled = place(narrow, poses, np.eye(4), refine=False, criterion="width", sampled=73)
    assert exact.executable and exact.branch == signs
    assert 0.0 < exact.score < step
    assert not sampled.executable and sampled.score < 0.0
    # Dense sampling sees the thin set at every sample; the baseline's 73 angles see none.
    dense = _dense_runs(narrow, poses, signs, 7300)
    assert dense.any(axis=1).all()
    assert not _dense_runs(narrow, poses, signs, 73).any()


# ------------------------------------------------------------------ the pieces
def test_the_widest_chain_is_the_brute_force_one() -> None:
    rng = np.random.default_rng(3)
    for _ in range(300):
        rows = [
            [
                (rng.uniform(-math.pi, math.pi), rng.uniform(0.0, 2.0))
                for _ in range(rng.integers(0, 3))
            ]
            for _ in range(rng.integers(1, 5))
        ]
        best = -1.0
        for choice in itertools.product(*[range(len(row)) for row in rows]):
            arcs = [rows[k][i] for k, i in enumerate(choice)]
            pairs = zip(arcs, arcs[1:], strict=False)
            if all(_share(a, b) for a, b in pairs):
                best = max(best, min(length for _, length in arcs))
        width, chain, reached = widest_chain(rows)
        assert width == pytest.approx(best)
        assert (chain is None) == (best < 0.0)
        if chain is not None:
            assert reached == len(rows)
            assert min(rows[k][i][1] for k, i in enumerate(chain)) == pytest.approx(best)


def _share(a, b) -> bool:
    """Whether arcs a and b meet, by sampling a's arc finely (independent of the placement)."""
    points = a[0] + np.linspace(0.0, a[1], 4001)
    offset = np.mod(points - b[0], 2 * math.pi)
    return bool(np.any(offset <= b[1] + 1e-9)) or bool(np.mod(b[0] - a[0], 2 * math.pi) <= a[1])


def test_base_grid_and_path_tasks() -> None:
    grid = base_grid([0.0, 1.0], [2.0], [0.0, math.pi / 2], z=0.3).reshape(2, 1, 2, 4, 4)
    assert np.allclose(grid[1, 0, 1], base_pose(1.0, 2.0, math.pi / 2, 0.3))
    assert np.allclose(grid[1, 0, 1] @ [1, 0, 0, 1], [1.0, 3.0, 0.3, 1.0])
    path = StraightPath(
        ARM.fk(np.radians([0, 30, 0, 60, 0, -60, 0])),
        ARM.fk(np.radians([20, 40, 0, 70, 0, -50, 0])),
    )
    poses = task_poses(path, 5)
    assert np.allclose(poses[0], path.pose(path.s_start)) and np.allclose(
        poses[-1], path.pose(path.s_end)
    )


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda: place(ARM, "line", np.eye(4)), "task"),
        (lambda: place(ARM, np.zeros((3, 4)), np.eye(4)), "task"),
        (lambda: place(ARM, np.stack([np.eye(4), 2 * np.eye(4)]), np.eye(4)), "task[1]"),
        (lambda: place(ARM, np.eye(4)[None], np.zeros((2, 3, 4))), "bases"),
        (
            lambda: place(ARM, np.eye(4)[None], np.stack([np.eye(4), np.full((4, 4), np.nan)])),
            "bases[1]",
        ),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), criterion="best"), "criterion"),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), refine=1), "refine"),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), refine_step=(0.0, 0.1)), "refine_step"),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), refine_step=(0.1,)), "refine_step"),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), sampled=2), "sampled"),
        (lambda: place(ARM, np.eye(4)[None], np.eye(4), evaluations=0), "evaluations"),
        (
            lambda: place(
                ARM,
                StraightPath(np.eye(4), base_pose(0.1, 0.0, 0.0)),
                np.eye(4),
                samples=1,
            ),
            "samples",
        ),
        (lambda: place("iiwa", np.eye(4)[None], np.eye(4)), "arm"),
        (lambda: base_grid([], [0.0], [0.0]), "x"),
        (lambda: base_grid([0.0], [np.inf], [0.0]), "y[0]"),
        (lambda: base_grid([0.0], [0.0], [[0.0]]), "yaw"),
        (lambda: base_grid([0.0], [0.0], [0.0], z=math.nan), "z"),
    ],
)
def test_bad_inputs_raise_named_errors(call, argument) -> None:
    with pytest.raises(SrsikError) as raised:
        call()
    error = raised.value
    named = getattr(error, "argument", None) or getattr(error, "parameter", None)
    assert isinstance(error, (InvalidInputError, InvalidParameterError))
    assert named == argument


def test_an_unreachable_task_scores_below_zero() -> None:
    far = np.eye(4)
    far[:3, 3] = [5.0, 0.0, 0.5]
    result = place(ARM, far[None], base_grid([0.0, 0.1], [0.0], [0.0]), refine=False)
    assert not result.executable and result.margins is None and result.score == -1.0


# ------------------------------------------------------------------ figures and the example
def test_the_figures_draw_the_margins_and_the_scores(placed, tmp_path) -> None:
    from srsik.viewer.placement_figures import placement_margins_figure, placement_score_figure

    _, _, result = placed
    margins = placement_margins_figure(result)
    scores = placement_score_figure(result)
    margins.savefig(tmp_path / "margins.png")
    scores.savefig(tmp_path / "scores.png")
    assert (tmp_path / "margins.png").stat().st_size > 1000
    lines = margins.axes[1].get_lines()
    assert np.allclose(lines[0].get_ydata(), result.margins.width)


def test_the_example_places_an_iiwa(tmp_path, capsys) -> None:
    spec = importlib.util.spec_from_file_location(
        "example", EXAMPLES / "place_iiwa14_for_a_task.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(["--out", str(tmp_path), "--grid", "4", "--samples", "12"])
    assert result.executable
    assert (tmp_path / "placement_margins.png").exists() and (
        tmp_path / "placement_scores.png"
    ).exists()
    assert "base" in capsys.readouterr().out


def test_scoring_in_chunks_is_scoring_at_once(monkeypatch) -> None:
    from srsik.maps import placement

    _, task = _known_task(6)
    grid = base_grid([0.2, 0.3], [-0.3, -0.2], [0.0, 0.5, 1.0])
    whole, margins = score_bases(ARM, task, grid)
    monkeypatch.setattr(placement, "CHUNK_ROWS", 7)  # one base per chunk
    pieces, again = score_bases(ARM, task, grid)
    assert np.array_equal(whole.scores, pieces.scores)
    assert np.array_equal(whole.branches, pieces.branches)
    assert all(
        (a is None and b is None) or np.array_equal(a.q, b.q)
        for a, b in zip(margins, again, strict=True)
    )
    with pytest.raises(InvalidParameterError, match="criterion"):
        score_bases(ARM, task, grid, "most")
    with pytest.raises(InvalidInputError, match="poses"):
        score_bases(ARM, task[:, :3], grid)
