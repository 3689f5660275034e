"""The 3D scene of a run in a viser server: the arm, its paths, boundaries, ghosts, readouts.

:class:`RunStage` adds the nodes once (world frame, metres) and :meth:`RunStage.show` moves
them to one configuration. The same stage feeds the live viewer and the recorded HTML export.
Drawn: the arm as capsules (:mod:`srsik.viewer.scene`) or, with the timeline's
:class:`~srsik.viewer.meshes.UrdfGeometry`, as the URDF's link meshes (a mesh node per link,
moved by one transform per frame; a tool beyond the flange stays a capsule), the commanded
TCP path (blue) and the achieved TCP trail up to now (orange), the wrist centre and the
wrist's workspace boundaries (spheres about the shoulder of radius d_se + d_ew and
|d_se - d_ew|, where S4 = 0), the other IK branches at the current pose and arm angle
(:func:`ik_all`; they share every link segment, so each is drawn by its grey fins,
:func:`srsik.viewer.scene.branch_fins`, beside the arm's dark ones, and the readout counts the
branches inside the joint limits), the elbow circle of the current branch (the elbow's
positions over all arm angles: green where :func:`feasible_arm_angles` keeps every joint in
its limits, red elsewhere) and a text readout.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from srsik.exceptions import SrsikError
from srsik.model.arm import SRSArm
from srsik.model.arm_angle import arm_angle
from srsik.position_ik.arm_angle import branch
from srsik.position_ik.closed_form import ik_all, inside_limits
from srsik.position_ik.intervals import feasible_arm_angles
from srsik.viewer.scene import (
    JOINTS,
    arm_capsules,
    arm_points,
    branch_fins,
    capsule_mesh,
    segment_pose,
    wxyz_from_matrix,
)
from srsik.viewer.timeline import Timeline

ARM_COLOR = (235, 120, 40)
JOINT_COLOR = (60, 60, 70)
COMMAND_COLOR = (40, 90, 220)
TRAIL_COLOR = (240, 140, 0)
GHOST_COLOR = (150, 150, 150)
FEASIBLE_COLOR = (30, 170, 60)
INFEASIBLE_COLOR = (210, 40, 40)
#: The initial camera's position from the shoulder, in outer reaches (world frame).
CAMERA_OFFSET = np.array([1.3, -1.9, 0.55])
#: Points on the elbow circle.
CIRCLE_POINTS = 72
#: Samples of the achieved trail (the node keeps its size; later points sit at the TCP).
TRAIL_POINTS = 300
#: Line segments of the ghost branches: seven other branches, three fins each.
GHOST_SEGMENTS = 21


def _segments(points: np.ndarray) -> np.ndarray:
    """(K - 1, 2, 3) consecutive pairs of (K, 3) points; one zero-length pair for K < 2."""
    if points.shape[0] < 2:
        start = points[0] if points.shape[0] else np.zeros(3)
        return np.stack([start, start])[None]
    return np.stack([points[:-1], points[1:]], axis=1)


def elbow_circle(arm: SRSArm, q: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(K, 3) elbow positions, world, m, for arm angles ``angles`` ((K,), rad) at the pose of
    ``q``: the elbow turned about the shoulder-wrist line by psi - psi(q), right-handed about
    shoulder -> wrist (the sense in which psi grows)."""
    shoulder, elbow, wrist = arm.shoulder, arm.elbow(q), arm.wrist_center(q)
    u = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
    e = elbow - shoulder
    along = u * (u @ e)
    radial = e - along
    turn = angles - arm_angle(arm, q)
    cos, sin = np.cos(turn)[:, None], np.sin(turn)[:, None]
    return shoulder + along + cos * radial + sin * np.cross(u, radial)


def rate_text(ratio: np.ndarray) -> str:
    """The busiest joint of one sample's rate ratios ((7,), NaN for a joint without a limit):
    the largest among the limited joints, or "no rate limits" when none is limited."""
    if not np.any(np.isfinite(ratio)):
        return "fastest joint: no rate limits"
    worst = int(np.nanargmax(ratio))
    return f"fastest joint: {worst + 1} at {100 * ratio[worst]:.0f} % of its limit"


