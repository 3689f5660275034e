"""Flange paths that meet the elbow boundary, built for :class:`srsik.PathFollower`.

The cases of the report of ``srsik reproduce`` (section "Path following beyond the paper"),
built with the library's public API only. Each builder constructs the *wrist* path it wants
(tangent to a boundary, reaching it at a corner, leaving the workspace) and returns the flange
path that has it, with a start configuration on the path: the flange orientation is held (or,
for the spline, interpolated), so the flange path is the wrist path plus the tool offset.
The ``follow_*`` scripts in ``examples/`` build the same paths on their own (a user copies
them); ``tests/reproduce/test_cases.py`` checks that they are the report's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from srsik import (
    ArcPath,
    CompositePath,
    FollowRun,
    PathFollower,
    SingularityConsistentSolver,
    SplinePath,
    SRSArm,
    StraightPath,
)
from srsik.exceptions import InvalidParameterError
from srsik.model.rotations import exp_so3
from srsik.motion.following import POLICIES
from srsik.paths import FlangePath, WristPath

#: Robot joints 5-7 at the start of the cases (rad): away from the wrist singularity S6 = 0.
WRIST_JOINTS = (math.radians(40.0), math.radians(50.0), math.radians(10.0))


@dataclass(frozen=True)
class FollowingCase:
    """A flange path, a start configuration on it and how to follow it.

    Attributes:
        key: Short identifier (file names). title: One line for the report.
        arm: The arm. path: The flange path. q0: (7,) robot joints at path.pose(s_start).
        speed: Nominal ds/dt, m/s. duration: Seconds to run. at_boundary: The follower's policy.
        dt: Integration step, s. path_factor: The follower's option (False: the SC scale
            alone at tangent contacts, for comparison).
    """

    key: str
    title: str
    arm: SRSArm
    path: FlangePath
    q0: np.ndarray
    speed: float
    duration: float
    at_boundary: str = "reflect"
    dt: float = 2e-3
    path_factor: bool = True

    def follower(self, n: int = 2) -> PathFollower:
        """The follower with a singularity-consistent solver of region order n (the solver's
        default, 2)."""
        solver = SingularityConsistentSolver(self.arm, n=n)
        return PathFollower(
            solver,
            self.path,
            self.speed,
            at_boundary=self.at_boundary,
            path_factor=self.path_factor,
        )

    def run(self, n: int = 2) -> FollowRun:
        return self.follower(n).run(self.q0, self.duration, self.dt, progress=False)


def unit(vector: ArrayLike) -> np.ndarray:
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


def perpendicular_unit(vector: ArrayLike, u: np.ndarray) -> np.ndarray:
    """The unit vector along the part of ``vector`` perpendicular to the unit vector u."""
    vector = np.asarray(vector, dtype=float)
    return unit(vector - (vector @ u) * u)


def start_configuration(
    arm: SRSArm, wrist_center: np.ndarray, elbow_sign: int, wrist_joints: tuple = WRIST_JOINTS
) -> np.ndarray:
    """Robot joints (7,) with the wrist centre at ``wrist_center`` on the ``elbow_sign``
    branch (q3 = 0) and joints 5-7 = ``wrist_joints``."""
    return np.concatenate([arm.wrist_position_ik(wrist_center, elbow_sign), wrist_joints])


def _held_pose(start: np.ndarray, wrist_start: np.ndarray, wrist_point: np.ndarray) -> np.ndarray:
    """The flange pose with the start orientation whose wrist centre is ``wrist_point``."""
    pose = start.copy()
    pose[:3, 3] = wrist_point + (start[:3, 3] - wrist_start)
    return pose


def tangent_circle(
    arm: SRSArm,
    radius: float,
    direction: ArrayLike,
    tangent: ArrayLike,
    *,
    tilt: float = 0.0,
    angle_before: float = 0.8,
    angle_after: float = 0.8,
    elbow_sign: int = 1,
) -> tuple[ArcPath, np.ndarray]:
    """A flange arc whose wrist circle (``radius``, m) touches the outer boundary at
    p_S + (d3 + d5) ``direction`` with ``tangent`` there, its plane tilted by ``tilt`` rad about
    the tangent away from the radial plane; it runs ``angle_before`` rad up to the contact and
    ``angle_after`` beyond. Returns (path, q0), q0 on the ``elbow_sign`` branch."""
    u = unit(direction)
    t = perpendicular_unit(tangent, u)
    inward = exp_so3(t * tilt) @ u  # the circle's centre lies along -inward from the contact
    contact = arm.shoulder + arm.outer_reach * u
    center = contact - radius * inward
    axis = unit(np.cross(inward, t))  # turning about it moves the contact along +t
    wrist_start = center + exp_so3(-axis * angle_before) @ (contact - center)
    q0 = start_configuration(arm, wrist_start, elbow_sign)
    start = arm.fk(q0)
    offset = start[:3, 3] - wrist_start
    return ArcPath(start, center + offset, axis, angle_before + angle_after), q0


def inner_tangent_line(
    arm: SRSArm,
    direction: ArrayLike,
    tangent: ArrayLike,
    *,
    before: float = 0.25,
    after: float = 0.25,
    elbow_sign: int = 1,
) -> tuple[StraightPath, np.ndarray]:
    """A straight flange line whose wrist line touches the inner boundary (r_s = |d3 - d5|)
    at p_S + |d3 - d5| ``direction`` along ``tangent``, ``before`` m up to it and ``after``
    beyond. A straight wrist line cannot touch the *outer* sphere from inside (it would lie
    outside on both sides of the contact); the inner one it can. Returns (path, q0)."""
    u = unit(direction)
    t = perpendicular_unit(tangent, u)
    contact = arm.shoulder + arm.inner_reach * u
    wrist_start = contact - before * t
    q0 = start_configuration(arm, wrist_start, elbow_sign)
    start = arm.fk(q0)
    end = _held_pose(start, wrist_start, contact + after * t)
    return StraightPath(start, end), q0


def _farthest(arm: SRSArm, wrist: WristPath, s_start: float, s_end: float) -> np.ndarray:
    """The wrist path's point farthest from the shoulder (grid, then a bounded search)."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(s_start, s_end, 2001)
    k = int(np.argmax(np.linalg.norm(wrist(grid) - arm.shoulder, axis=1)))
    low, high = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    found = minimize_scalar(
        lambda s: -float(np.linalg.norm(wrist(np.array([s]))[0] - arm.shoulder)),
        bounds=(low, high),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return wrist(np.array([found.x]))[0]


def tangent_spline(
    arm: SRSArm,
    wrist_waypoints: ArrayLike,
    turns: ArrayLike,
    *,
    elbow_sign: int = 1,
) -> tuple[SplinePath, np.ndarray]:
    """A C2 flange spline through waypoints whose wrist path touches the outer boundary.

    The tool turns through the waypoints by the rotation vectors ``turns`` (N, 3), rad, from
    the start orientation (a rotation spline; turns[0] should be 0); the flange waypoints are
    ``wrist_waypoints`` (N, 3) plus the tool offset at each waypoint's orientation, so the
    wrist passes through the given points. The whole path is then shifted along the radial
    direction of the wrist path's farthest point until that point is on the boundary (fixed
    point iteration on the exact wrist path, to 1e-13 m). Returns (path, q0)."""
    waypoints = np.array(wrist_waypoints, dtype=float)
    turns = np.array(turns, dtype=float)
    shift = np.zeros(3)
    for _ in range(50):
        q0 = start_configuration(arm, waypoints[0] + shift, elbow_sign)
        start = arm.fk(q0)
        tool_local = start[:3, :3].T @ (start[:3, 3] - arm.wrist_center(q0))
        rotations = np.array([exp_so3(turn) @ start[:3, :3] for turn in turns])
        flange_points = waypoints + shift + rotations @ tool_local
        path = SplinePath(flange_points, rotations)
        farthest = _farthest(arm, WristPath(arm, path), path.s_start, path.s_end)
        radial = farthest - arm.shoulder
        step = arm.outer_reach - float(np.linalg.norm(radial))
        shift = shift + step * unit(radial)
        if abs(step) < 1e-13:
            return path, q0
    raise RuntimeError("the tangent spline's shift did not converge")  # pragma: no cover


def corner_path(
    arm: SRSArm,
    direction: ArrayLike,
    side: ArrayLike,
    *,
    depth: float = 0.25,
    width_in: float = 0.1,
    width_out: float = 0.15,
    elbow_sign: int = 1,
) -> tuple[CompositePath, np.ndarray]:
    """Two straight flange segments whose wrist path runs out to the outer boundary at
    p_S + (d3 + d5) ``direction`` (a corner there, arriving with a radial speed: a turning
    contact) and back inside: from ``depth`` m in and ``width_in`` m along ``side`` to
    ``depth`` m in and ``width_out`` m the other way. Returns (path, q0)."""
    u = unit(direction)
    t = perpendicular_unit(side, u)
    corner = arm.shoulder + arm.outer_reach * u
    wrist_start = corner - depth * u + width_in * t
    wrist_end = corner - depth * u - width_out * t
    q0 = start_configuration(arm, wrist_start, elbow_sign)
    start = arm.fk(q0)
    middle = _held_pose(start, wrist_start, corner)
    end = _held_pose(start, wrist_start, wrist_end)
    return CompositePath([StraightPath(start, middle), StraightPath(middle, end)]), q0


def exit_line(
    arm: SRSArm,
    direction: ArrayLike,
    *,
    depth: float = 0.2,
    beyond: float = 0.2,
    elbow_sign: int = 1,
) -> tuple[StraightPath, np.ndarray]:
    """A straight flange line whose wrist line leaves the workspace: it starts ``depth`` m
    inside the outer boundary along -``direction`` and would end ``beyond`` m outside (a
    transversal contact at s = depth). Returns (path, q0)."""
    u = unit(direction)
    wrist_start = arm.shoulder + (arm.outer_reach - depth) * u
    q0 = start_configuration(arm, wrist_start, elbow_sign)
    start = arm.fk(q0)
    end = _held_pose(start, wrist_start, wrist_start + (depth + beyond) * u)
    return StraightPath(start, end), q0


def _circle_cases(arm: SRSArm, speed: float) -> list[FollowingCase]:
    cases = []
    for k, (radius, tilt) in enumerate(((0.15, 0.0), (0.3, 0.6), (0.45, -0.9))):
        path, q0 = tangent_circle(
            arm,
            radius,
            [0.6, 0.3, 0.74],
            [0.3, -1.0, 0.2],
            tilt=tilt,
            angle_before=1.4,
            angle_after=1.4,
        )
        title = (
            f"Wrist circle of radius {radius} m tangent to the outer boundary, plane tilted "
            f"{math.degrees(tilt):.0f} deg"
        )
        duration = path.s_end / speed + 0.25
        cases.append(
            FollowingCase(f"tangent_circle_{k + 1}", title, arm, path, q0, speed, duration)
        )
    # The second circle once more with the SC scale alone: b -> 0 at the tangent point.
    second = cases[1]
    cases.append(
        replace(
            second,
            key="tangent_circle_2_sc_only",
            title=second.title + ", SC scale alone (no path factor)",
            path_factor=False,
        )
    )
    return cases


def _line_cases(arm: SRSArm, speed: float) -> list[FollowingCase]:
    line, q0 = inner_tangent_line(arm, [0.8, -0.5, 0.1], [0.4, 0.7, -0.3])
    title = "Straight line tangent to the inner boundary (folded arm, q4 = pi)"
    return [
        FollowingCase(
            "inner_tangent_line", title, arm, line, q0, speed / 2, line.s_end / (speed / 2) + 0.25
        )
    ]


def _spline_cases(arm: SRSArm, speed: float) -> list[FollowingCase]:
    waypoints = [[0.35, -0.45, 0.55], [0.5, -0.15, 0.8], [0.45, 0.2, 0.85], [0.25, 0.45, 0.6]]
    turns = [[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.3, -0.1, 0.2], [0.1, -0.2, 0.4]]
    spline, q0 = tangent_spline(arm, np.array(waypoints) + arm.shoulder, turns)
    title = "Spline through four waypoints, the tool turning, tangent to the outer boundary"
    return [
        FollowingCase("tangent_spline", title, arm, spline, q0, speed, spline.s_end / speed + 0.25)
    ]


def _corner_cases(arm: SRSArm, speed: float) -> list[FollowingCase]:
    corner, q0 = corner_path(arm, [0.6, 0.3, 0.74], [0.0, 0.0, 1.0])
    return [
        FollowingCase(
            f"corner_{policy}",
            f"Corner on the outer boundary (turning contact), at_boundary={policy!r}",
            arm,
            corner,
            q0,
            speed,
            4.0,
            at_boundary=policy,
        )
        for policy in POLICIES
    ]


def _exit_cases(arm: SRSArm, speed: float) -> list[FollowingCase]:
    line, q0 = exit_line(arm, [0.5, -0.6, 0.6])
    return [
        FollowingCase(
            f"exit_{policy}",
            f"Line leaving the workspace (transversal contact), at_boundary={policy!r}",
            arm,
            line,
            q0,
            speed,
            3.0,
            at_boundary=policy,
        )
        for policy in POLICIES
    ]


#: The report's groups of cases (one figure each), in the report's order.
REPORT_GROUPS = {
    "tangent_circles": _circle_cases,
    "inner_tangent_line": _line_cases,
    "tangent_spline": _spline_cases,
    "corner": _corner_cases,
    "exit": _exit_cases,
}


def report_cases(group: str | None = None, speed: float = 0.2) -> list[FollowingCase]:
    """The cases of the report's path-following section (paper arm), all or one group of
    :data:`REPORT_GROUPS`; nominal path speed ``speed`` m/s (half of it on the inner line,
    where the folded arm's joints turn fastest)."""
    if group is not None and group not in REPORT_GROUPS:
        raise InvalidParameterError("group", group, f"must be one of {list(REPORT_GROUPS)}")
    arm = SRSArm.paper()
    groups = REPORT_GROUPS if group is None else {group: REPORT_GROUPS[group]}
    return [case for build in groups.values() for case in build(arm, speed)]
