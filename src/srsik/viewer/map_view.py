"""A grid workspace map in the browser viewer (viser): one point per grid position, coloured
by a per-position value, with the arm and the wrist's workspace spheres (``docs/maps.md``,
"The map in the 3D viewer").

The per-position values, over the map's K orientations (the same aggregation as
:func:`srsik.viewer.map_figures.position_values`):

* ``"reachability"``: the share of the orientations some branch reaches inside the limits
  (0 .. 1);
* ``"width"``: the mean over the orientations of the best branch's widest feasible arm-angle
  interval (rad, 0 .. 2 pi; 0 where no branch reaches);
* ``"sigma_min"``: the mean, over the orientations some branch reaches, of the best branch's
  smallest singular value of the (6, 7) world Jacobian at its best arm angle (0 .. the map's
  largest).

A position no orientation reaches is *unreachable*: hidden, or grey with ``unreachable=True``
(never a colour of the colour bar). Beyond ``max_points`` shown positions the grid is thinned
by one stride along every axis (every s-th coordinate, s the smallest integer that brings the
count to ``max_points`` or fewer), so the cloud keeps the grid's shape; the legend says so.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_integer
from srsik.exceptions import InvalidParameterError
from srsik.maps.posemap import PoseMap
from srsik.model.arm import SRSArm
from srsik.viewer.export import page_path, write_page
from srsik.viewer.map_figures import position_values
from srsik.viewer.scene import JOINTS, arm_capsules, arm_points, capsule_mesh, segment_pose
from srsik.viewer.stage import ARM_COLOR, CAMERA_OFFSET, JOINT_COLOR, add_workspace_spheres

#: The values :func:`map_scene` colours by.
VALUES = ("reachability", "width", "sigma_min")
#: The colour of unreachable positions (shown with ``unreachable=True``).
UNREACHABLE_COLOR = (170, 170, 170)
#: The default cap on shown positions (about 2 MB of HTML per 10^5 points).
MAX_POINTS = 200_000
#: Swatches of the colour bar.
BAR_SWATCHES = 24
_UNITS = {"reachability": "share of orientations", "width": "rad", "sigma_min": ""}


def map_values(posemap: PoseMap, value: str = "reachability") -> tuple[np.ndarray, np.ndarray]:
    """(values, reached) per grid position, each (n_x, n_y, n_z): ``value`` (module
    docstring) and whether some orientation is reached there.

    Raises:
        InvalidParameterError: a map without a grid, or an unknown ``value``.
    """
    if value not in VALUES:
        raise InvalidParameterError("value", value, f"must be one of {', '.join(VALUES)}")
    reach, width = position_values(posemap)  # checks posemap and its grid
    reached = reach > 0.0
    if value == "reachability":
        return reach, reached
    if value == "width":
        return width, reached
    best = posemap.best_branch.astype(np.int64)
    rows = np.arange(len(posemap))
    sigma = np.where(best >= 0, posemap.sigma_min[rows, np.maximum(best, 0)], np.nan)
    sigma = posemap.on_grid(sigma)
    count = np.isfinite(sigma).sum(axis=3)
    total = np.where(np.isfinite(sigma), sigma, 0.0).sum(axis=3)
    return np.where(count > 0, total / np.maximum(count, 1), 0.0), reached


def map_points(
    posemap: PoseMap,
    value: str = "reachability",
    *,
    unreachable: bool = False,
    cutaway: bool = False,
    max_points: int = MAX_POINTS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The shown positions: (points (M, 3), world, m; values (M,); reached (M,) bool; the
    stride s >= 1 of the thinning, module docstring). ``cutaway`` leaves out the positions in
    front of the plane y = the shoulder's y (y smaller: the side the initial camera looks
    from).

    Raises:
        InvalidParameterError: a map without a grid, an unknown ``value``, a non-bool
            ``unreachable`` or ``cutaway``, or ``max_points`` < 1.
    """
    for name, flag in (("unreachable", unreachable), ("cutaway", cutaway)):
        if not isinstance(flag, bool):
            raise InvalidParameterError(name, flag, "must be a bool")
    max_points = check_integer(max_points, "max_points", 1, 10**8)
    values, reached = map_values(posemap, value)
    grid = posemap.grid
    assert grid is not None
    shown = np.ones_like(reached) if unreachable else reached.copy()
    if cutaway:
        shown &= (grid.axes[1] >= posemap.arm.shoulder[1] - 1e-9)[None, :, None]
    stride = 1
    while int(shown[::stride, ::stride, ::stride].sum()) > max_points:
        stride += 1
    axes = [axis[::stride] for axis in grid.axes]
    mesh = np.meshgrid(*axes, indexing="ij")
    points = np.stack([m.ravel() for m in mesh], axis=1)
    keep = shown[::stride, ::stride, ::stride].ravel()
    picked_values = values[::stride, ::stride, ::stride].ravel()
    picked = reached[::stride, ::stride, ::stride].ravel()
    return points[keep], picked_values[keep], picked[keep], stride


