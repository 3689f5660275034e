"""Follow a spline through waypoints, the tool turning, tangent to the outer boundary (issue 6).

A :class:`srsik.SplinePath` is a C2 flange path through waypoint positions (N, 3) with either
one orientation held along it or one per waypoint (N, 3, 3); s is the chord length (m)::

    from srsik.model.rotations import exp_so3

    positions = [[0.5, -0.4, 0.6], [0.6, -0.1, 0.8], [0.55, 0.2, 0.85]]  # m, base frame
    turns = [[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.3, -0.1, 0.2]]  # rad, from the start
    start_rotation = arm.fk(q0)[:3, :3]
    orientations = [exp_so3(turn) @ start_rotation for turn in turns]  # (3, 3) each
    path = srsik.SplinePath(positions, orientations)  # or one (3, 3) held along the path

Here :func:`srsik.reproduce.cases.tangent_spline` builds one through four wrist-centre
waypoints: the flange waypoints are the wrist points plus the tool offset at each waypoint's
orientation, and the whole spline is shifted radially until the wrist path's farthest point
from the shoulder lies on the outer boundary r_s = d3 + d5 of the paper's arm: a tangent
contact. The script rebuilds the same SplinePath from the waypoint poses the way a user would,
and follows it: the path factor passes the stretched configuration at full speed (scale b = 1),
S4 changes sign, and the pose error stays at round-off while the tool turns. Prints the contact,
the scale range, S4 at the start and end, the largest pose error and the largest joint rate.

Run:  python examples/follow_tangent_spline.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import srsik
from srsik.paths.flange import pose_distance
from srsik.reproduce import cases as following_cases

#: Wrist-centre waypoints relative to the shoulder (m), before the shift onto the boundary.
WAYPOINTS = [[0.35, -0.45, 0.55], [0.5, -0.15, 0.8], [0.45, 0.2, 0.85], [0.25, 0.45, 0.6]]
#: Rotation vectors (rad) of the tool at the waypoints, from the start orientation.
TURNS = [[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.3, -0.1, 0.2], [0.1, -0.2, 0.4]]


def main(speed: float = 0.2, dt: float = 2e-3, figure: str | Path | None = None) -> srsik.FollowRun:
    arm = srsik.SRSArm.paper()
    built, q0 = following_cases.tangent_spline(arm, np.array(WAYPOINTS) + arm.shoulder, TURNS)

    # The same path as a user builds it: flange positions and orientations at the waypoints.
    waypoint_poses = [built.pose(s) for s in built.knots]
    path = srsik.SplinePath(
        [pose[:3, 3] for pose in waypoint_poses], [pose[:3, :3] for pose in waypoint_poses]
    )
    grid = np.linspace(path.s_start, path.s_end, 201)
    rebuilt = max(max(pose_distance(path.pose(s), built.pose(s))) for s in grid)
    turned = max(pose_distance(waypoint_poses[0], pose)[1] for pose in waypoint_poses)
    print(
        f"spline through {len(waypoint_poses)} waypoints, {path.s_end:.3f} m long, "
        f"the tool turning up to {np.degrees(turned):.1f} deg"
    )
    print(f"rebuilt from its waypoint poses: equal to {rebuilt:.1e} m, rad along it")

    follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, speed)
    run = follower.run(q0, path.s_end / speed + 0.25, dt)
    for contact in follower.contacts:
        print(f"contact: {contact.kind} ({contact.boundary} boundary) at s = {contact.s:.4f} m")
    distance = np.linalg.norm(arm.wrist_center_batch(run.q) - arm.shoulder, axis=1)
    print(
        f"farthest wrist-shoulder distance at the samples: {distance.max():.9f} m "
        f"(outer boundary {arm.outer_reach:.3f} m)"
    )
    print(f"scale b between {run.scale.min():.6f} and {run.scale.max():.6f}")
    print(
        f"S4 from {run.elbow_index[0]:+.4f} to {run.elbow_index[-1]:+.4f}; "
        f"s from {run.s[0]:.3f} to {run.s[-1]:.3f} m"
    )
    print(
        f"largest pose error: {run.position_error.max():.1e} m, "
        f"{run.orientation_error.max():.1e} rad"
    )
    print(f"largest joint rate: {np.abs(run.qdot).max():.3f} rad/s")
    if figure is not None:
        from srsik.reproduce import plots

        name = f"{speed} m/s"
        title = "Spline through four waypoints, the tool turning, tangent to the outer boundary"
        drawing = plots.following_figure({name: run}, arm, {name: follower.contacts}, title=title)
        print(f"figure written to {plots.save_figure(drawing, figure)}")
    return run


if __name__ == "__main__":
    main()
