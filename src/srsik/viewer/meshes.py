"""The URDF's own link geometry for the viewer: visual meshes placed by the URDF's FK.

An :class:`srsik.SRSArm` keeps kinematics only, so the meshes come from the URDF file
again: :class:`UrdfGeometry` loads the visual geometry of every link below ``base_link``
(yourdfpy and trimesh, extra ``urdf``), one mesh per link in that link's frame (its visuals
merged, each placed by its ``<origin>``), and :meth:`UrdfGeometry.link_poses` places them at
the robot's joint angles q ((7,), rad, the URDF's own convention and the order of the chain
``base_link`` -> ``tip_link``, as :func:`srsik.from_urdf` reads them) with the URDF's forward
kinematics, in the ``base_link`` frame: the world frame of the imported arm. Other movable
joints (a gripper's fingers) stay at zero. A link mesh over :data:`MAX_TRIANGLES` triangles is
decimated by vertex clustering (:func:`decimate`) so a recorded HTML file stays small.
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_integer
from srsik.exceptions import InvalidParameterError, RobotDescriptionError
from srsik.model.arm import SRSArm, check_arm

#: Triangles kept per link mesh at most; a larger mesh is decimated (:func:`decimate`).
MAX_TRIANGLES = 20_000
#: How far (m) the arm's shoulder, elbow and wrist centre may lie off the URDF's joint axes.
AXIS_TOLERANCE = 1e-6
_DEFAULT_COLOR = (235, 120, 40)


class MissingMeshesWarning(UserWarning):
    """A run file names a URDF whose meshes cannot be drawn: the viewer draws capsules."""


@dataclass(frozen=True, eq=False)
class LinkMesh:
    """A link's visual geometry: ``vertices`` (V, 3) float32, m, in the link's frame;
    ``faces`` (F, 3) uint32; ``color`` RGB 0-255."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    color: tuple[int, int, int]


