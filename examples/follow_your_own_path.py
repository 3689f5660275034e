"""Follow your own flange path: a straight segment, then an arc, on a KUKA iiwa 14.

Build the path from poses (4, 4) in the base frame: :class:`srsik.StraightPath` from a start
pose to an end pose (the tool turning at a constant rate between them), then
:class:`srsik.ArcPath` from where that ends, about an axis through a centre, and chain them
with :class:`srsik.CompositePath` (each segment must start where the previous one ends). Here
the tool turns with the arc at the rate it turned along the line, so the tangent (velocity and
angular rate per metre) is continuous where they meet. :class:`srsik.PathFollower` reads the
wrist-centre path, looks for contacts with the elbow boundary (none for this short motion well
inside the workspace) and follows at the nominal speed with the singularity-consistent solver
and a pose-error feedback. Prints the contacts, the pose errors, the scale range and the
largest joint rate against the iiwa's velocity limits.

Run:  python examples/follow_your_own_path.py
"""

from __future__ import annotations

import numpy as np

import srsik
from srsik.model.rotations import exp_so3


def main(speed: float = 0.2, dt: float = 2e-3) -> srsik.FollowRun:
    arm = srsik.SRSArm.kuka_iiwa14()
    q0 = np.radians([10.0, 40.0, 0.0, -70.0, 20.0, 50.0, 0.0])  # a regular configuration
    start = arm.fk(q0)

    # 0.1 m along base +y while the tool turns 0.5 rad about base x ...
    radius = 0.2
    middle = start.copy()
    middle[:3, 3] += [0.0, 0.1, 0.0]
    middle[:3, :3] = exp_so3([0.1 / radius, 0.0, 0.0]) @ start[:3, :3]
    line = srsik.StraightPath(start, middle)
    # ... then 0.6 rad of a circle of radius 0.2 m about base x, curving upwards, the tool
    # turning with it: the same direction and angular rate per metre as the line where they meet.
    center = middle[:3, 3] + [0.0, 0.0, radius]
    arc = srsik.ArcPath(middle, center, [1.0, 0.0, 0.0], 0.6, rotate=True)
    path = srsik.CompositePath([line, arc])

    follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, speed)
    run = follower.run(q0, path.s_end / speed + 0.1, dt)

    moved = np.linalg.norm(arm.fk(run.q[-1])[:3, 3] - start[:3, 3])
    print(f"path: {path.s_end:.4f} m in two segments; the flange ends {moved:.4f} m from its start")
    kinds = ", ".join(f"{c.kind} at s = {c.s:.4f} m" for c in follower.contacts)
    print(f"boundary contacts: {kinds or 'none'}")
    print(
        f"s from {run.s[0]:.4f} to {run.s[-1]:.4f} m; "
        f"S4 from {run.elbow_index[0]:+.4f} to {run.elbow_index[-1]:+.4f}"
    )
    print(f"scale b between {run.scale.min():.6f} and {run.scale.max():.6f}")
    print(
        f"largest pose error: {run.position_error.max():.1e} m, "
        f"{run.orientation_error.max():.1e} rad"
    )
    ratio = (np.abs(run.qdot) / arm.velocity_limits).max()
    print(
        f"largest joint rate: {np.abs(run.qdot).max():.3f} rad/s; "
        f"at most {ratio:.0%} of a joint's velocity limit"
    )
    return run


if __name__ == "__main__":
    main()
