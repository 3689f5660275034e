"""The report's section "Position-level IK": round trips, exact intervals against sampling, the
passage of the elbow boundary along a path, the figure of the feasible arm angles, and the
interval-based joint-limit policy against the default avoidance.

Built on the public API only (:func:`srsik.arm_angle`, :func:`srsik.branch`, :func:`srsik.ik`,
:func:`srsik.ik_all`, :func:`srsik.feasible_arm_angles`, :func:`srsik.ik_batch`,
:func:`srsik.ik_path`, :class:`srsik.PathFollower`, :func:`srsik.simulate`,
:class:`srsik.ArmAngleInterval`). :func:`run_ik` is one worker task: it measures every number
(seeded) and draws the figures; :func:`section` writes the text from those numbers
(``docs/position_ik.md`` explains the mathematics, ``docs/derivation.md`` section 28 the
policy).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

import srsik
from srsik import SRSArm
from srsik.motion.metrics import directional_errors, twist_path_deviation
from srsik.paths.commands import Command
from srsik.reproduce import plots
from srsik.reproduce.cases import tangent_circle
from srsik.reproduce.report.document import Document
from srsik.reproduce.report.narrative import DETAILS, number

#: The presets of the round trips, by their constructor's name.
PRESETS = ("paper", "kuka_iiwa7", "kuka_iiwa14", "kuka_med7", "kuka_med14", "kuka_lwr4")
#: The arm-angle scans the exact intervals are compared with: samples on [-pi, pi], both ends.
SCANS = (73, 2048)
#: A sampled feasible (infeasible) arm angle this close (rad) to an interval end may fall on
#: either side: the ends are roots of the limit-crossing equations, exact to ~1e-15 rad,
#: ~sqrt(eps) where a joint is stationary at its limit (docs/position_ik.md section 3).
MARGIN = 1e-7
#: Two of ik_all's solutions count as distinct when they differ by more than this (rad, max
#: over joints, modulo 2 pi).
DISTINCT = 1e-6
#: Half-width (rad) of the narrow joint box around a known configuration.
NARROW = 1e-4
#: Joint-box half-widths (rad) the random boxes are drawn from (each side a random fraction).
BOX_WIDTHS = (0.02, 0.1, 0.3, 1.0, 3.0)
#: The follower's run through the outer boundary: the tangent wrist circle of
#: ``docs/position_ik.md`` section 7 (radius m, tilt rad, rad either side of the contact).
PASSAGE = {"radius": 0.3, "tilt": 0.6, "angle": 0.3, "speed": 0.2, "dt": 4e-3}
#: The backend of the section's ik_batch and ik_path calls. The section runs in a worker the
#: report's process pool forks, and numba's OpenMP threading layer aborts a parallel kernel in
#: a child forked from a process that has used it (as a test session may have): the batch
#: calls take the NumPy reference (the same angles to round-off, docs/position_ik.md section 5).
#: The one-pose calls (ik, ik_all, feasible_arm_angles) run serial kernels and stay compiled.
BATCH_BACKEND = "numpy"
#: Arm-angle samples of the figure.
FIGURE_SAMPLES = 1441

#: The joint-limit policy demonstration (docs/derivation.md section 28): a KUKA iiwa 14 start
#: and a constant flange twist (m/s, rad/s, base frame) under which the default avoidance runs
#: joint 7 onto its limit; RK4 for ``duration`` s at step ``dt`` s; the interval policy's
#: margin (rad) and gain (1/s).
POLICY: dict[str, Any] = {
    "q0": (1.526, 0.387, 1.289, -0.464, 0.181, -0.891, 2.122),
    "twist": (0.093, -0.006, -0.036, 0.033, -0.043, 0.193),
    "duration": 3.0,
    "dt": 5e-3,
    "margin": 0.5,
    "gain": 10.0,
}
#: Within this of a limit (rad) a joint counts as at it.
AT_LIMIT = 1e-3
#: The demonstration's runs, by their key in the metrics: the default policy, the interval one.
POLICY_RUNS = ("default", "interval")
#: The figure samples the feasible set every this many steps.
POLICY_FIGURE_EVERY = 5

CAPTION = (
    "The feasible arm angles of one KUKA iiwa 14 pose (a random configuration inside the "
    "limits, on its own branch): each joint of the branch as a function of the arm angle psi, "
    "its limits dashed, the feasible set `feasible_arm_angles` returns shaded green, the "
    "configuration's own psi dotted. q4 does not depend on psi."
)


def wrapped(angle: np.ndarray) -> np.ndarray:
    """Angles moved by 2 pi into [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


def _configurations(arm: SRSArm, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 7) random configurations inside the limits (uniform in [-pi, pi] without),
    each with a defined arm angle and branch."""
    lower = np.full(7, -math.pi) if arm.lower_limits is None else arm.lower_limits
    upper = np.full(7, math.pi) if arm.upper_limits is None else arm.upper_limits
    found: list[np.ndarray] = []
    while len(found) < count:
        q = rng.uniform(lower, upper)
        try:
            srsik.arm_angle(arm, q), srsik.branch(arm, q)
        except srsik.SrsikError:  # an undefined arm angle or sign: draw again
            continue
        found.append(q)
    return np.array(found)


def round_trips(arm: SRSArm, count: int, seed: int) -> dict[str, Any]:
    """ik(fk(q), arm_angle(q), branch(q)) against q, and ik_all's eight solutions, on ``count``
    random configurations."""
    rng = np.random.default_rng(seed)
    worst_q = worst_fk = worst_all_fk = 0.0
    eight = contains_q = 0
    closest = math.inf
    for q in _configurations(arm, count, rng):
        pose = arm.fk(q)
        psi = srsik.arm_angle(arm, q)
        solution = srsik.ik(arm, pose, psi, srsik.branch(arm, q))
        worst_q = max(worst_q, float(np.max(np.abs(wrapped(solution - q)))))
        worst_fk = max(worst_fk, float(np.max(np.abs(arm.fk(solution) - pose))))
        solutions = np.array([x for _, x in srsik.ik_all(arm, pose, psi)])
        worst_all_fk = max(
            worst_all_fk, float(np.max(np.abs(arm.fk_batch(solutions) - pose[None])))
        )
        apart = np.max(np.abs(wrapped(solutions[:, None] - solutions[None])), axis=2)
        pairs = apart[np.triu_indices(len(solutions), 1)]
        closest = min(closest, float(pairs.min()))
        eight += int(len(solutions) == 8 and pairs.min() > DISTINCT)
        contains_q += int(np.min(np.max(np.abs(wrapped(solutions - q)), axis=1)) <= 1e-9)
    return {
        "configurations": count,
        "has_limits": arm.position_limits is not None,
        "max_joint_error_mod_2pi_rad": worst_q,
        "max_fk_residual": worst_fk,
        "ik_all_max_fk_residual": worst_all_fk,
        "poses_with_8_distinct": eight,
        "poses_where_ik_all_contains_q": contains_q,
        "smallest_distance_between_solutions_rad": closest,
    }


def _box_arm(arm: SRSArm, lower: np.ndarray, upper: np.ndarray) -> SRSArm:
    return replace(arm, position_limits=tuple(zip(lower.tolist(), upper.tolist(), strict=True)))


def scan(arm: SRSArm, pose: np.ndarray, signs: tuple[int, int, int], samples: int) -> np.ndarray:
    """The arm-angle scan: ``samples`` arm angles on [-pi, pi] (both ends) and whether ik there
    has every joint inside the limits ((samples,) bool). One ik_batch call: ik row by row."""
    psi = np.linspace(-math.pi, math.pi, samples)
    poses = np.broadcast_to(pose, (samples, 4, 4))
    batch = srsik.ik_batch(arm, poses, psi, signs, backend=BATCH_BACKEND)
    inside = np.all((batch.q >= arm.lower_limits) & (batch.q <= arm.upper_limits), axis=1)
    return batch.ok & inside


def _member(psi: np.ndarray, intervals: list[tuple[float, float]]) -> tuple[np.ndarray, ...]:
    """Whether each psi is in the intervals, and whether it is within MARGIN of an end."""
    member = np.zeros(len(psi), dtype=bool)
    for low, high in intervals:
        member |= (psi >= low) & (psi <= high)
    ends = np.array([end for interval in intervals for end in interval] + [np.inf])
    near = np.min(np.abs(psi[:, None] - ends[None, :]), axis=1) <= MARGIN
    return member, near


def _pieces(intervals: list[tuple[float, float]]) -> list[list[tuple[float, float]]]:
    """The intervals as sets on the circle: a set through psi = pi, returned as (low, pi) and
    (-pi, high), is one piece."""
    pieces = [[interval] for interval in intervals]
    if len(pieces) > 1 and pieces[0][0][0] == -math.pi and pieces[-1][-1][1] == math.pi:
        pieces[0] = pieces.pop() + pieces[0]
    return pieces


def random_box_cases(count: int, seed: int) -> list[tuple[SRSArm, np.ndarray]]:
    """``count`` (arm, q): q a random iiwa 14 configuration inside its limits, the arm the
    iiwa 14 with a random joint box around q (each side a random fraction of a half-width
    drawn from :data:`BOX_WIDTHS`), so that the exact set is never empty."""
    base = SRSArm.kuka_iiwa14()
    rng = np.random.default_rng(seed)
    cases = []
    for q in _configurations(base, count, rng):
        widths = rng.choice(BOX_WIDTHS, size=(2, 7))
        lower = q - widths[0] * rng.uniform(0, 1, 7)
        cases.append((_box_arm(base, lower, q + widths[1] * rng.uniform(0, 1, 7)), q))
    return cases


def intervals_against_scans(count: int, seed: int) -> dict[str, Any]:
    """On :func:`random_box_cases`, q's branch: what the scans of :data:`SCANS` miss."""
    totals = {
        n: {"poses_none_found": 0, "missed_pieces": 0, "missed_measure_rad": 0.0} for n in SCANS
    }
    outside = inside_infeasible = nonempty = pieces_total = contains = 0
    measure = 0.0
    narrowest = math.inf
    for arm, q in random_box_cases(count, seed):
        pose, signs = arm.fk(q), srsik.branch(arm, q)
        intervals = srsik.feasible_arm_angles(arm, pose, signs)
        nonempty += bool(intervals)
        psi_q = srsik.arm_angle(arm, q)
        contains += any(low <= psi_q <= high for low, high in intervals)
        pieces = _pieces(intervals)
        pieces_total += len(pieces)
        widths_of = [sum(high - low for low, high in piece) for piece in pieces]
        measure += sum(widths_of)
        narrowest = min([narrowest, *widths_of])
        for n in SCANS:
            psi = np.linspace(-math.pi, math.pi, n)
            feasible = scan(arm, pose, signs, n)
            member, near = _member(psi, intervals)
            outside += int(np.sum(feasible & ~member & ~near))
            inside_infeasible += int(np.sum(~feasible & member & ~near))
            entry = totals[n]
            entry["poses_none_found"] += int(bool(intervals) and not feasible.any())
            for piece, width in zip(pieces, widths_of, strict=True):
                hit = np.zeros(n, dtype=bool)
                for low, high in piece:
                    hit |= feasible & (psi >= low) & (psi <= high)
                if not hit.any():
                    entry["missed_pieces"] += 1
                    entry["missed_measure_rad"] += width
    return {
        "poses": count,
        "box_half_widths_rad": list(BOX_WIDTHS),
        "poses_with_nonempty_set": nonempty,
        "poses_set_contains_own_arm_angle": contains,
        "pieces": pieces_total,
        "total_measure_rad": measure,
        "narrowest_piece_rad": narrowest,
        "margin_rad": MARGIN,
        "sampled_feasible_outside_intervals": outside,
        "sampled_infeasible_inside_intervals": inside_infeasible,
        "scans": {
            str(n): {
                **entry,
                "fraction_poses_none_found": entry["poses_none_found"] / count,
                "missed_measure_fraction": entry["missed_measure_rad"] / measure,
            }
            for n, entry in totals.items()
        },
    }


def narrow_box(seed: int) -> dict[str, Any]:
    """Limits q +- NARROW around one random iiwa 14 configuration q."""
    base = SRSArm.kuka_iiwa14()
    q = _configurations(base, 1, np.random.default_rng(seed))[0]
    arm = _box_arm(base, q - NARROW, q + NARROW)
    pose, signs = arm.fk(q), srsik.branch(arm, q)
    intervals = srsik.feasible_arm_angles(arm, pose, signs)
    psi_q = srsik.arm_angle(arm, q)
    return {
        "half_width_rad": NARROW,
        "q_rad": q.tolist(),
        "branch": list(signs),
        "arm_angle_rad": psi_q,
        "intervals_rad": [list(interval) for interval in intervals],
        "width_rad": sum(high - low for low, high in intervals),
        "contains_arm_angle": any(low <= psi_q <= high for low, high in intervals),
        "scan_hits": {str(n): int(scan(arm, pose, signs, n).sum()) for n in SCANS},
    }


def passage() -> dict[str, Any]:
    """A PathFollower run on the wrist circle tangent to the outer boundary, its poses fed to
    ik_path: the FK of the run's joints, and the geometric path's poses at the run's s."""
    arm = SRSArm.paper()
    p = PASSAGE
    path, q0 = tangent_circle(
        arm,
        p["radius"],
        [0.6, 0.3, 0.74],
        [0.3, -1.0, 0.2],
        tilt=p["tilt"],
        angle_before=p["angle"],
        angle_after=p["angle"],
    )
    follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, p["speed"])
    run = follower.run(q0, duration=path.s_end / p["speed"], dt=p["dt"], progress=False)
    s4 = run.elbow_index
    sign_changes = np.flatnonzero(np.sign(s4[1:]) != np.sign(s4[:-1])) + 1
    psi = np.array([srsik.arm_angle(arm, q) for q in run.q])
    feeds = {}
    for name, poses in (
        ("fk_of_run", arm.fk_batch(run.q)),
        ("path_poses", np.array([path.pose(s) for s in run.s])),
    ):
        result = srsik.ik_path(arm, poses, psi, run.q[0], convention="srsik", backend=BATCH_BACKEND)
        feeds[name] = {
            "elbow_changes": list(result.elbow_changes),
            "branches_equal_run": bool(
                all(
                    tuple(b) == srsik.branch(arm, q)
                    for b, q in zip(result.branches, run.q, strict=True)
                )
            ),
            "max_joint_difference_rad": float(np.max(np.abs(result.q - run.q))),
            "max_joint_step_rad": result.max_joint_step,
        }
    steps = np.abs(wrapped(np.diff(psi)))
    k = int(sign_changes[0]) if len(sign_changes) else None
    return {
        **{key: float(value) for key, value in p.items()},
        "samples": len(run.q),
        "s4_sign_changes": sign_changes.tolist(),
        "s4_before_after": [float(s4[k - 1]), float(s4[k])] if k is not None else None,
        "min_abs_s4": float(np.abs(s4).min()),
        "arm_angle_step_at_change_rad": float(wrapped(psi[k] - psi[k - 1]))
        if k is not None
        else None,
        "max_other_arm_angle_step_rad": float(np.delete(steps, k - 1).max())
        if k is not None
        else float(steps.max()),
        "branch_before": list(srsik.branch(arm, run.q[0])),
        "branch_after": list(srsik.branch(arm, run.q[-1])),
        "follower_max_position_error_m": float(run.position_error.max()),
        "ik_path": feeds,
    }