def colors_of(values: np.ndarray, reached: np.ndarray, high: float) -> np.ndarray:
    """(M, 3) uint8 viridis colours of ``values`` on 0 .. ``high``, grey where not
    ``reached``."""
    from matplotlib import colormaps

    scaled = np.clip(values / high, 0.0, 1.0) if high > 0 else np.zeros_like(values)
    colors = (255 * colormaps["viridis"](scaled)[:, :3]).round().astype(np.uint8)
    colors[~reached] = UNREACHABLE_COLOR
    return colors


def _high(posemap: PoseMap, value: str, values: np.ndarray) -> float:
    """The top of the colour scale: 1, 2 pi, or the map's largest (position) sigma_min."""
    if value == "reachability":
        return 1.0
    if value == "width":
        return 2.0 * math.pi
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size and finite.max() > 0 else 1.0


def _scene(server_or_scene: object) -> Any:
    scene = getattr(server_or_scene, "scene", server_or_scene)
    if not callable(getattr(scene, "add_point_cloud", None)):
        raise InvalidParameterError(
            "server_or_scene", server_or_scene, "must be a viser.ViserServer or its scene"
        )
    return scene


def reference_configuration(arm: SRSArm, q: ArrayLike | None) -> np.ndarray:
    """``q`` checked ((7,), rad), or the zero configuration clipped into the joint limits."""
    if q is not None:
        return as_vector(q, "q", (7,))
    zero = np.zeros(7)
    if arm.position_limits is None:
        return zero
    limits = np.array(arm.position_limits)
    return np.clip(zero, limits[:, 0], limits[:, 1])


def map_scene(
    server_or_scene: object,
    posemap: PoseMap,
    *,
    value: str = "reachability",
    q: ArrayLike | None = None,
    unreachable: bool = False,
    cutaway: bool = True,
    max_points: int = MAX_POINTS,
    point_scale: float = 0.3,
) -> Any:
    """Add ``posemap`` to a viser server (or its ``scene``) under ``/srsik_map``; returns the
    point cloud's handle (``.points`` (M, 3) float32, world, m; ``.colors`` (M, 3) uint8).

    Args:
        value: ``"reachability"``, ``"width"`` or ``"sigma_min"`` (module docstring).
        q: the arm's reference configuration ((7,), rad; default: zero, clipped into the
            limits).
        unreachable: draw unreachable positions grey (default: hidden).
        cutaway: leave out the positions with y below the shoulder's (the near half as the
            initial camera sees it), so the arm and the map's inside show.
        max_points: the cap on shown positions (beyond it the grid is thinned).
        point_scale: a point's size as a share of the smallest grid spacing (shown).

    Also drawn: the arm as capsules, the wrist's workspace spheres about the shoulder (radius
    d_se + d_ew and |d_se - d_ew|), a colour bar beside the map and a label naming the value.

    Raises:
        InvalidParameterError: not a viser server or scene, a map without a grid, an unknown
            ``value``, a bad ``max_points`` or ``point_scale``.
        SrsikError: a ``q`` that is not 7 finite angles (its ShapeError, NonFiniteError, ...).
    """
    scene = _scene(server_or_scene)
    if not isinstance(point_scale, (int, float)) or not 0.0 < point_scale <= 10.0:
        raise InvalidParameterError("point_scale", point_scale, "must be a number in (0, 10]")
    points, values, reached, stride = map_points(
        posemap, value, unreachable=unreachable, cutaway=cutaway, max_points=max_points
    )
    arm = posemap.arm
    joints = reference_configuration(arm, q)
    every, every_reached = map_values(posemap, value)
    high = _high(posemap, value, every[every_reached])
    spacing = _spacing(posemap, stride)
    cloud = scene.add_point_cloud(
        "/srsik_map/points",
        points.astype(np.float32),
        colors_of(values, reached, high),
        point_size=point_scale * spacing,
        point_shape="square",
        precision="float32",
        point_shading="flat",
    )
    _add_arm(scene, arm, joints)
    add_workspace_spheres(scene, arm, "/srsik_map/workspace")
    _add_legend(scene, posemap, value, high, stride, len(points))
    server = server_or_scene if hasattr(server_or_scene, "initial_camera") else None
    if server is not None:
        server.initial_camera.position = arm.shoulder + arm.outer_reach * CAMERA_OFFSET
        server.initial_camera.look_at = arm.shoulder
    return cloud