def readout(timeline: Timeline, index: int) -> str:
    """The text readout of sample ``index``: time, S4, b, psi, sigma_min, the busiest joint."""
    psi = timeline.arm_angle[index]
    psi_text = "undefined" if math.isnan(psi) else f"{math.degrees(psi):+.1f} deg"
    return (
        f"{timeline.label}   t = {timeline.time[index]:.3f} s\n"
        f"S4 = {timeline.s4[index]:+.4f}   b = {timeline.scale[index]:+.3f}\n"
        f"arm angle = {psi_text}   sigma_min = {timeline.sigma_min[index]:.4f}\n"
        f"{rate_text(timeline.rate_ratio[index])}"
    )


def add_workspace_spheres(scene: Any, arm: SRSArm, prefix: str) -> None:
    """The wrist centre's outer and inner reach about the shoulder (radii d_se + d_ew and
    |d_se - d_ew|, m) as faint wireframe spheres ``{prefix}/outer`` and ``{prefix}/inner``."""
    for name, radius, color in (
        ("outer", arm.outer_reach, (120, 160, 220)),
        ("inner", arm.inner_reach, (220, 140, 120)),
    ):
        if radius > 1e-6:
            scene.add_icosphere(
                f"{prefix}/{name}",
                radius,
                color=color,
                subdivisions=3,
                wireframe=True,
                opacity=0.12,
                position=arm.shoulder,
            )