def _figure_pose(seed: int) -> tuple[SRSArm, np.ndarray, tuple[int, int, int]]:
    """The first random iiwa 14 configuration inside its limits whose feasible set on its own
    branch has at least two pieces and covers less than 80 % of the circle."""
    arm = SRSArm.kuka_iiwa14()
    rng = np.random.default_rng(seed)
    while True:
        q = _configurations(arm, 1, rng)[0]
        signs = srsik.branch(arm, q)
        intervals = srsik.feasible_arm_angles(arm, arm.fk(q), signs)
        total = sum(high - low for low, high in intervals)
        if len(_pieces(intervals)) >= 2 and total < 0.8 * 2 * math.pi:
            return arm, q, signs


def feasibility_figure(folder: Path, seed: int) -> dict[str, Any]:
    """The figure: each joint of one branch against psi, its limits, the feasible set shaded."""
    arm, q, signs = _figure_pose(seed)
    pose = arm.fk(q)
    intervals = srsik.feasible_arm_angles(arm, pose, signs)
    psi = np.linspace(-math.pi, math.pi, FIGURE_SAMPLES)
    poses = np.broadcast_to(pose, (len(psi), 4, 4))
    batch = srsik.ik_batch(arm, poses, psi, signs, backend=BATCH_BACKEND)
    figure = Figure(figsize=(11, 8.5), layout="constrained")
    axes = figure.subplots(4, 2, sharex=True).ravel()
    psi_q = srsik.arm_angle(arm, q)
    assert arm.lower_limits is not None and arm.upper_limits is not None
    for j, ax in enumerate(axes[:7]):
        values = np.degrees(batch.q[:, j])
        values[1:][np.abs(np.diff(values)) > 180.0] = np.nan  # a 2 pi wrap: no line across
        ax.plot(psi, values, color="C0", lw=1.4)
        for limit in (arm.lower_limits[j], arm.upper_limits[j]):
            ax.axhline(math.degrees(limit), color="C3", ls="--", lw=1)
        for low, high in intervals:
            ax.axvspan(low, high, color="C2", alpha=0.2, lw=0)
        ax.axvline(psi_q, color="k", ls=":", lw=1)
        ax.set_ylabel(f"joint {j + 1} (deg)")
    ax = axes[7]
    for low, high in intervals:
        ax.axvspan(low, high, color="C2", alpha=0.35, lw=0)
    ax.axvline(psi_q, color="k", ls=":", lw=1)
    ax.set_yticks([])
    ax.set_ylabel("feasible")
    for ax in axes[6:]:
        ax.set_xlabel("arm angle psi (rad)")
        ax.set_xlim(-math.pi, math.pi)
    figure.suptitle(f"KUKA iiwa 14, branch {signs}: joints against the arm angle")
    path = plots.save_figure(figure, Path(folder) / "position_ik_feasible_arm_angles.png")
    return {
        "q_rad": q.tolist(),
        "branch": list(signs),
        "arm_angle_rad": psi_q,
        "intervals_rad": [list(interval) for interval in intervals],
        "measure_rad": sum(high - low for low, high in intervals),
        "figure": str(path),
        "caption": CAPTION,
    }


