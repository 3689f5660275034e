"""Follow three flange arcs whose wrist circles touch the outer workspace boundary.

Each wrist circle (radius 0.15, 0.3 and 0.45 m, its plane tilted 0, 34 and -52 deg about the
tangent away from the radial plane, as in the report of ``srsik reproduce``) touches the sphere
r_s = d3 + d5 of the paper's arm from inside: a *tangent* contact, where the arm is stretched
(S4 = 0) and the wrist's radial speed vanishes with S4. The flange keeps its orientation along
the arc, so the flange arc is the wrist circle moved by the tool offset (:class:`srsik.ArcPath`).
:class:`srsik.PathFollower` finds the contact on the wrist path and, in a window of s around it,
follows with the path's own factor (the radial speed over S4 stays finite), so the arm passes
the singular configuration at full speed (scale b = 1) onto the other elbow branch: S4 changes
sign. Elsewhere the singularity-consistent solver runs, with a feedback of the pose error that
keeps the flange on the path. Prints per circle the contact, the scale range, S4 at the start
and end, the largest pose error and the largest joint rate.

Run:  python examples/follow_tangent_circles.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import srsik
from srsik.model.rotations import exp_so3

#: (wrist-circle radius in m, plane tilt in rad): the report's three circles.
CIRCLES = ((0.15, 0.0), (0.3, 0.6), (0.45, -0.9))
#: Robot joints 5-7 at the start (rad): away from the wrist singularity S6 = 0.
WRIST_JOINTS = (math.radians(40.0), math.radians(50.0), math.radians(10.0))


def unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def tangent_circle(
    arm: srsik.SRSArm,
    radius: float,
    direction,
    tangent,
    *,
    tilt: float = 0.0,
    angle_before: float = 0.8,
    angle_after: float = 0.8,
    elbow_sign: int = 1,
) -> tuple[srsik.ArcPath, np.ndarray]:
    """A flange arc whose wrist circle (``radius``, m) touches the outer boundary at
    p_S + (d3 + d5) ``direction`` with ``tangent`` there, its plane tilted by ``tilt`` rad about
    the tangent away from the radial plane; it runs ``angle_before`` rad up to the contact and
    ``angle_after`` beyond. Returns (path, q0): q0 (7,) rad on the ``elbow_sign`` branch."""
    u = unit(direction)
    t = unit(np.asarray(tangent, dtype=float) - (np.asarray(tangent, dtype=float) @ u) * u)
    inward = exp_so3(t * tilt) @ u  # the circle's centre lies along -inward from the contact
    contact = arm.shoulder + arm.outer_reach * u
    center = contact - radius * inward
    axis = unit(np.cross(inward, t))  # turning about it moves the contact along +t
    wrist_start = center + exp_so3(-axis * angle_before) @ (contact - center)
    q0 = np.concatenate([arm.wrist_position_ik(wrist_start, elbow_sign), WRIST_JOINTS])
    start = arm.fk(q0)
    offset = start[:3, 3] - wrist_start  # the tool offset, held along the arc
    return srsik.ArcPath(start, center + offset, axis, angle_before + angle_after), q0


def save_figure(runs: dict[str, srsik.FollowRun], arm: srsik.SRSArm, path: str | Path) -> Path:
    """The runs' s, b, S4, pose errors, joint rates and shoulder-wrist distance over time."""
    from srsik.viewer import following_figure

    following_figure(
        runs, arm, title="Wrist circles tangent to the outer boundary of the paper's arm"
    ).savefig(path, dpi=110)
    return Path(path)


def main(
    speed: float = 0.2, dt: float = 2e-3, figure: str | Path | None = None
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    runs = {}
    for radius, tilt in CIRCLES:
        # The contact is at p_S + (d3 + d5) u for the direction u; the wrist runs 1.4 rad of
        # its circle up to the contact and 1.4 rad beyond.
        path, q0 = tangent_circle(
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
        print(f"figure written to {save_figure(runs, arm, figure)}")
    return runs


if __name__ == "__main__":
    main(figure="follow_tangent_circles.png")
