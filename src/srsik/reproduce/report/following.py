"""The report's section "Path following beyond the paper".

Each group of :data:`srsik.reproduce.cases.REPORT_GROUPS` is one worker task
(:func:`run_group`): it builds the cases, runs :class:`srsik.PathFollower` on each, measures
every number from the runs (the path error is the arm's forward kinematics against the path's
pose at the follower's s) and draws the group's figure. :func:`section` writes the text from
those numbers.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from srsik.motion.following import FollowRun, PathFollower
from srsik.reproduce import plots
from srsik.reproduce.cases import REPORT_GROUPS, FollowingCase, report_cases
from srsik.reproduce.report.document import Document
from srsik.reproduce.report.narrative import number

#: Integration step of the report's following runs, s.
FOLLOW_DT = 4e-3

CAPTIONS = {
    "tangent_circles": "Three flange arcs whose wrist circles touch the outer boundary (radii "
    "0.15, 0.3, 0.45 m, planes tilted differently): path parameter, applied scale b (shaded "
    "where the path's own factor acts), S4, path errors, joint rates, shoulder-wrist "
    "distance.",
    "inner_tangent_line": "A straight flange line whose wrist line touches the inner boundary "
    "(arm folded, q4 = pi); same panels.",
    "tangent_spline": "A spline through four waypoints, the tool turning, whose wrist path "
    "touches the outer boundary; same panels.",
    "corner": "A path with a corner on the outer boundary (turning contact) under the three "
    "policies reflect, hold and pass; same panels.",
    "exit": "A line leaving the workspace (transversal contact) under the three policies; "
    "same panels.",
}


def case_metrics(
    case: FollowingCase, follower: PathFollower, run: FollowRun, wall_time: float
) -> dict[str, Any]:
    """Every number the report states about one case (SI units)."""
    return {
        "title": case.title,
        "at_boundary": case.at_boundary,
        "path_factor": case.path_factor,
        "speed_m_s": case.speed,
        "duration_s": case.duration,
        "dt_s": case.dt,
        "path_length_m": case.path.s_end - case.path.s_start,
        "contacts": [
            {"s_m": float(c.s), "kind": c.kind, "boundary": c.boundary} for c in follower.contacts
        ],
        "events": [
            {"time_s": e.time, "s_m": float(e.s), "kind": e.kind, "branch": e.branch}
            for e in run.events
        ],
        "scale_min": float(run.scale.min()),
        "scale_max": float(run.scale.max()),
        "full_speed": bool(np.all(run.scale == 1.0)),
        "path_factor_share": float(np.mean(run.path_factor)),
        "s4_start": float(run.elbow_index[0]),
        "s4_end": float(run.elbow_index[-1]),
        "s4_min_abs": float(np.abs(run.elbow_index).min()),
        "final_s_m": float(run.s[-1]),
        "held_at_s": run.held_at,
        "max_position_error_m": float(run.position_error.max()),
        "max_orientation_error_rad": float(run.orientation_error.max()),
        "final_position_error_m": float(run.position_error[-1]),
        "max_joint_rate_rad_s": float(np.abs(run.qdot).max()),
        "wall_time_s": wall_time,
    }


def run_group(group: str, folder: Path, dt: float = FOLLOW_DT) -> dict[str, Any]:
    """Run one group of cases, write its figure into ``folder``; its metrics (per case) and
    the figure's path and caption."""
    cases = report_cases(group)
    runs: dict[str, FollowRun] = {}
    entries: dict[str, Any] = {}
    contacts = {}
    for case in cases:
        started = time.perf_counter()
        follower = case.follower()
        run = follower.run(case.q0, case.duration, dt, progress=False)  # one bar: the report's
        runs[case.key] = run
        entries[case.key] = case_metrics(
            replace(case, dt=dt),
            follower,
            run,
            time.perf_counter() - started,
        )
        contacts[case.key.replace("_", " ")] = follower.contacts
    figure = plots.report_following_figure(
        {key.replace("_", " "): run for key, run in runs.items()},
        cases[0].arm,
        contacts,
        title=f"Path following: {group.replace('_', ' ')}",
    )
    path = plots.save_figure(figure, Path(folder) / f"following_{group}.png")
    return {"cases": entries, "figure": str(path), "caption": CAPTIONS[group]}


def _events(entry: dict[str, Any]) -> str:
    shown = [e for e in entry["events"] if e["kind"] != "tangent_done"]
    return ", ".join(f"{e['kind']} at {e['time_s']:.2f} s" for e in shown) or "none"


def _policy_sentence(key: str, m: dict[str, Any]) -> str:
    """What one degenerate case did, from its numbers."""
    name = key.replace("_", " ")
    at = ", ".join(f"{e['kind']} at t = {e['time_s']:.3f} s" for e in m["events"]) or "no event"
    if m["held_at_s"] is not None:
        what = (
            f"held from t = {m['held_at_s']:.3f} s at s = {m['final_s_m']:.4f} m with S4 = "
            f"{number(m['s4_end'])}"
        )
    elif m["final_s_m"] <= 0.0:
        what = f"back at s = 0 on the other branch (S4 = {m['s4_end']:+.3f})"
    else:
        what = f"at s = {m['final_s_m']:.4f} of {m['path_length_m']:.4f} m, S4 = {m['s4_end']:+.3f}"
    return f"{name}: {at}, {what}, path error <= {number(m['max_position_error_m'])} m."


#: The group whose figure the report shows (the others are on the details page).
MAIN_GROUP = "tangent_circles"