def policy_runs() -> tuple[SRSArm, srsik.ConstantTwist, dict[str, srsik.Trajectory]]:
    """The demonstration's two runs of :data:`POLICY`: ``SingularityConsistentSolver`` with its
    default ``LimitPolicy``, once on the plain command, once on the command of
    ``ArmAngleInterval(arm, margin, gain)``."""
    p = POLICY
    arm = SRSArm.kuka_iiwa14()
    command = srsik.ConstantTwist(np.array(p["twist"]))
    interval = srsik.ArmAngleInterval(arm, margin=p["margin"], gain=p["gain"])
    commands: dict[str, Command] = {
        POLICY_RUNS[0]: command,
        POLICY_RUNS[1]: interval.command(command),
    }
    runs = {}
    for name, commanded in commands.items():
        solver = srsik.SingularityConsistentSolver(arm)
        runs[name] = srsik.simulate(
            solver, np.array(p["q0"]), commanded, p["duration"], p["dt"], progress=False
        )
    return arm, command, runs


def _ends(intervals: list[tuple[float, float]]) -> np.ndarray:
    """The ends of a feasible set on the circle: the cut at +-pi of a set through pi is none."""
    ends = [end for interval in intervals for end in interval]
    if len(intervals) >= 1 and ends[0] == -math.pi and ends[-1] == math.pi:
        ends = ends[1:-1]
    return np.array(ends)


