"""A straight flange line whose wrist line leaves the workspace, under each policy (issue 6).

The wrist line (:func:`srsik.reproduce.cases.exit_line`) starts 0.2 m inside the outer
boundary r_s = d3 + d5 of the paper's arm and runs radially out to 0.2 m beyond it: a
*transversal* contact at s = 0.2 m, where the arm is stretched (S4 = 0) and the rest of the path
is out of reach. The singularity-consistent scale b falls to 0 there and
:class:`srsik.PathFollower`'s ``at_boundary`` decides:

* ``"reflect"`` (the paper's behaviour): b turns negative and s runs back to the start of the
  line, the arm on the other elbow branch (S4 of the other sign);
* ``"hold"``: stop at the boundary with zero joint rates, and report when (``held_at``);
* ``"pass"``: holds too. It crosses onto the other elbow branch only at a turning contact, where
  the path continues inside (``examples/follow_corner_policies.py``); beyond a transversal one
  no path continues inside the workspace.

Prints per policy the events at the boundary (kind, time, s), the final s against the path's
end, held_at, S4 at the start and end, the largest pose error and the largest joint rate after
a hold.

Run:  python examples/follow_exit_policies.py
"""

from __future__ import annotations

from pathlib import Path

import srsik
from srsik.reproduce import cases as following_cases

POLICIES = ("reflect", "hold", "pass")


def main(
    speed: float = 0.2,
    dt: float = 2e-3,
    duration: float = 3.0,
    figure: str | Path | None = None,
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    path, q0 = following_cases.exit_line(arm, direction=[0.5, -0.6, 0.6], depth=0.2, beyond=0.2)
    print(f"exit line: {path.s_end:.4f} m, radially out of the workspace")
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

        title = "Line leaving the workspace (transversal contact): reflect, hold, pass"
        drawing = plots.following_figure(runs, arm, contacts, title=title)
        print(f"figure written to {plots.save_figure(drawing, figure)}")
    return runs


if __name__ == "__main__":
    main()