def _spacing(posemap: PoseMap, stride: int) -> float:
    """The smallest spacing of the shown grid, m (the outer reach / 20 for a single point)."""
    grid = posemap.grid
    assert grid is not None
    steps = [float(np.min(np.diff(axis))) for axis in grid.axes if len(axis) > 1]
    return stride * min(steps) if steps else posemap.arm.outer_reach / 20.0


def _add_arm(scene: Any, arm: SRSArm, q: np.ndarray) -> None:
    for capsule in arm_capsules(arm, q):
        vertices, faces = capsule_mesh(capsule.length, capsule.radius)
        wxyz, position = segment_pose(capsule.start, capsule.end)
        scene.add_mesh_simple(
            f"/srsik_map/arm/{capsule.name}",
            vertices,
            faces,
            color=ARM_COLOR,
            wxyz=wxyz,
            position=position,
        )
    radius = 1.25 * arm_capsules(arm, q)[0].radius
    points = arm_points(arm, q)
    for name in JOINTS:
        scene.add_icosphere(
            f"/srsik_map/arm/{name}_joint", radius, color=JOINT_COLOR, position=points[name]
        )


def legend_text(value: str, high: float, stride: int, count: int, orientations: int) -> str:
    """The legend label: the value, its scale's ends, what grey means, the thinning."""
    unit = f" ({_UNITS[value]})" if _UNITS[value] else ""
    lines = [
        f"{value}{unit} over {orientations} orientations",
        f"colour bar above: 0 (bottom, dark blue) to {high:.3g} (top, yellow)",
        f"{count} positions shown; unreachable: hidden or grey",
    ]
    if stride > 1:
        lines.append(f"grid thinned: one coordinate in {stride} per axis")
    return "\n".join(lines)


def _add_legend(
    scene: Any, posemap: PoseMap, value: str, high: float, stride: int, count: int
) -> None:
    """A vertical colour bar left of the shoulder with its ends labelled, the legend below."""
    arm = posemap.arm
    reach = arm.outer_reach
    right = np.cross(-CAMERA_OFFSET, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    base = arm.shoulder - 2.0 * reach * right - np.array([0.0, 0.0, 0.6 * reach])
    heights = np.linspace(0.0, reach, BAR_SWATCHES)
    bar = base + heights[:, None] * np.array([0.0, 0.0, 1.0])
    levels = np.linspace(0.0, high, BAR_SWATCHES)
    scene.add_point_cloud(
        "/srsik_map/legend/bar",
        bar.astype(np.float32),
        colors_of(levels, np.ones(BAR_SWATCHES, dtype=bool), high),
        point_size=reach / BAR_SWATCHES,
        point_shape="square",
        precision="float32",
        point_shading="flat",
    )
    scene.add_label("/srsik_map/legend/low", "0", position=bar[0], anchor="center-left")
    scene.add_label("/srsik_map/legend/high", f"{high:.3g}", position=bar[-1], anchor="center-left")
    text = legend_text(value, high, stride, count, len(posemap.grid.rotations))  # type: ignore[union-attr]
    scene.add_label(
        "/srsik_map/legend/text",
        text,
        position=bar[0] - [0.0, 0.0, 0.12 * reach],
        anchor="top-left",
    )


def export_map_html(
    posemap: PoseMap,
    path: str | Path,
    *,
    value: str = "reachability",
    q: ArrayLike | None = None,
    unreachable: bool = False,
    cutaway: bool = True,
    max_points: int = MAX_POINTS,
) -> Path:
    """Write the scene of :func:`map_scene` as one self-contained HTML file at ``path``
    (viser's client with the scene inlined, as :func:`srsik.viewer.export_html`; no network);
    returns the path. Viser compresses the scene (zstd): a grid's positions and colours cost
    little beside the client's 0.8 MB (``docs/maps.md`` section 7 has measured sizes).

    Raises:
        InvalidParameterError: a bad ``path`` (a directory, or in a missing one) or any
            argument :func:`map_scene` refuses.
    """
    path = page_path(path)

    def record(server: Any) -> Any:
        map_scene(
            server,
            posemap,
            value=value,
            q=q,
            unreachable=unreachable,
            cutaway=cutaway,
            max_points=max_points,
        )
        return server.get_scene_serializer()

    return write_page(path, record)