def section(doc: Document, details: Document, groups: dict[str, dict[str, Any]]) -> None:
    """The path-following section from :func:`run_group`'s results, in group order: the text
    and one figure into ``doc``, the table, the measured policies and the other figures into
    ``details``."""
    doc.heading(3, "Path following through the elbow boundary")
    first = next(iter(next(iter(groups.values()))["cases"].values()))
    _introduction(doc, first["dt_s"])
    cases = {key: m for g in groups.values() for key, m in g["cases"].items()}
    details.heading(2, "Path following: every case")
    _table(details, cases)
    _tangent_contacts(doc, cases)
    _degenerate_contacts(doc, details, cases)
    for group, result in groups.items():
        (doc if group == MAIN_GROUP else details).image(Path(result["figure"]), result["caption"])


def _introduction(doc: Document, dt: float) -> None:
    doc.paragraph(
        "`srsik.PathFollower` follows a geometric flange path (straight segments, arcs, "
        "splines through waypoints, user callables) with a nominal speed, advancing the path "
        "parameter s by the scale b the solver applies (twist = v T(s) + K sign(b) e, s-dot = "
        "b v: the SC slow-down and reflection act on s, never on the direction) and closing "
        "the loop on the pose error e (K = 10 /s). It reads the path's wrist-centre path once "
        "and classifies each contact with the elbow boundary from the geometry alone: "
        "*tangent* (nondegenerate: the path's own singular factor, the generalisation of eqs. "
        "24-25, replaces the SC scale around the contact, so b = 1), *transversal* (the path "
        "leaves the workspace) or *turning* (it reaches the boundary at a corner and turns "
        "back inside); at the last two `at_boundary` chooses reflect, hold or pass. Paper "
        f"arm, RK4 at dt = {dt:g} s; the path error is the forward kinematics of "
        "the integrated joints against the path's pose at s (docs/derivation.md sections "
        "17-19)."
    )


def _table(doc: Document, cases: dict[str, dict[str, Any]]) -> None:
    """One row per case: contacts, policy, scale range, events, s, S4, errors, joint rate."""
    rows = []
    for key, m in cases.items():
        kinds = ", ".join(f"{c['kind']} ({c['boundary']})" for c in m["contacts"]) or "none"
        rows.append(
            [
                key.replace("_", " "),
                kinds,
                m["at_boundary"] if any(c["kind"] != "tangent" for c in m["contacts"]) else "-",
                f"{number(m['scale_min'])} .. {number(m['scale_max'])}",
                _events(m),
                f"{number(m['final_s_m'])} / {number(m['path_length_m'])}",
                f"{m['s4_start']:+.2f} -> {m['s4_end']:+.2f}",
                number(m["max_position_error_m"]),
                number(m["max_orientation_error_rad"]),
                number(m["max_joint_rate_rad_s"]),
            ]
        )
    doc.table(
        [
            "case",
            "contacts",
            "policy",
            "b",
            "events",
            "s end / path length (m)",
            "S4 start -> end",
            "max path error (m)",
            "(rad)",
            "max joint rate (rad/s)",
        ],
        rows,
    )


def _tangent_contacts(doc: Document, cases: dict[str, dict[str, Any]]) -> None:
    """The tangent paths passed at full speed, and the stall of the SC scale alone."""
    touching = {
        key: m for key, m in cases.items() if any(c["kind"] == "tangent" for c in m["contacts"])
    }
    tangent = [m for m in touching.values() if m["path_factor"]]
    alone = [(key, m) for key, m in touching.items() if not m["path_factor"]]
    if not tangent:
        return
    passed = [m for m in tangent if m["full_speed"] and m["s4_start"] * m["s4_end"] < 0.0]
    worst = max(m["max_position_error_m"] for m in tangent)
    doc.paragraph(
        f"**Tangent contacts.** {len(passed)} of {len(tangent)} tangent paths are passed "
        "with b = 1 at every sample while S4 changes sign, within "
        f"{number(worst)} m of the path at every sample."
        + "".join(
            f" With the SC scale alone ({key.replace('_', ' ')}), b falls to "
            f"{number(m['scale_min'])}: s reaches {m['final_s_m']:.5f} of the contact's "
            f"{m['contacts'][0]['s_m']:.5f} m in {m['duration_s']:.2f} s: b ~ S4 ~ the "
            "distance to the contact, so s approaches it exponentially and never passes "
            f"(S4 = {number(m['s4_end'])} at the end), the stall the path factor removes."
            for key, m in alone
        )
    )


def _degenerate_contacts(
    doc: Document, details: Document, cases: dict[str, dict[str, Any]]
) -> None:
    """What each policy did at a transversal or turning contact."""
    degenerate = {
        key: m for key, m in cases.items() if any(c["kind"] != "tangent" for c in m["contacts"])
    }
    doc.paragraph(
        "**Degenerate contacts.** Where the wrist path meets the boundary with a radial speed "
        "the elbow must straighten (S4 = 0) first, and the SC scale b goes to 0 there; the "
        "integration step in which S4 changes sign is split at the crossing, and the policy "
        "acts there. `reflect` lets b change sign: s runs back along the path on the other "
        "elbow branch (the paper's behaviour). `hold` stops there with zero joint rates. "
        "`pass` exists where the path continues inside the workspace (a turning contact): the "
        "follower flips the branch it runs forward on and continues along the path's next "
        "part; at a transversal contact it holds. At a corner s waits until the elbow is "
        "straight, so that whether the arm reaches S4 = 0 there, and which branch it leaves "
        "on, does not depend on round-off in the order the two arrive. What each case did is "
        "on the details page."
    )
    details.bullets([_policy_sentence(key, m) for key, m in degenerate.items()])


__all__ = [
    "CAPTIONS",
    "FOLLOW_DT",
    "MAIN_GROUP",
    "REPORT_GROUPS",
    "case_metrics",
    "run_group",
    "section",
]