def depth_in_set(psi: float, intervals: list[tuple[float, float]]) -> float:
    """How far (rad) arm angle ``psi`` lies inside the feasible set, along the circle: the
    distance to the nearest end, negative outside the set; inf for the whole circle, -inf for
    the empty set."""
    ends = _ends(intervals)
    if not intervals or not len(ends):
        return -math.inf if not intervals else math.inf
    psi = float(wrapped(np.asarray(psi)))
    distance = float(np.min(np.abs(wrapped(psi - ends))))
    member = any(low <= psi <= high for low, high in intervals)
    return distance if member else -distance


def _policy_figures(
    arm: SRSArm, run: srsik.Trajectory, command: srsik.ConstantTwist
) -> dict[str, Any]:
    """One run's numbers: limit distances, time at a limit, b, flange errors, psi."""
    assert arm.lower_limits is not None and arm.upper_limits is not None
    distance = np.minimum(run.q - arm.lower_limits, arm.upper_limits - run.q)
    nearest = distance.min(axis=1)
    errors = directional_errors(run)
    position, orientation = twist_path_deviation(run, command)
    psi = np.unwrap([srsik.arm_angle(arm, q) for q in run.q])
    depth = np.array(
        [
            depth_in_set(x, srsik.feasible_arm_angles(arm, arm.fk(q), srsik.branch(arm, q)))
            for x, q in zip(psi, run.q, strict=True)
        ]
    )
    step = max(1, round(0.5 / run.dt))
    return {
        "status": run.status,
        "samples": len(run.q),
        "min_distance_to_limit_rad": float(nearest.min()),
        "nearest_joint": int(np.argmin(distance.min(axis=0))) + 1,
        "time_within_at_limit_s": float(np.diff(run.time)[nearest[:-1] < AT_LIMIT].sum()),
        "scale_min": float(run.scale.min()),
        "scale_max": float(run.scale.max()),
        "linear_directional_error_rad": errors["linear"].max_against_scaled,
        "angular_directional_error_rad": errors["angular"].max_against_scaled,
        "max_position_deviation_m": float(position.max()),
        "max_orientation_deviation_rad": float(orientation.max()),
        "psi_every_half_second_rad": psi[::step].tolist(),
        "psi_min_rad": float(psi.min()),
        "psi_max_rad": float(psi.max()),
        "min_depth_in_feasible_set_rad": float(depth.min()),
        "samples_outside_feasible_set": int(np.sum(depth < 0)),
        "branches": [list(b) for b in sorted({srsik.branch(arm, q) for q in run.q})],
    }


