"""A straight flange line whose wrist line leaves the workspace, under each policy .

The wrist line (:func:`exit_line`, a :class:`srsik.StraightPath` of the flange with its
orientation held) starts 0.2 m inside the outer boundary r_s = d3 + d5 of the paper's arm and
runs radially out to 0.2 m beyond it: a *transversal* contact at s = 0.2 m, where the arm is
stretched (S4 = 0) and the rest of the path is out of reach. The singularity-consistent scale
b falls to 0 there and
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


def exit_line(
    arm: srsik.SRSArm,
    direction,
    *,
    depth: float = 0.2,
    beyond: float = 0.2,
    elbow_sign: int = 1,
) -> tuple[srsik.StraightPath, np.ndarray]:
    """A straight flange line whose wrist line leaves the workspace: it starts ``depth`` m
    inside the outer boundary along -``direction`` and would end ``beyond`` m outside (a
    transversal contact at s = depth). Returns (path, q0): q0 (7,) rad on the path's start."""
    u = unit(direction)
    wrist_start = arm.shoulder + (arm.outer_reach - depth) * u
    q0 = np.concatenate([arm.wrist_position_ik(wrist_start, elbow_sign), WRIST_JOINTS])
    start = arm.fk(q0)
    end = held_pose(start, wrist_start, wrist_start + (depth + beyond) * u)
    return srsik.StraightPath(start, end), q0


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
    duration: float = 3.0,
    figure: str | Path | None = None,
) -> dict[str, srsik.FollowRun]:
    arm = srsik.SRSArm.paper()
    path, q0 = exit_line(arm, direction=[0.5, -0.6, 0.6], depth=0.2, beyond=0.2)
    print(f"exit line: {path.s_end:.4f} m, radially out of the workspace")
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
        title = "Line leaving the workspace (transversal contact): reflect, hold, pass"
        print(f"figure written to {save_figure(runs, arm, figure, title)}")
    return runs


if __name__ == "__main__":
    main(figure="follow_exit_policies.png")