class RunStage:
    """The scene nodes of ``timeline`` in the viser ``server`` (scene names under ``/srsik``)."""

    def __init__(self, server: Any, timeline: Timeline, *, ghosts: bool = True) -> None:
        self.server, self.timeline, self.ghosts = server, timeline, ghosts
        arm, scene = timeline.arm, server.scene
        self.meshes = self._add_meshes(scene, timeline)
        self.links: dict[str, Any] = {}
        for capsule in arm_capsules(arm, timeline.q[0]):
            if self.meshes and capsule.name != "tool":
                continue  # the URDF's meshes draw the links; a tool stays a capsule
            vertices, faces = capsule_mesh(capsule.length, capsule.radius)
            self.links[capsule.name] = scene.add_mesh_simple(
                f"/srsik/arm/{capsule.name}", vertices, faces, color=ARM_COLOR
            )
        radius = 1.25 * arm_capsules(arm, timeline.q[0])[0].radius
        self.joints = {
            name: scene.add_icosphere(f"/srsik/arm/{name}_joint", radius, color=JOINT_COLOR)
            for name in ([] if self.meshes else JOINTS)
        }
        self._add_static(scene, arm, timeline)
        self.trail_samples = timeline.frames(TRAIL_POINTS)
        start = np.repeat(timeline.tcp[:1], self.trail_samples.shape[0], axis=0)
        self.trail = scene.add_line_segments(
            "/srsik/trail", _segments(start), TRAIL_COLOR, thickness=3.0, thickness_units="screen"
        )
        self.ghost_lines = scene.add_line_segments(
            "/srsik/ghosts",
            np.zeros((GHOST_SEGMENTS, 2, 3)),
            GHOST_COLOR,
            thickness=2.0,
            thickness_units="screen",
            visible=ghosts,
        )
        self.fins = scene.add_line_segments(
            "/srsik/arm/fins",
            np.zeros((3, 2, 3)),
            JOINT_COLOR,
            thickness=4.0,
            thickness_units="screen",
        )
        self.branch_text = ""
        self.band = scene.add_line_segments(
            "/srsik/arm_angle_band",
            np.zeros((CIRCLE_POINTS, 2, 3)),
            FEASIBLE_COLOR,
            thickness=4.0,
            thickness_units="screen",
        )
        self.label = scene.add_label(
            "/srsik/readout", "", position=self._label_position(), anchor="top-left"
        )
        self.index = -1
        reach, shoulder = arm.outer_reach, arm.shoulder
        server.initial_camera.position = shoulder + reach * CAMERA_OFFSET
        server.initial_camera.look_at = shoulder - np.array([0.0, 0.0, 0.2 * reach])

    @staticmethod
    def _add_meshes(scene: Any, timeline: Timeline) -> dict[str, Any]:
        """A mesh node per link of the timeline's URDF geometry (none: capsules)."""
        if timeline.urdf is None:
            return {}
        return {
            link.name: scene.add_mesh_simple(
                f"/srsik/arm/mesh/{link.name}", link.vertices, link.faces, color=link.color
            )
            for link in timeline.urdf.links
        }

    def _add_static(self, scene: Any, arm: SRSArm, timeline: Timeline) -> None:
        scene.add_grid("/srsik/floor", width=2.0, height=2.0, cell_size=0.1)
        if timeline.commanded.shape[0] >= 2:
            scene.add_line_segments(
                "/srsik/commanded",
                _segments(timeline.commanded),
                COMMAND_COLOR,
                thickness=2.0,
                thickness_units="screen",
            )
        add_workspace_spheres(scene, arm, "/srsik/workspace")

    def _label_position(self) -> np.ndarray:
        """Left of the arm and below the shoulder as the initial camera sees it (the live
        viewer's side panel covers the right of the view), the text growing right and down
        from there."""
        arm = self.timeline.arm
        right = np.cross(-CAMERA_OFFSET, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        return arm.shoulder + arm.outer_reach * (-1.5 * right + np.array([0.0, 0.0, 0.45]))

    def show(self, index: int) -> None:
        """Put every moving node at sample ``index`` of the timeline."""
        timeline = self.timeline
        self.show_configuration(timeline.q[index], readout(timeline, index))
        trail = timeline.tcp[self.trail_samples]
        trail[self.trail_samples > index] = timeline.tcp[index]
        self.trail.points = _segments(trail).astype(np.float32)
        self.index = index

    def show_configuration(self, q: np.ndarray, text: str) -> None:
        """The arm, its ghosts and its arm-angle band at the joint angles ``q`` ((7,), rad),
        with the readout ``text``."""
        arm = self.timeline.arm
        points = arm_points(arm, q)
        for capsule in arm_capsules(arm, q):
            if capsule.name in self.links:
                wxyz, position = segment_pose(capsule.start, capsule.end)
                handle = self.links[capsule.name]
                handle.wxyz, handle.position = wxyz, position
        if self.meshes and self.timeline.urdf is not None:
            for name, pose in self.timeline.urdf.link_poses(q).items():
                handle = self.meshes[name]
                handle.wxyz, handle.position = wxyz_from_matrix(pose[:3, :3]), pose[:3, 3]
        for name, handle in self.joints.items():
            handle.position = points[name]
        self._show_arm_angles(np.asarray(q, dtype=float))
        self.label.text = f"{text}\n{self.branch_text}"

    def _show_arm_angles(self, q: np.ndarray) -> None:
        """The ghosts of the other branches and the feasible band, where psi is defined."""
        arm = self.timeline.arm
        self.fins.points = branch_fins(arm, q).astype(np.float32)  # defined at every pose
        try:
            psi = arm_angle(arm, q)
            pose = arm.fk(q)
            own = branch(arm, q)
            branches = ik_all(arm, pose, psi)
            others = [joints for b, joints in branches if b != own]
            intervals = feasible_arm_angles(arm, pose, own)
        except SrsikError:  # psi undefined here (the elbow straight or folded)
            self.ghost_lines.visible = False
            self.band.visible = False
            self.branch_text = "arm angle undefined: no IK branches shown"
            return
        if self.ghosts and others:
            segments = np.zeros((GHOST_SEGMENTS, 2, 3))
            segments[:] = arm.shoulder
            found = np.concatenate([branch_fins(arm, joints) for joints in others])
            segments[: found.shape[0]] = found[:GHOST_SEGMENTS]
            self.ghost_lines.points = segments.astype(np.float32)
            self.ghost_lines.visible = True
        else:
            self.ghost_lines.visible = False
        inside = inside_limits(arm, np.array([joints for _, joints in branches]))
        self.branch_text = f"IK branches inside the limits: {int(inside.sum())} of {len(branches)}"
        angles = np.linspace(-math.pi, math.pi, CIRCLE_POINTS + 1)
        circle = elbow_circle(arm, q, angles)
        middles = 0.5 * (angles[:-1] + angles[1:])
        inside = np.zeros(CIRCLE_POINTS, dtype=bool)
        for low, high in intervals:
            inside |= (middles >= low) & (middles <= high)
        colors = np.where(inside[:, None], FEASIBLE_COLOR, INFEASIBLE_COLOR).astype(np.uint8)
        self.band.points = _segments(circle)
        self.band.colors = np.repeat(colors[:, None, :], 2, axis=1)
        self.band.visible = True