POLICY_CAPTION = (
    "The interval policy against the default avoidance on the KUKA iiwa 14 (constant flange "
    "twist, 3 s): top, the arm angle psi of both runs over time, the feasible set of the moving "
    "pose on its branch (`ArmAngleInterval.intervals`, every {every} steps) shaded green; "
    "bottom, the distance of the nearest joint from its limits, log scale, {at_limit:g} rad "
    "dashed."
)


def _policy_figure(
    folder: Path,
    arm: SRSArm,
    runs: dict[str, srsik.Trajectory],
    sampled: list[list[tuple[float, float]]],
    every: int,
) -> Path:
    """psi of both runs over time over the feasible set ``sampled`` every ``every`` steps
    (vertical bars), and the nearest joint's distance from its limits."""
    p = POLICY
    figure = Figure(figsize=(10, 7), layout="constrained")
    top, bottom = figure.subplots(2, 1, sharex=True)
    width = every * p["dt"]
    for k in (-1, 0, 1):
        times, lows, heights = [], [], []
        for t, intervals in zip(runs["interval"].time[::every], sampled, strict=True):
            for low, high in intervals:
                times.append(t)
                lows.append(low + 2 * math.pi * k)
                heights.append(high - low)
        top.bar(
            times,
            heights,
            width,
            lows,
            align="edge",
            color="C2",
            alpha=0.25,
            lw=0,
            label="feasible psi" if k == 0 else None,
        )
    psi_all = []
    for color, (name, label) in zip(
        ("C0", "C1"),
        (
            ("default", "default LimitPolicy"),
            ("interval", f"ArmAngleInterval(margin={p['margin']:g}, gain={p['gain']:g})"),
        ),
        strict=True,
    ):
        run = runs[name]
        psi = np.unwrap([srsik.arm_angle(arm, q) for q in run.q])
        psi_all.append(psi)
        top.plot(run.time, psi, color=color, lw=1.6, label=label)
        assert arm.lower_limits is not None and arm.upper_limits is not None
        nearest = np.minimum(run.q - arm.lower_limits, arm.upper_limits - run.q).min(axis=1)
        bottom.semilogy(run.time, np.maximum(nearest, 1e-12), color=color, lw=1.6, label=label)
    low = min(-math.pi, *(float(x.min()) for x in psi_all))
    high = max(math.pi, *(float(x.max()) for x in psi_all))
    top.set_ylim(low - 0.1, high + 0.1)
    top.set_ylabel("arm angle psi (rad)")
    top.legend(loc="lower left", fontsize=8)
    bottom.axhline(AT_LIMIT, color="k", ls="--", lw=1)
    bottom.set_ylabel("nearest joint to its limits (rad)")
    bottom.set_xlabel("time (s)")
    bottom.set_xlim(0.0, p["duration"])
    bottom.legend(loc="lower left", fontsize=8)
    figure.suptitle("KUKA iiwa 14: the arm angle and the feasible intervals under two policies")
    return plots.save_figure(figure, Path(folder) / "position_ik_limit_policy.png")


def policy_demonstration(folder: Path) -> dict[str, Any]:
    """Both runs of :func:`policy_runs`, their numbers and the figure."""
    arm, command, runs = policy_runs()
    p = POLICY
    policy = srsik.ArmAngleInterval(arm, margin=p["margin"], gain=p["gain"])
    result: dict[str, Any] = {
        "arm": "kuka_iiwa14",
        "q0_rad": list(p["q0"]),
        "twist": list(p["twist"]),
        "duration_s": p["duration"],
        "dt_s": p["dt"],
        "method": runs["default"].method,
        "margin_rad": p["margin"],
        "gain_per_s": p["gain"],
        "at_limit_rad": AT_LIMIT,
        "runs": {name: _policy_figures(arm, run, command) for name, run in runs.items()},
    }
    # The feasible set is a function of the pose and the branch: the same in both runs, which
    # follow the same flange curve, whatever psi does.
    every = POLICY_FIGURE_EVERY
    sampled = {name: [policy.intervals(q) for q in run.q[::every]] for name, run in runs.items()}
    same = [len(a) == len(b) for a, b in zip(sampled["default"], sampled["interval"], strict=True)]
    result["feasible_set_same_piece_count"] = all(same)
    result["feasible_set_max_end_difference_rad"] = (
        max(
            float(np.max(np.abs(np.array(a) - np.array(b)), initial=0.0))
            for a, b in zip(sampled["default"], sampled["interval"], strict=True)
        )
        if all(same)
        else None
    )
    path = _policy_figure(Path(folder), arm, runs, sampled["interval"], every)
    result["figure_sample_every_steps"] = every
    result["figure"] = str(path)
    result["caption"] = POLICY_CAPTION.format(every=every, at_limit=AT_LIMIT)
    return result


