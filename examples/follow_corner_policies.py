"""A flange path whose wrist path reaches the outer boundary at a corner, under each policy.

Two straight flange segments (orientation held) take the wrist centre of the paper's arm out to
the sphere r_s = d3 + d5 and back inside (:func:`corner_path`, a :class:`srsik.CompositePath`
of two :class:`srsik.StraightPath`): at the corner the wrist arrives with a radial speed and
leaves inward, a *turning* contact. It is degenerate like a path leaving the workspace, since
the stretched arm (S4 = 0) cannot move the wrist radially, so the singularity-consistent scale
b falls to 0 there, and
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

import math
from pathlib import Path

import numpy as np

import srsik

POLICIES = ("reflect", "hold", "pass")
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


def corner_path(
    arm: srsik.SRSArm,
    direction,
    side,
    *,
    depth: float = 0.25,
    width_in: float = 0.1,
    width_out: float = 0.15,
    elbow_sign: int = 1,
) -> tuple[srsik.CompositePath, np.ndarray]:
    """Two straight flange segments whose wrist path runs out to the outer boundary at
    p_S + (d3 + d5) ``direction`` (a corner there, arriving with a radial speed: a turning
    contact) and back inside: from ``depth`` m in and ``width_in`` m along ``side`` to
    ``depth`` m in and ``width_out`` m the other way. Returns (path, q0): q0 (7,) rad."""
    u = unit(direction)
    side = np.asarray(side, dtype=float)
    t = unit(side - (side @ u) * u)
    corner = arm.shoulder + arm.outer_reach * u
    wrist_start = corner - depth * u + width_in * t
    wrist_end = corner - depth * u - width_out * t
    q0 = np.concatenate([arm.wrist_position_ik(wrist_start, elbow_sign), WRIST_JOINTS])
    start = arm.fk(q0)
    middle = held_pose(start, wrist_start, corner)
    end = held_pose(start, wrist_start, wrist_end)
    segments = [srsik.StraightPath(start, middle), srsik.StraightPath(middle, end)]
    return srsik.CompositePath(segments), q0


def save_figure(
    runs: dict[str, srsik.FollowRun], arm: srsik.SRSArm, path: str | Path, title: str
) -> Path:
    """The runs' s, b, S4, pose errors, joint rates and shoulder-wrist distance over time."""
    from srsik.viewer import following_figure

    following_figure(runs, arm, title=title).savefig(path, dpi=110)
    return Path(path)


def main(
    speed: float = 0.2,
    dt: float = 2e-3,
    duration: float = 4.0,
    figure: str | Path | None = None,
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    # The corner is at p_S + (d3 + d5) u; the wrist starts 0.25 m in and 0.1 m to one side
    # (along +z) and ends 0.25 m in and 0.15 m to the other.
    path, q0 = corner_path(arm, direction=[0.6, 0.3, 0.74], side=[0.0, 0.0, 1.0], depth=0.25)
    print(f"corner path: two segments, {path.s_end:.4f} m, the corner at s = {path.corners[0]:.4f}")
    followers = {
        policy: srsik.PathFollower(
            srsik.SingularityConsistentSolver(arm), path, speed, at_boundary=policy
        )
        for policy in POLICIES
    }
    for contact in followers["reflect"].contacts:
        print(f"contact: {contact.kind} ({contact.boundary} boundary) at s = {contact.s:.4f} m")
    runs = {}
    for policy, follower in followers.items():
        run = follower.run(q0, duration, dt)
        runs[policy] = run

        print(f"at_boundary={policy!r}: (path end {path.s_end:.4f} m)")
        print(run.summary(indent="  "))
    if figure is not None:
        title = "Corner on the outer boundary (turning contact): reflect, hold, pass"
        print(f"figure written to {save_figure(runs, arm, figure, title)}")
    return runs


if __name__ == "__main__":
    main(figure="follow_corner_policies.png")
