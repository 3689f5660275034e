"""A flange path whose wrist path reaches the outer boundary at a corner, under each policy.

Two straight flange segments (orientation held) take the wrist centre of the paper's arm out to
the sphere r_s = d3 + d5 and back inside (:func:`srsik.reproduce.cases.corner_path`): at the
corner the wrist arrives with a radial speed and leaves inward, a *turning* contact. It is
degenerate like a path leaving the workspace, since the stretched arm (S4 = 0) cannot move the
wrist radially, so the singularity-consistent scale b falls to 0 there, and
:class:`srsik.PathFollower`'s ``at_boundary`` decides:

* ``"reflect"`` (the paper's behaviour): b turns negative and s runs back to the start of the
  path, the arm on the other elbow branch (S4 of the other sign);
* ``"hold"``: stop at the corner, stretched (S4 = 0), with zero joint rates, and report when
  (``held_at``);
* ``"pass"``: cross onto the other elbow branch and continue forward along the second segment
  to the end of the path.

Prints per policy the events at the boundary (kind, time, s), the final s against the path's
end, held_at, S4 at the start and end, the largest pose error and the largest joint rate after
a hold.

Run:  python examples/follow_corner_policies.py
"""

from __future__ import annotations

from pathlib import Path

import srsik
from srsik.reproduce import cases as following_cases

POLICIES = ("reflect", "hold", "pass")


def main(
    speed: float = 0.2,
    dt: float = 2e-3,
    duration: float = 4.0,
    figure: str | Path | None = None,
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    # The corner is at p_S + (d3 + d5) u; the wrist starts 0.25 m in and 0.1 m to one side
    # (along +z) and ends 0.25 m in and 0.15 m to the other.
    path, q0 = following_cases.corner_path(
        arm, direction=[0.6, 0.3, 0.74], side=[0.0, 0.0, 1.0], depth=0.25
    )
    print(f"corner path: two segments, {path.s_end:.4f} m, the corner at s = {path.corners[0]:.4f}")
    followers = {
        policy: srsik.PathFollower(
            srsik.SingularityConsistentSolver(arm), path, speed, at_boundary=policy
        )
        for policy in POLICIES
    }
    for contact in followers["reflect"].contacts:
        print(f"contact: {contact.kind} ({contact.boundary} boundary) at s = {contact.s:.4f} m")
    runs, contacts = {}, {}
    for policy, follower in followers.items():
        run = follower.run(q0, duration, dt)
        runs[policy], contacts[policy] = run, follower.contacts

        print(f"at_boundary={policy!r}: (path end {path.s_end:.4f} m)")
        print(run.summary(indent="  "))
    if figure is not None:
        from srsik.reproduce import plots

        title = "Corner on the outer boundary (turning contact): reflect, hold, pass"
        drawing = plots.following_figure(runs, arm, contacts, title=title)
        print(f"figure written to {plots.save_figure(drawing, figure)}")
    return runs


if __name__ == "__main__":
    main()