def run_ik(
    folder: Path,
    *,
    configurations: int = 300,
    poses: int = 300,
    seed: int = 20,
) -> dict[str, Any]:
    """Every number of the section and its figure (written into ``folder``): round trips on
    ``configurations`` random configurations of each preset, ``poses`` random iiwa 14 poses with
    random joint boxes, the narrow box, the passage, the figure and the joint-limit policy's
    demonstration (not random); seeded by ``seed``."""
    started = time.perf_counter()
    timing: dict[str, float] = {}

    def timed(name: str, value: Any) -> Any:
        nonlocal started
        now = time.perf_counter()
        timing[name] = now - started
        started = now
        return value

    arm = SRSArm.kuka_iiwa14()  # the compiled kernels' first calls: loaded (or compiled)
    pose = arm.fk(np.full(7, 0.3))
    srsik.feasible_arm_angles(arm, pose, (1, 1, 1))
    timed("loading_kernels", srsik.ik_all(arm, pose, 0.0))
    result: dict[str, Any] = {
        "round_trips": timed(
            "round_trips",
            {
                name: round_trips(getattr(SRSArm, name)(), configurations, seed + k)
                for k, name in enumerate(PRESETS)
            },
        ),
        "intervals": timed("intervals", intervals_against_scans(poses, seed + 10)),
        "narrow_box": timed("narrow_box", narrow_box(seed + 11)),
        "passage": timed("passage", passage()),
        "figure": timed("figure", feasibility_figure(Path(folder), seed + 12)),
        "policy": timed("policy", policy_demonstration(Path(folder))),
    }
    result["runtime_s"] = {**timing, "total": sum(timing.values())}
    return result


# ------------------------------------------------------------------------------------ text
def section(doc: Document, details: Document, result: dict[str, Any]) -> None:
    """The position-level IK section from :func:`run_ik`'s result: the headline and the
    feasible-set figure into ``doc``, the measurements into ``details``."""
    doc.heading(3, "Position-level IK: the arm angle, the eight branches, the feasible intervals")
    runtime = result["runtime_s"]
    trips, intervals = result["round_trips"], result["intervals"]
    worst = max(m["max_fk_residual"] for m in trips.values())
    consistent = (
        intervals["sampled_feasible_outside_intervals"] == 0
        and intervals["sampled_infeasible_inside_intervals"] == 0
    )
    doc.paragraph(
        "`srsik.ik(arm, pose, psi, branch)` is the closed form of an S-R-S arm at the arm angle "
        "psi (the elbow's angle about the shoulder-wrist line) on a branch (the signs of joints "
        "2, 4, 6); `srsik.feasible_arm_angles` gives the exact set of arm angles at which a "
        "branch keeps every joint inside its limits (docs/position_ik.md). Measured through "
        f"the public API, seeded: round trips on {len(trips)} presets with FK residuals at "
        f"most {number(worst)}; the exact feasible sets of {intervals['poses']} random iiwa 14 "
        "poses "
        + ("agree with dense scans" if consistent else "disagree with dense scans somewhere")
        + f" (the tables, the passage through the boundary and the joint-limit policy are on "
        f"[the details page]({DETAILS})). This part took {runtime['total']:.1f} s."
    )
    details.heading(2, "Position-level IK")
    details.paragraph(
        "Time of each part: "
        + ", ".join(f"{k.replace('_', ' ')} {v:.2f} s" for k, v in runtime.items() if k != "total")
        + "."
    )
    _round_trips(details, trips)
    _intervals(details, intervals, result["narrow_box"])
    _passage(details, result["passage"])
    figure = result["figure"]
    doc.paragraph(
        f"**The figure.** One iiwa 14 configuration inside its limits, branch "
        f"{tuple(figure['branch'])}, arm angle {figure['arm_angle_rad']:.4f} rad: its feasible "
        f"set is {_interval_list(figure['intervals_rad'])} rad "
        f"({figure['measure_rad']:.4f} rad in all)."
    )
    doc.image(Path(figure["figure"]), figure["caption"])
    _policy(details, result["policy"])


def _policy_rows(
    m: dict[str, Any], default: dict[str, Any], interval: dict[str, Any]
) -> list[list[str]]:
    """The demonstration's table: one row per measure, one column per run."""

    def b_range(r: dict[str, Any]) -> str:
        low, high = r["scale_min"], r["scale_max"]
        return f"{low:.4g}" if low == high else f"[{low:.4g}, {high:.4g}]"

    def psi_list(r: dict[str, Any]) -> str:
        return ", ".join(f"{x:.3f}" for x in r["psi_every_half_second_rad"])

    return [
        ["run status", *(r["status"] for r in (default, interval))],
        [
            "closest to a limit (joint)",
            *(
                f"{number(r['min_distance_to_limit_rad'])} rad (joint {r['nearest_joint']})"
                for r in (default, interval)
            ),
        ],
        [
            f"time within {m['at_limit_rad']:g} rad of a limit",
            *(f"{r['time_within_at_limit_s']:.3f} s" for r in (default, interval)),
        ],
        ["applied scale b", *(b_range(r) for r in (default, interval))],
        [
            "directional error, linear / angular (rad)",
            *(
                f"{number(r['linear_directional_error_rad'])} / "
                f"{number(r['angular_directional_error_rad'])}"
                for r in (default, interval)
            ),
        ],
        [
            "off the commanded curve",
            *(
                f"{number(r['max_position_deviation_m'])} m, "
                f"{number(r['max_orientation_deviation_rad'])} rad"
                for r in (default, interval)
            ),
        ],
        [
            "psi inside the feasible set, closest to its ends (rad)",
            *(
                f"{number(r['min_depth_in_feasible_set_rad'])}"
                + (
                    f" ({r['samples_outside_feasible_set']} of {r['samples']} samples outside)"
                    if r["samples_outside_feasible_set"]
                    else ""
                )
                for r in (default, interval)
            ),
        ],
        [
            f"psi at t = 0, 0.5, ..., {m['duration_s']:g} s (rad)",
            *(psi_list(r) for r in (default, interval)),
        ],
    ]


