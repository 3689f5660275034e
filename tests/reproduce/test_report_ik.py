"""The report's position-level IK section on small sizes, its numbers against independent
evidence: the round trip through FK, a recount of the scans with ``srsik.ik`` one sample at a
time, the misses from the grid's arithmetic, the narrow box's ends by evaluating just inside
and outside them, the figure's intervals against dense sampling, and the text built from the
numbers."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import srsik
from srsik.reproduce.report import ik as section_ik
from srsik.reproduce.report.document import Document

CONFIGURATIONS, POSES, SEED = 25, 40, 7


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    folder = tmp_path_factory.mktemp("position_ik")
    return section_ik.run_ik(folder, configurations=CONFIGURATIONS, poses=POSES, seed=SEED)


def wrapped(angle):
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def inside(arm, q) -> bool:
    return bool(np.all((q >= arm.lower_limits) & (q <= arm.upper_limits)))


def direct_scan(arm, pose, signs, samples) -> np.ndarray:
    """The scan by srsik.ik, one call per sample (no batch)."""
    feasible = []
    for psi in np.linspace(-math.pi, math.pi, samples):
        try:
            feasible.append(inside(arm, srsik.ik(arm, pose, float(psi), signs)))
        except srsik.SrsikError:
            feasible.append(False)
    return np.array(feasible)


def grid_points_in(low: float, high: float, samples: int) -> int:
    """How many of linspace(-pi, pi, samples) lie in [low, high], by arithmetic."""
    step = 2 * math.pi / (samples - 1)
    first = math.ceil((low + math.pi) / step - 1e-12)
    last = math.floor((high + math.pi) / step + 1e-12)
    return max(0, last - first + 1)


def circle_pieces(intervals) -> list[list[tuple[float, float]]]:
    """Intervals as sets on the circle: (low, pi) and (-pi, high) are one piece."""
    pieces = [[tuple(interval)] for interval in intervals]
    if len(pieces) > 1 and pieces[0][0][0] == -math.pi and pieces[-1][-1][1] == math.pi:
        pieces[0] = pieces.pop() + pieces[0]
    return pieces


def test_round_trips_below_round_off(result):
    trips = result["round_trips"]
    assert set(trips) == set(section_ik.PRESETS)
    for m in trips.values():
        assert m["configurations"] == CONFIGURATIONS
        assert m["max_joint_error_mod_2pi_rad"] < 1e-9
        assert m["max_fk_residual"] < 1e-10 and m["ik_all_max_fk_residual"] < 1e-10
        # Random configurations are generic: eight solutions, one of them q.
        assert m["poses_with_8_distinct"] == m["poses_where_ik_all_contains_q"] == CONFIGURATIONS
        # A shoulder flip (model q1 + pi, -q2, q3 + pi) is exactly pi away (max over joints).
        assert m["smallest_distance_between_solutions_rad"] == pytest.approx(math.pi, abs=1e-9)
    assert not trips["paper"]["has_limits"] and trips["kuka_iiwa14"]["has_limits"]


def test_scans_recounted_one_sample_at_a_time(result):
    m = result["intervals"]
    cases = section_ik.random_box_cases(POSES, SEED + 10)
    none_found = {n: 0 for n in section_ik.SCANS}
    missed = {n: [0, 0.0] for n in section_ik.SCANS}
    measure, pieces = 0.0, 0
    for arm, q in cases:
        pose, signs = arm.fk(q), srsik.branch(arm, q)
        assert inside(arm, q)  # the box is around q: the exact set cannot be empty
        intervals = srsik.feasible_arm_angles(arm, pose, signs)
        measure += sum(high - low for low, high in intervals)
        merged = circle_pieces(intervals)
        pieces += len(merged)
        for n in section_ik.SCANS:
            feasible = direct_scan(arm, pose, signs, n)
            none_found[n] += int(not feasible.any())
            # A piece is missed when no grid point lies in it (the scan agrees with the
            # intervals, checked below), counted by arithmetic on the grid.
            for piece in merged:
                if sum(grid_points_in(low, high, n) for low, high in piece) == 0:
                    missed[n][0] += 1
                    missed[n][1] += sum(high - low for low, high in piece)
    assert m["poses"] == POSES and m["poses_with_nonempty_set"] == POSES
    assert m["poses_set_contains_own_arm_angle"] == POSES
    assert m["pieces"] == pieces and m["total_measure_rad"] == pytest.approx(measure)
    assert m["sampled_feasible_outside_intervals"] == 0
    assert m["sampled_infeasible_inside_intervals"] == 0
    for n in section_ik.SCANS:
        s = m["scans"][str(n)]
        assert s["poses_none_found"] == none_found[n]
        assert s["fraction_poses_none_found"] == none_found[n] / POSES
        assert s["missed_pieces"] == missed[n][0]
        assert s["missed_measure_rad"] == pytest.approx(missed[n][1], abs=1e-12)
    # The coarse scan misses at least what the fine one does (it never samples more).
    assert m["scans"]["73"]["missed_measure_rad"] >= m["scans"]["2048"]["missed_measure_rad"]


def test_narrow_box(result):
    m = result["narrow_box"]
    q = np.array(m["q_rad"])
    h = m["half_width_rad"]
    base = srsik.SRSArm.kuka_iiwa14()
    arm = replace(base, position_limits=tuple((x - h, x + h) for x in q))
    signs = tuple(m["branch"])
    assert signs == srsik.branch(arm, q)
    assert m["arm_angle_rad"] == srsik.arm_angle(arm, q)
    pose = arm.fk(q)
    assert 0.0 < m["width_rad"] < 0.1 and m["contains_arm_angle"]
    for low, high in m["intervals_rad"]:
        assert low <= m["arm_angle_rad"] <= high
        # Just inside each end every joint is in the box, just outside some joint is not.
        for end, into in ((low, 1.0), (high, -1.0)):
            assert inside(arm, srsik.ik(arm, pose, end + into * 1e-6, signs))
            if abs(end) < math.pi:
                assert not inside(arm, srsik.ik(arm, pose, end - into * 1e-6, signs))
    for n, hits in m["scan_hits"].items():
        assert hits == sum(grid_points_in(low, high, int(n)) for low, high in m["intervals_rad"])
        assert hits == int(direct_scan(arm, pose, signs, int(n)).sum())


def test_passage(result):
    m = result["passage"]
    assert len(m["s4_sign_changes"]) == 1
    k = m["s4_sign_changes"][0]
    before, after = m["s4_before_after"]
    assert before * after < 0.0
    assert m["branch_before"][1] == -m["branch_after"][1]
    assert m["branch_before"][::2] == m["branch_after"][::2]
    # The arm angle steps by pi at the passage (docs/position_ik.md section 7).
    step = abs(m["arm_angle_step_at_change_rad"])
    assert abs(step - math.pi) <= 2 * m["max_other_arm_angle_step_rad"]
    for feed in m["ik_path"].values():
        assert feed["elbow_changes"] == [k] and feed["branches_equal_run"]
    assert m["ik_path"]["fk_of_run"]["max_joint_difference_rad"] < 1e-9
    assert m["ik_path"]["path_poses"]["max_joint_difference_rad"] < 1e-6


def test_figure_and_its_intervals(result):
    m = result["figure"]
    path = Path(m["figure"])
    assert path.exists() and path.stat().st_size > 20_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    arm, q, signs = srsik.SRSArm.kuka_iiwa14(), np.array(m["q_rad"]), tuple(m["branch"])
    assert inside(arm, q) and len(circle_pieces(m["intervals_rad"])) >= 2
    pose = arm.fk(q)
    # Dense sampling of the branch: the shaded set is where every joint is inside.
    psi = np.linspace(-math.pi, math.pi, 4001)
    feasible = direct_scan(arm, pose, signs, len(psi))
    member = np.zeros(len(psi), dtype=bool)
    for low, high in m["intervals_rad"]:
        member |= (psi >= low) & (psi <= high)
    ends = np.array([end for interval in m["intervals_rad"] for end in interval])
    near = np.min(np.abs(psi[:, None] - ends[None]), axis=1) <= section_ik.MARGIN
    assert np.all((feasible == member) | near)
    assert m["measure_rad"] == pytest.approx(float(np.mean(feasible)) * 2 * math.pi, abs=0.01)


def test_metrics_are_plain_json_and_the_text_quotes_them(result):
    json.dumps(result, allow_nan=False)
    assert result["runtime_s"]["total"] == pytest.approx(
        sum(v for k, v in result["runtime_s"].items() if k != "total")
    )
    doc = Document()
    section_ik.section(doc, result)
    text = doc.markdown(Path(result["figure"]["figure"]).parent)
    m = result["intervals"]
    for n, s in m["scans"].items():
        spacing = section_ik.number(2 * math.pi / (int(n) - 1))
        assert f"| {n}-sample scan | {spacing} | {s['poses_none_found']} / {POSES} " in text
    assert "the scans and the exact set agree" in text
    k = result["passage"]["s4_sign_changes"][0]
    assert f"between samples {k - 1} and {k}" in text
    assert "np.float64" not in text
    # A disagreement would be stated as such, not as agreement.
    changed = {**result, "intervals": {**m, "sampled_feasible_outside_intervals": 3}}
    doc = Document()
    section_ik.section(doc, changed)
    text = doc.markdown(Path(result["figure"]["figure"]).parent)
    assert "the scans and the exact set agree" not in text and "3 feasible samples" in text