def decimate(
    vertices: ArrayLike, faces: ArrayLike, max_faces: int = MAX_TRIANGLES
) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_faces`` triangles of the mesh (``vertices`` (V, 3), ``faces`` (F, 3)):
    vertices merged on a grid (their mean kept) whose cell grows by 1.5 until few enough
    triangles are left, triangles with merged corners dropped. A small mesh is returned as is."""
    max_faces = check_integer(max_faces, "max_faces", 1, 10**9)
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if faces.shape[0] <= max_faces:
        return vertices.astype(np.float32), faces.astype(np.uint32)
    extent = float(np.ptp(vertices, axis=0).max()) or 1.0
    cell = extent / math.sqrt(max_faces)
    while True:
        keys = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
        _, index, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        index = index.ravel()
        merged = np.zeros((counts.shape[0], 3))
        np.add.at(merged, index, vertices)
        merged /= counts[:, None]
        kept = index[faces]
        kept = kept[
            (kept[:, 0] != kept[:, 1]) & (kept[:, 1] != kept[:, 2]) & (kept[:, 0] != kept[:, 2])
        ]
        _, first = np.unique(np.sort(kept, axis=1), axis=0, return_index=True)
        kept = kept[np.sort(first)]  # each triangle once, its winding kept
        if kept.shape[0] <= max_faces:
            return merged.astype(np.float32), kept.astype(np.uint32)
        cell *= 1.5


def _load(path: Path) -> Any:
    try:
        import yourdfpy
    except ImportError:  # pragma: no cover - yourdfpy is in the dev extra
        raise InvalidParameterError(
            "urdf", str(path), "needs the optional dependency: pip install 'srsik[urdf]'"
        ) from None
    if not path.is_file():
        reason = "is a directory" if path.is_dir() else "does not exist"
        raise RobotDescriptionError("urdf", str(path), f"{reason}: give a URDF file")
    quiet = logging.getLogger("yourdfpy")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)  # a missing mesh file is reported below, by link
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return yourdfpy.URDF.load(
                str(path),
                build_scene_graph=True,
                load_meshes=True,
                build_collision_scene_graph=False,
                load_collision_meshes=False,
            )
    except Exception as error:  # the parser's errors are of any type
        raise RobotDescriptionError(
            "urdf", str(path), f"is not a readable URDF ({type(error).__name__}: {error})"
        ) from error
    finally:
        quiet.setLevel(level)


def _chain_ends(robot: Any, base_link: str | None, tip_link: str | None) -> tuple[str, str]:
    """``base_link`` (default: the URDF's root link) and ``tip_link`` (default: the child of
    the seventh revolute joint down from the base, where the links do not branch before it)."""
    if base_link is None:
        children = {joint.child for joint in robot.joints}
        roots = [link.name for link in robot.links if link.name not in children]
        if len(roots) != 1:
            raise InvalidParameterError("base_link", None, f"is needed: the roots are {roots}")
        base_link = roots[0]
    if tip_link is not None:
        return base_link, tip_link
    below: dict[str, list[Any]] = {}
    for joint in robot.joints:
        below.setdefault(joint.parent, []).append(joint)
    link, count = base_link, 0
    while count < 7:
        joints = below.get(link, [])
        if len(joints) != 1:
            raise InvalidParameterError(
                "tip_link", None, f"is needed: link {link!r} has {len(joints)} child joints"
            )
        count += joints[0].type in ("revolute", "continuous")
        link = joints[0].child
    return base_link, link


def _chain_joints(robot: Any, base_link: str, tip_link: str) -> tuple[str, ...]:
    """The names of the revolute joints from ``base_link`` down to ``tip_link``, in order."""
    links = {link.name for link in robot.links}
    for name, link in (("base_link", base_link), ("tip_link", tip_link)):
        if link not in links:
            raise InvalidParameterError(name, link, f"not a link of the URDF ({sorted(links)})")
    parents = {joint.child: joint for joint in robot.joints}
    path: list[Any] = []
    link = tip_link
    while link != base_link:
        if link not in parents or len(path) > len(robot.joints):
            raise InvalidParameterError(
                "tip_link", tip_link, f"no chain of joints from {base_link!r} to it"
            )
        path.append(parents[link])
        link = parents[link].parent
    names = tuple(j.name for j in reversed(path) if j.type in ("revolute", "continuous"))
    if len(names) != 7:
        raise InvalidParameterError(
            "tip_link", tip_link, f"the chain from {base_link!r} holds {len(names)} revolute joints"
        )
    return names


def _color(visual: Any, named: dict[str, Any]) -> tuple[int, int, int]:
    """The RGB (0-255) of a visual's material, or of the robot's material of that name."""
    material: Any = getattr(visual, "material", None)
    color = getattr(material, "color", None)
    if color is None and getattr(material, "name", None) in named:
        color = getattr(named[material.name], "color", None)
    rgba = getattr(color, "rgba", None)
    if rgba is None or len(rgba) < 3:
        return _DEFAULT_COLOR
    red, green, blue = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return red, green, blue


def _link_meshes(urdf: Any, links: set[str], urdf_path: Path) -> tuple[LinkMesh, ...]:
    """One merged mesh per link of ``links`` with visual geometry, in the link's frame; a
    mesh file that cannot be loaded is refused by name."""
    graph = urdf.scene.graph
    parts: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for node in graph.nodes_geometry:
        link = graph.transforms.parents.get(node)
        if link not in links:
            continue
        transform, name = graph.get(frame_to=node, frame_from=link)
        mesh = urdf.scene.geometry[name]
        vertices = np.asarray(mesh.vertices, dtype=float) @ transform[:3, :3].T + transform[:3, 3]
        parts.setdefault(link, []).append((vertices, np.asarray(mesh.faces, dtype=np.int64)))
    named = {m.name: m for m in (urdf.robot.materials or []) if getattr(m, "name", None)}
    colors = {
        link.name: _color(link.visuals[0], named) for link in urdf.robot.links if link.visuals
    }
    lost = [
        visual.geometry.mesh.filename
        for link in urdf.robot.links
        if link.name in links and link.name not in parts
        for visual in link.visuals
        if visual.geometry is not None and visual.geometry.mesh is not None
    ]
    if lost:
        raise RobotDescriptionError(
            "urdf", str(urdf_path), f"has visual meshes that could not be loaded: {lost}"
        )
    meshes = []
    for link in sorted(parts):
        offsets = np.cumsum([0] + [v.shape[0] for v, _ in parts[link]])
        vertices = np.vstack([v for v, _ in parts[link]])
        faces = np.vstack([f + o for (_, f), o in zip(parts[link], offsets, strict=False)])
        vertices32, faces32 = decimate(vertices, faces)
        meshes.append(LinkMesh(link, vertices32, faces32, colors.get(link, _DEFAULT_COLOR)))
    return tuple(meshes)


def _below(robot: Any, base_link: str) -> set[str]:
    """``base_link`` and every link below it."""
    children: dict[str, list[str]] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append(joint.child)
    found, stack = set(), [base_link]
    while stack:
        link = stack.pop()
        if link not in found:
            found.add(link)
            stack.extend(children.get(link, []))
    return found


class UrdfGeometry:
    """The visual meshes of the URDF at ``path`` for the chain ``base_link`` -> ``tip_link``
    (the links and the seven revolute joints :func:`srsik.from_urdf` imports). Without
    ``base_link``: the URDF's root link; without ``tip_link``: the child link of the seventh
    revolute joint below the base (refused where the links branch before it).

    Attributes:
        path: the URDF file (resolved). base_link, tip_link: the chain's ends.
        joint_names: the chain's seven revolute joints, base first (the order of q).
        links: a :class:`LinkMesh` per link with visual geometry (empty: the viewer draws
            capsules).

    Raises:
        RobotDescriptionError: ``path`` is missing or not a readable URDF, or a visual mesh
            file of the chain's links cannot be loaded.
        InvalidParameterError: unknown links, or no chain of seven revolute joints between them.
    """

    def __init__(
        self, path: str | Path, base_link: str | None = None, tip_link: str | None = None
    ) -> None:
        if not isinstance(path, (str, Path)):
            raise InvalidParameterError("urdf", path, "must be a URDF file path (str or Path)")
        for name, link in (("base_link", base_link), ("tip_link", tip_link)):
            if link is not None and not isinstance(link, str):
                raise InvalidParameterError(name, link, "must be a link name (str) or None")
        self.path = Path(path).resolve()
        self._urdf = _load(self.path)
        robot = self._urdf.robot
        self.base_link, self.tip_link = _chain_ends(robot, base_link, tip_link)
        self.joint_names = _chain_joints(robot, self.base_link, self.tip_link)
        self.links = _link_meshes(self._urdf, _below(robot, self.base_link), self.path)

    def __repr__(self) -> str:
        return f"UrdfGeometry({str(self.path)!r}, {self.base_link!r}, {self.tip_link!r})"

    def link_poses(self, q: ArrayLike) -> dict[str, np.ndarray]:
        """base_link_T_link (4, 4), m, of each link of :attr:`links` at the robot's joint
        angles ``q`` ((7,), rad): the URDF's forward kinematics (yourdfpy)."""
        q = as_vector(q, "q", (7,))
        urdf = self._urdf
        urdf.update_cfg(dict(zip(self.joint_names, q.tolist(), strict=True)))
        return {
            mesh.name: np.array(urdf.get_transform(frame_to=mesh.name, frame_from=self.base_link))
            for mesh in self.links
        }

    def axes(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Points (7, 3) and unit directions (7, 3), base_link frame, of the chain's joint
        axes at ``q`` ((7,), rad)."""
        q = as_vector(q, "q", (7,))
        urdf = self._urdf
        urdf.update_cfg(dict(zip(self.joint_names, q.tolist(), strict=True)))
        points, directions = np.empty((7, 3)), np.empty((7, 3))
        for i, name in enumerate(self.joint_names):
            joint = urdf.joint_map[name]
            frame = np.array(urdf.get_transform(frame_to=joint.child, frame_from=self.base_link))
            axis = frame[:3, :3] @ np.asarray(joint.axis, dtype=float)
            points[i], directions[i] = frame[:3, 3], axis / np.linalg.norm(axis)
        return points, directions

    def check_arm(self, arm: SRSArm, samples: int = 3) -> None:
        """Refuse (:class:`InvalidParameterError` naming ``urdf``) an ``arm`` the URDF does not
        describe: at ``samples`` joint configurations its shoulder must lie on the URDF's
        axes 1-3, its elbow on axis 4 and its wrist centre on axes 5-7 (within
        :data:`AXIS_TOLERANCE`). A tool (``SRSArm.with_tool``) does not matter."""
        check_arm(arm)
        rng = np.random.default_rng(7)
        for q in rng.uniform(-1.0, 1.0, size=(samples, 7)):
            points, directions = self.axes(q)
            centres = [arm.shoulder] * 3 + [arm.elbow(q)] + [arm.wrist_center(q)] * 3
            for i, centre in enumerate(centres):
                offset = centre - points[i]
                gap = float(np.linalg.norm(offset - directions[i] * (offset @ directions[i])))
                if not gap <= AXIS_TOLERANCE:
                    raise InvalidParameterError(
                        "urdf",
                        str(self.path),
                        f"does not describe the arm {arm.name!r}: at q = {np.round(q, 3).tolist()}"
                        f" its joint-{i + 1} axis misses the arm's joint centre by {gap:.3g} m",
                    )