def _policy(doc: Document, m: dict[str, Any]) -> None:
    """The joint-limit policy's demonstration: the paragraph, the table, the figure."""
    default, interval = (m["runs"][name] for name in POLICY_RUNS)
    q0 = ", ".join(f"{x:g}" for x in m["q0_rad"])
    twist = ", ".join(f"{x:g}" for x in m["twist"])
    doc.paragraph(
        "**Keeping the arm angle inside its feasible interval.** `srsik.ArmAngleInterval` "
        "(docs/derivation.md section 28) reads, at every step, the exact feasible arm angles of "
        "the current pose on its branch and requests an arm-angle rate that keeps psi at least "
        "a margin inside the piece holding it; the solver realises it with the self-motion, the "
        f"flange moving as commanded. KUKA iiwa 14 from q0 = ({q0}) rad, constant flange twist "
        f"({twist}) (m/s, rad/s), {m['method'].upper()} at {m['dt_s'] * 1e3:g} ms for "
        f"{m['duration_s']:g} s, `srsik.SingularityConsistentSolver` with its default "
        "`LimitPolicy`, once on the plain command and once on "
        f"`ArmAngleInterval(arm, margin={m['margin_rad']:g}, gain={m['gain_per_s']:g})"
        ".command(command)`."
    )
    rows = _policy_rows(m, default, interval)
    doc.table(
        [
            "",
            "default LimitPolicy",
            f"ArmAngleInterval(margin={m['margin_rad']:g}, gain={m['gain_per_s']:g})",
        ],
        rows,
    )
    parked = default["time_within_at_limit_s"] > 0.0
    clear = interval["time_within_at_limit_s"] == 0.0
    same = m["feasible_set_max_end_difference_rad"]
    facts = [
        (
            f"The default avoidance runs joint {default['nearest_joint']} to within "
            f"{number(default['min_distance_to_limit_rad'])} rad of its limit and keeps it "
            f"within {m['at_limit_rad']:g} rad for {default['time_within_at_limit_s']:.3f} s"
            if parked
            else "The default avoidance keeps every joint more than "
            f"{m['at_limit_rad']:g} rad from its limits"
        ),
        (
            "the interval policy keeps every joint at least "
            f"{number(interval['min_distance_to_limit_rad'])} rad from its limits (joint "
            f"{interval['nearest_joint']} closest) and psi at least "
            f"{number(interval['min_depth_in_feasible_set_rad'])} rad inside the feasible set"
            if clear
            else "the interval policy, too, brings a joint within "
            f"{m['at_limit_rad']:g} rad of a limit, for "
            f"{interval['time_within_at_limit_s']:.3f} s"
        ),
    ]
    worst = max(
        r[key]
        for r in (default, interval)
        for key in ("linear_directional_error_rad", "angular_directional_error_rad")
    )
    doc.paragraph(
        f"{facts[0]}; {facts[1]}. In both runs the flange keeps its direction (directional "
        f"errors at most {number(worst)} rad, against b * twist, "
        "`srsik.motion.metrics.directional_errors`) and its curve "
        "(`twist_path_deviation`): the policy acts through the self-motion alone. "
        + (
            "The feasible set of the moving pose, sampled every "
            f"{m['figure_sample_every_steps']} steps on both runs, is the same to "
            f"{number(same)} rad: it depends on the pose and the branch, not on psi."
            if same is not None
            else "The feasible sets sampled on the two runs have different numbers of pieces."
        )
    )
    doc.image(Path(m["figure"]), m["caption"])


def _interval_list(intervals: list[list[float]]) -> str:
    return ", ".join(f"[{low:+.4f}, {high:+.4f}]" for low, high in intervals) or "empty"


def _round_trips(doc: Document, trips: dict[str, dict[str, Any]]) -> None:
    first = next(iter(trips.values()))
    free = [name for name, m in trips.items() if not m["has_limits"]]
    unlimited = f"; {', '.join(free)} without limits: [-pi, pi]" if free else ""
    closest = min(m["smallest_distance_between_solutions_rad"] for m in trips.values())
    flip = (
        " The closest two solutions of a pose differ by exactly pi: a shoulder (wrist) flip "
        "turns model joints 1 and 3 (5 and 7) by pi and joint 2 (6) to its negative."
        if abs(closest - math.pi) < 1e-9
        else ""
    )
    doc.paragraph(
        f"**Round trips.** On {first['configurations']} random configurations of every preset "
        f"(uniform inside its limits{unlimited}): q against ik(fk(q), arm_angle(q), "
        "branch(q)) modulo 2 pi, the FK residual (largest entry of fk(answer) - fk(q)), and "
        "ik_all at the same arm angle (two solutions counted distinct when they differ by "
        f"more than {DISTINCT:g} rad, max over joints modulo 2 pi).{flip}"
    )
    rows = [
        [
            name,
            number(m["max_joint_error_mod_2pi_rad"]),
            number(m["max_fk_residual"]),
            f"{m['poses_with_8_distinct']} / {m['configurations']}",
            f"{m['poses_where_ik_all_contains_q']} / {m['configurations']}",
            number(m["ik_all_max_fk_residual"]),
            number(m["smallest_distance_between_solutions_rad"]),
        ]
        for name, m in trips.items()
    ]
    doc.table(
        [
            "arm",
            "max |ik - q| mod 2 pi (rad)",
            "max FK residual",
            "ik_all: 8 distinct",
            "ik_all contains q",
            "ik_all max FK residual",
            "closest two solutions (rad)",
        ],
        rows,
    )


