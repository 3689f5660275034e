"""Follow a straight flange line whose wrist line touches the inner workspace boundary.

The wrist centre of the paper's arm reaches the shell |d3 - d5| <= r_s <= d3 + d5 around the
shoulder (0.05 to 0.95 m). Along a straight line the squared distance from the shoulder is a
convex quadratic in the path parameter, r_s(s)^2 = r_0^2 + (s - s_0)^2: it has one minimum (the
foot of the perpendicular) and no maximum inside the line. So a straight wrist line cannot touch
the *outer* sphere from inside: where it meets that sphere at its closest point it lies outside
on both sides, and anywhere else it crosses it (a transversal contact, see
``examples/follow_exit_policies.py``). It can touch the *inner* sphere: with its closest point
at r_s = |d3 - d5| it runs outside the inner sphere, i.e. inside the workspace, on both sides.
There the arm is folded (q4 = pi, S4 = 0), a tangent contact the follower passes with the path's
own factor at full speed (scale b = 1) while S4 changes sign.

Near the inner sphere the direction from the shoulder to the wrist swings at v / r_s (4 rad/s
for 0.2 m/s at 0.05 m), so the shoulder joints turn fast there: the default speed is 0.1 m/s,
half that of the other examples. Prints the contact, the scale range, S4 at the start and end,
the largest pose error and the largest joint rate.

Run:  python examples/follow_inner_tangent_line.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import srsik

#: Robot joints 5-7 at the start (rad): away from the wrist singularity S6 = 0.
WRIST_JOINTS = (math.radians(40.0), math.radians(50.0), math.radians(10.0))


def unit(vector) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def held_pose(start: np.ndarray, wrist_start: np.ndarray, wrist_point: np.ndarray) -> np.ndarray:
    """The flange pose (4, 4) with the start orientation whose wrist centre is ``wrist_point``:
    with the orientation held, the flange path is the wrist path moved by the tool offset."""
    pose = start.copy()
    pose[:3, 3] = wrist_point + (start[:3, 3] - wrist_start)
    return pose


def inner_tangent_line(
    arm: srsik.SRSArm,
    direction,
    tangent,
    *,
    before: float = 0.25,
    after: float = 0.25,
    elbow_sign: int = 1,
) -> tuple[srsik.StraightPath, np.ndarray]:
    """A straight flange line (orientation held) whose wrist line touches the inner boundary
    r_s = |d3 - d5| at p_S + |d3 - d5| ``direction`` along ``tangent``, ``before`` m up to the
    contact and ``after`` m beyond. Returns (path, q0): q0 (7,) rad at the path's start."""
    u = unit(direction)
    tangent = np.asarray(tangent, dtype=float)
    t = unit(tangent - (tangent @ u) * u)
    contact = arm.shoulder + arm.inner_reach * u
    wrist_start = contact - before * t
    q0 = np.concatenate([arm.wrist_position_ik(wrist_start, elbow_sign), WRIST_JOINTS])
    start = arm.fk(q0)
    end = held_pose(start, wrist_start, contact + after * t)
    return srsik.StraightPath(start, end), q0


def save_figure(
    runs: dict[str, srsik.FollowRun], arm: srsik.SRSArm, path: str | Path, title: str
) -> Path:
    """The runs' s, b, S4, pose errors, joint rates and shoulder-wrist distance over time."""
    from srsik.viewer import following_figure

    following_figure(runs, arm, title=title).savefig(path, dpi=110)
    return Path(path)


def main(speed: float = 0.1, dt: float = 2e-3, figure: str | Path | None = None) -> srsik.FollowRun:
    arm = srsik.SRSArm.paper()
    # The wrist line touches the inner sphere at p_S + |d3 - d5| u along the given tangent,
    # 0.25 m before the contact and 0.25 m beyond; the flange orientation is held.
    path, q0 = inner_tangent_line(
        arm, direction=[0.8, -0.5, 0.1], tangent=[0.4, 0.7, -0.3], before=0.25, after=0.25
    )
    follower = srsik.PathFollower(srsik.SingularityConsistentSolver(arm), path, speed)
    run = follower.run(q0, path.s_end / speed + 0.25, dt)

    print(
        f"straight line of {path.s_end:.3f} m; inner boundary r_s = {arm.inner_reach:.3f} m, "
        f"outer {arm.outer_reach:.3f} m"
    )
    for contact in follower.contacts:
        print(f"contact: {contact.kind} ({contact.boundary} boundary) at s = {contact.s:.4f} m")
    distance = np.linalg.norm(arm.wrist_center_batch(run.q) - arm.shoulder, axis=1)
    print(f"closest wrist-shoulder distance at the samples: {distance.min():.6f} m")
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
        title = "Straight wrist line tangent to the inner boundary (folded arm)"
        print(f"figure written to {save_figure({f'{speed} m/s': run}, arm, figure, title)}")
    return run


if __name__ == "__main__":
    main(figure="follow_inner_tangent_line.png")
