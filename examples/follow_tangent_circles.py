"""Follow three flange arcs whose wrist circles touch the outer workspace boundary (issue 6).

Each wrist circle (radius 0.15, 0.3 and 0.45 m, its plane tilted 0, 34 and -52 deg about the
tangent away from the radial plane, as in the report of ``srsik reproduce``) touches the sphere
r_s = d3 + d5 of the paper's arm from inside: a *tangent* contact, where the arm is stretched
(S4 = 0) and the wrist's radial speed vanishes with S4. The flange keeps its orientation along
the arc. :class:`srsik.PathFollower` finds the contact on the wrist path and, in a window of s
around it, follows with the path's own factor (the radial speed over S4 stays finite), so the
arm passes the singular configuration at full speed (scale b = 1) onto the other elbow branch:
S4 changes sign. Elsewhere the singularity-consistent solver runs, with a feedback of the pose
error that keeps the flange on the path. Prints per circle the contact, the scale range, S4 at
the start and end, the largest pose error and the largest joint rate.

Run:  python examples/follow_tangent_circles.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import srsik
from srsik.reproduce import cases as following_cases

#: (wrist-circle radius in m, plane tilt in rad): the report's three circles.
CIRCLES = ((0.15, 0.0), (0.3, 0.6), (0.45, -0.9))


def main(
    speed: float = 0.2, dt: float = 2e-3, figure: str | Path | None = None
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    runs, contacts = {}, {}
    for radius, tilt in CIRCLES:
        # The contact is at p_S + (d3 + d5) u for the direction u; the wrist runs 1.4 rad of
        # its circle up to the contact and 1.4 rad beyond.
        path, q0 = following_cases.tangent_circle(
            arm,
            radius,
            direction=[0.6, 0.3, 0.74],
            tangent=[0.3, -1.0, 0.2],
            tilt=tilt,
            angle_before=1.4,
            angle_after=1.4,
        )
        follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, speed)
        run = follower.run(q0, path.s_end / speed + 0.25, dt)
        name = f"r = {radius} m, tilt {np.degrees(tilt):.0f} deg"
        runs[name] = run
        contacts[name] = follower.contacts

        print(f"circle {name}: path length {path.s_end:.3f} m")
        for contact in follower.contacts:
            print(
                f"  contact: {contact.kind} ({contact.boundary} boundary) at s = {contact.s:.4f} m"
            )
        print(f"  scale b between {run.scale.min():.6f} and {run.scale.max():.6f}")
        print(
            f"  S4 from {run.elbow_index[0]:+.4f} to {run.elbow_index[-1]:+.4f}; "
            f"s from {run.s[0]:.3f} to {run.s[-1]:.3f} m"
        )
        print(
            f"  largest pose error: {run.position_error.max():.1e} m, "
            f"{run.orientation_error.max():.1e} rad"
        )
        print(f"  largest joint rate: {np.abs(run.qdot).max():.3f} rad/s")
    if figure is not None:
        from srsik.reproduce import plots

        title = "Wrist circles tangent to the outer boundary of the paper's arm"
        path = plots.save_figure(plots.following_figure(runs, arm, contacts, title=title), figure)
        print(f"figure written to {path}")
    return runs


if __name__ == "__main__":
    main()