def _intervals(doc: Document, m: dict[str, Any], narrow: dict[str, Any]) -> None:
    scans = m["scans"]
    rows = [
        [
            f"{n}-sample scan",
            number(2 * math.pi / (int(n) - 1)),
            f"{s['poses_none_found']} / {m['poses']} "
            f"({100 * s['fraction_poses_none_found']:.1f} %)",
            f"{s['missed_pieces']} / {m['pieces']}",
            f"{number(s['missed_measure_rad'])} of {number(m['total_measure_rad'])} "
            f"({100 * s['missed_measure_fraction']:.2f} %)",
            str(narrow["scan_hits"][n]),
        ]
        for n, s in scans.items()
    ]
    doc.paragraph(
        f"**Exact intervals against sampling.** {m['poses']} random iiwa 14 poses, each the FK "
        "of a random configuration q inside the arm's limits, with a random joint box around q "
        "(each side a random fraction of a half-width drawn from "
        + ", ".join(f"{w:g}" for w in m["box_half_widths_rad"])
        + " rad), on q's branch: the exact set is non-empty on "
        f"{m['poses_with_nonempty_set']} poses and contains q's arm angle on "
        f"{m['poses_set_contains_own_arm_angle']}; {m['pieces']} pieces on the circle, "
        f"{number(m['total_measure_rad'])} rad in all, the narrowest "
        f"{number(m['narrowest_piece_rad'])} rad. A scan samples psi evenly on [-pi, pi] "
        "(both ends), runs `srsik.ik` at each (one `ik_batch` call, which is ik row by row; "
        f"backend {BATCH_BACKEND!r}) "
        "and keeps the samples with every joint inside the limits. The narrow box: limits "
        f"q +- {narrow['half_width_rad']:g} rad around one iiwa 14 configuration."
    )
    doc.table(
        [
            "scan",
            "spacing (rad)",
            "poses where it finds no feasible psi (the set is not empty)",
            "pieces it misses",
            "measure it misses (rad)",
            "narrow box: samples inside",
        ],
        rows,
    )
    contains = "contains" if narrow["contains_arm_angle"] else "does not contain"
    hits = ", ".join(
        f"the {n}-sample scan {'hits it' if h else 'misses it'}" + (f" ({h} samples)" if h else "")
        for n, h in narrow["scan_hits"].items()
    )
    agree = (
        m["sampled_feasible_outside_intervals"] == 0
        and m["sampled_infeasible_inside_intervals"] == 0
    )
    doc.bullets(
        [
            "**Narrow box.** `feasible_arm_angles` returns "
            f"{_interval_list(narrow['intervals_rad'])} rad, width "
            f"{number(narrow['width_rad'])} rad, which {contains} q's arm angle "
            f"{narrow['arm_angle_rad']:+.6f} rad; {hits}.",
            "**Consistency.** Over all scans, "
            f"{m['sampled_feasible_outside_intervals']} feasible samples lie outside the "
            f"intervals and {m['sampled_infeasible_inside_intervals']} infeasible ones inside, "
            f"beyond a margin of {m['margin_rad']:g} rad around the ends"
            + (": the scans and the exact set agree." if agree else "."),
        ]
    )


def _passage(doc: Document, m: dict[str, Any]) -> None:
    changes = m["s4_sign_changes"]
    fk, geometric = m["ik_path"]["fk_of_run"], m["ik_path"]["path_poses"]
    where = (
        f"S4 changes sign between samples {changes[0] - 1} and {changes[0]} "
        f"({m['s4_before_after'][0]:+.3g} -> {m['s4_before_after'][1]:+.3g}), the branch goes "
        f"{tuple(m['branch_before'])} -> {tuple(m['branch_after'])} and srsik's arm angle steps "
        f"by {m['arm_angle_step_at_change_rad']:+.5f} rad there (at most "
        f"{number(m['max_other_arm_angle_step_rad'])} rad per step elsewhere)"
        if len(changes) == 1
        else f"S4 changes sign at samples {changes}"
    )

    def feed(name: str, f: dict[str, Any]) -> str:
        same = f["elbow_changes"] == changes
        at = ", ".join(map(str, f["elbow_changes"])) or "none"
        return (
            f"{name}: ik_path changes the elbow branch at sample {at}"
            + (" (the same sample)" if same else " (not the run's)")
            + f", max |ik_path q - run q| = {number(f['max_joint_difference_rad'])} rad"
            + ("" if f["branches_equal_run"] else ", branches differ from the run's")
        )

    doc.paragraph(
        "**Through the elbow boundary.** `srsik.PathFollower` (paper arm, RK4 at dt = "
        f"{m['dt']:g} s, {m['speed']:g} m/s) on the flange arc whose wrist circle (radius "
        f"{m['radius']:g} m, plane tilted {m['tilt']:g} rad) touches the outer boundary "
        f"(`srsik.reproduce.cases.tangent_circle`, {m['angle']:g} rad either side), "
        f"{m['samples']} samples: {where}. The run's poses fed to `srsik.ik_path` with the "
        'run\'s arm angles (`convention="srsik"`) from its first configuration: '
        + feed("the FK of the run's joints", fk)
        + "; "
        + feed("the path's own poses at the run's s", geometric)
        + f" (the follower is within {number(m['follower_max_position_error_m'])} m of the "
        "path; near S4 = 0 the elbow triangle amplifies a pose error by about 1/|S4|, "
        f"|S4| >= {number(m['min_abs_s4'])} here)."
    )


__all__ = [
    "AT_LIMIT",
    "CAPTION",
    "MARGIN",
    "POLICY",
    "POLICY_RUNS",
    "PRESETS",
    "SCANS",
    "depth_in_set",
    "policy_runs",
    "run_ik",
    "scan",
    "section",
]
