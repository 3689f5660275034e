"""The report's position-level IK section on small sizes, its numbers against independent
evidence: the round trip through FK, a recount of the scans with ``srsik.ik`` one sample at a
time, the misses from the grid's arithmetic, the narrow box's ends by evaluating just inside
and outside them, the figure's intervals against dense sampling, the joint-limit policy's runs
re-simulated and measured here (limit distances from the arm's limits, the flange's direction
by finite differences of FK, its curve in closed form, psi's depth in its feasible set by the
closed-form IK), and the text built from the numbers."""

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
    section_ik.section(doc, doc, result)  # report and details in one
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
    section_ik.section(doc, doc, changed)
    text = doc.markdown(Path(result["figure"]["figure"]).parent)
    assert "the scans and the exact set agree" not in text and "3 feasible samples" in text


# ------------------------------------------------------------------ the joint-limit policy
@pytest.fixture(scope="module")
def policy_runs():
    """The demonstration's two runs, simulated here from the brief's inputs (not the module's
    constants)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    q0 = np.array([1.526, 0.387, 1.289, -0.464, 0.181, -0.891, 2.122])
    command = srsik.ConstantTwist(np.array([0.093, -0.006, -0.036, 0.033, -0.043, 0.193]))
    policy = srsik.ArmAngleInterval(arm, margin=0.5, gain=10.0)
    runs = {}
    for name, commanded in (("default", command), ("interval", policy.command(command))):
        solver = srsik.SingularityConsistentSolver(arm)
        runs[name] = srsik.simulate(solver, q0, commanded, 3.0, 5e-3, progress=False)
    return arm, command, runs


def rotation_angle(r: np.ndarray) -> np.ndarray:
    """Angles (N,) of rotation matrices (N, 3, 3), robust near 0 (atan2 of sin and cos)."""
    cosine = 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0)
    axis = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], 1)
    return np.arctan2(0.5 * np.linalg.norm(axis, axis=1), cosine)


def rodrigues(omega: np.ndarray, t: np.ndarray) -> np.ndarray:
    """exp([omega] t) for each t: (N, 3, 3)."""
    theta = np.linalg.norm(omega)
    x, y, z = omega / theta
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    a = (theta * t)[:, None, None]
    return np.eye(3)[None] + np.sin(a) * k[None] + (1.0 - np.cos(a)) * (k @ k)[None]


def test_policy_limit_distances_recomputed_from_the_trajectories(result, policy_runs):
    arm, _, runs = policy_runs
    m = result["policy"]
    limits = np.array(arm.position_limits)  # (7, 2): the arm's own limits
    for name, run in runs.items():
        r = m["runs"][name]
        assert run.status == r["status"] == "completed" and r["samples"] == len(run.q)
        gap = np.minimum(run.q - limits[:, 0], limits[:, 1] - run.q)  # (N, 7)
        k, j = np.unravel_index(np.argmin(gap), gap.shape)
        assert r["min_distance_to_limit_rad"] == pytest.approx(gap[k, j], abs=1e-15)
        assert r["nearest_joint"] == j + 1
        near = gap.min(axis=1) < 1e-3
        # Left-point rule: a step counts when the joint is near a limit at its start.
        time_near = sum(run.time[i + 1] - run.time[i] for i in range(len(run.q) - 1) if near[i])
        assert r["time_within_at_limit_s"] == pytest.approx(time_near, abs=1e-12)
        assert (r["scale_min"], r["scale_max"]) == (run.scale.min(), run.scale.max())
        psi = np.unwrap([srsik.arm_angle(arm, q) for q in run.q])
        assert r["psi_every_half_second_rad"] == pytest.approx(psi[::100], abs=1e-12)
        assert (r["psi_min_rad"], r["psi_max_rad"]) == pytest.approx((psi.min(), psi.max()))
    default, interval = m["runs"]["default"], m["runs"]["interval"]
    # What the demonstration shows: the default avoidance parks joint 7 on its limit, the
    # interval policy keeps every joint well clear; the flange is never slowed (b = 1).
    assert default["nearest_joint"] == 7 and default["min_distance_to_limit_rad"] < 1e-5
    assert default["time_within_at_limit_s"] >= 0.7
    assert interval["min_distance_to_limit_rad"] > 0.3
    assert interval["time_within_at_limit_s"] == 0.0
    for r in (default, interval):
        assert r["scale_min"] == r["scale_max"] == 1.0


def test_policy_flange_direction_and_curve(result, policy_runs):
    arm, command, runs = policy_runs
    twist = command.twist
    h = 1e-5
    for name, run in runs.items():
        r = result["policy"]["runs"][name]
        assert 0.0 <= r["linear_directional_error_rad"] < 1e-12
        assert 0.0 <= r["angular_directional_error_rad"] < 1e-12
        # The flange twist by central differences of FK along each sample's joint rates.
        ahead, behind = arm.fk_batch(run.q + h * run.qdot), arm.fk_batch(run.q - h * run.qdot)
        v = (ahead[:, :3, 3] - behind[:, :3, 3]) / (2 * h)
        rel = np.einsum("nij,nkj->nik", ahead[:, :3, :3], behind[:, :3, :3])
        w = np.stack(
            [rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]],
            1,
        ) / (4 * h)  # sin(2h|w|)/(2h) ~ |w|
        for achieved, part in ((v, twist[:3]), (w, twist[3:])):
            cosine = achieved @ part / np.linalg.norm(achieved, axis=1) / np.linalg.norm(part)
            # The finite differences bound the directional error to their own accuracy.
            assert np.all(np.arccos(np.clip(cosine, -1, 1)) < 1e-6)
            assert np.linalg.norm(achieved, axis=1) == pytest.approx(np.linalg.norm(part), rel=1e-6)
        # The flange against the commanded curve p0 + v s, exp([omega] s) R0 (closed form),
        # s of the line's nearest point; b = 1 throughout, so s is the time.
        poses = arm.fk_batch(run.q)
        p0, r0 = poses[0, :3, 3], poses[0, :3, :3]
        offsets = poses[:, :3, 3] - p0
        along = offsets @ twist[:3] / (twist[:3] @ twist[:3])
        assert np.max(np.abs(along - run.time)) < 1e-8
        off_line = np.linalg.norm(offsets - np.outer(along, twist[:3]), axis=1)
        assert r["max_position_deviation_m"] == pytest.approx(off_line.max(), abs=1e-13)
        relative = np.einsum("nji,njk->nik", rodrigues(twist[3:], along) @ r0, poses[:, :3, :3])
        assert r["max_orientation_deviation_rad"] == pytest.approx(
            rotation_angle(relative).max(), abs=1e-12
        )
        assert r["max_position_deviation_m"] < 1e-9 and r["max_orientation_deviation_rad"] < 1e-8
    # Both runs follow the same flange curve: the same poses, so the same feasible sets.
    a, b = (arm.fk_batch(run.q) for run in runs.values())
    assert np.max(np.abs(a - b)) < 1e-9
    assert result["policy"]["feasible_set_same_piece_count"]
    assert result["policy"]["feasible_set_max_end_difference_rad"] < 1e-8


def test_policy_psi_depth_in_the_feasible_set(result, policy_runs):
    arm, _, runs = policy_runs
    limits = np.array(arm.position_limits)

    def feasible(pose, psi, signs):
        try:
            q = srsik.ik(arm, pose, float(psi), signs)
        except srsik.SrsikError:
            return False
        return bool(np.all((q >= limits[:, 0]) & (q <= limits[:, 1])))

    interval = result["policy"]["runs"]["interval"]
    depth = interval["min_depth_in_feasible_set_rad"]
    assert depth > 0.4 and interval["samples_outside_feasible_set"] == 0
    run = runs["interval"]
    closest = math.inf
    for q in run.q[::20]:
        pose, signs, psi = arm.fk(q), srsik.branch(arm, q), srsik.arm_angle(arm, q)
        # Every arm angle within the reported depth of psi keeps every joint inside...
        around = psi + np.linspace(-0.999 * depth, 0.999 * depth, 41)
        assert all(feasible(pose, x, signs) for x in around)
        # ... and the nearest infeasible arm angle, by bisection on a fine scan, is no nearer.
        scan = psi + np.linspace(-math.pi, math.pi, 2001)
        bad = np.array([not feasible(pose, x, signs) for x in scan])
        if bad.any():
            closest = min(closest, float(np.min(np.abs(scan[bad] - psi))))
    assert closest >= depth - 2 * math.pi / 2000
    # The default avoidance drives psi onto an end of the set (a joint at its limit).
    default = result["policy"]["runs"]["default"]
    assert 0.0 <= default["min_depth_in_feasible_set_rad"] < 1e-5
    assert default["branches"] == interval["branches"] == [list(srsik.branch(arm, run.q[0]))]


def test_depth_in_set_on_the_circle():
    depth = section_ik.depth_in_set
    # A set through pi: (1, pi) and (-pi, -2) are one arc from 1 to 2 pi - 2; psi = 3 is
    # (pi - 3) + (pi - 2) from its far end and 2 from its near one.
    assert depth(3.0, [(-math.pi, -2.0), (1.0, math.pi)]) == pytest.approx(2 * math.pi - 5)
    assert depth(0.0, [(-math.pi, -2.0), (1.0, math.pi)]) == pytest.approx(-1.0)
    assert depth(-1.5, [(-math.pi, -2.0), (1.0, math.pi)]) == pytest.approx(-0.5)
    assert depth(0.25, [(0.0, 1.0)]) == pytest.approx(0.25)
    assert depth(0.0, [(-math.pi, math.pi)]) == math.inf
    assert depth(0.0, []) == -math.inf


def test_policy_figure_and_text(result):
    m = result["policy"]
    path = Path(m["figure"])
    assert path.exists() and path.stat().st_size > 20_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.name == "position_ik_limit_policy.png"
    doc = Document()
    section_ik.section(doc, doc, result)  # report and details in one
    text = doc.markdown(path.parent)
    default, interval = m["runs"]["default"], m["runs"]["interval"]
    assert (
        f"| time within 0.001 rad of a limit | {default['time_within_at_limit_s']:.3f} s | "
        f"{interval['time_within_at_limit_s']:.3f} s |" in text
    )
    assert f"{section_ik.number(default['min_distance_to_limit_rad'])} rad (joint 7)" in text
    assert "position_ik_limit_policy.png" in text
    assert "the interval policy keeps every joint at least" in text
    # Had the interval policy, too, reached a limit, the text would say so.
    touched = {**interval, "time_within_at_limit_s": 0.125}
    changed = {**result, "policy": {**m, "runs": {**m["runs"], "interval": touched}}}
    doc = Document()
    section_ik.section(doc, doc, changed)
    text = doc.markdown(path.parent)
    assert "the interval policy keeps every joint" not in text
    assert (
        "the interval policy, too, brings a joint within 0.001 rad of a limit, for 0.125 s" in text
    )
