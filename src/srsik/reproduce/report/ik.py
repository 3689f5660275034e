"""The report's section "Position-level IK": round trips, exact intervals against sampling, the
passage of the elbow boundary along a path, and the figure of the feasible arm angles.

Built on the public API only (:func:`srsik.arm_angle`, :func:`srsik.branch`, :func:`srsik.ik`,
:func:`srsik.ik_all`, :func:`srsik.feasible_arm_angles`, :func:`srsik.ik_batch`,
:func:`srsik.ik_path`, :class:`srsik.PathFollower`). :func:`run_ik` is one worker task: it
measures every number (seeded) and draws the figure; :func:`section` writes the text from
those numbers (``docs/position_ik.md`` explains the mathematics).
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
from srsik.reproduce import plots
from srsik.reproduce.cases import tangent_circle
from srsik.reproduce.report.document import Document
from srsik.reproduce.report.narrative import number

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
    run = follower.run(q0, duration=path.s_end / p["speed"], dt=p["dt"])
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


def run_ik(
    folder: Path,
    *,
    configurations: int = 300,
    poses: int = 300,
    seed: int = 20,
) -> dict[str, Any]:
    """Every number of the section and its figure (written into ``folder``): round trips on
    ``configurations`` random configurations of each preset, ``poses`` random iiwa 14 poses with
    random joint boxes, the narrow box, the passage and the figure; seeded by ``seed``."""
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
    }
    result["runtime_s"] = {**timing, "total": sum(timing.values())}
    return result


# ------------------------------------------------------------------------------------ text
def section(doc: Document, result: dict[str, Any]) -> None:
    """The position-level IK section from :func:`run_ik`'s result."""
    doc.heading(2, "Position-level IK: the arm angle, the eight branches, the feasible intervals")
    runtime = result["runtime_s"]
    doc.paragraph(
        "`srsik.ik(arm, pose, psi, branch)` is the closed form of an S-R-S arm at the arm angle "
        "psi (the elbow's angle about the shoulder-wrist line) on a branch (the signs of joints "
        "2, 4, 6); `srsik.feasible_arm_angles` gives the exact set of arm angles at which a "
        "branch keeps every joint inside its limits (docs/position_ik.md). Measured here through "
        f"the public API, seeded; this section took {runtime['total']:.1f} s ("
        + ", ".join(f"{k.replace('_', ' ')} {v:.2f} s" for k, v in runtime.items() if k != "total")
        + ")."
    )
    _round_trips(doc, result["round_trips"])
    _intervals(doc, result["intervals"], result["narrow_box"])
    _passage(doc, result["passage"])
    figure = result["figure"]
    doc.paragraph(
        f"**The figure.** One iiwa 14 configuration inside its limits, branch "
        f"{tuple(figure['branch'])}, arm angle {figure['arm_angle_rad']:.4f} rad: its feasible "
        f"set is {_interval_list(figure['intervals_rad'])} rad "
        f"({figure['measure_rad']:.4f} rad in all)."
    )
    doc.image(Path(figure["figure"]), figure["caption"])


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


__all__ = ["CAPTION", "MARGIN", "PRESETS", "SCANS", "run_ik", "scan", "section"]
