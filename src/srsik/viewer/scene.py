"""The arm as capsules: link segments between the joint origins, world frame, metres.

An :class:`srsik.SRSArm` keeps the kinematics of an import (lengths, signs, offsets, limits,
base and tip frames), not the meshes of a URDF, so without a
:class:`~srsik.viewer.meshes.UrdfGeometry` the viewer draws every arm the same way:
one capsule per link between consecutive origins of :func:`arm_points` (base, shoulder,
elbow, wrist centre, flange, TCP) and a sphere at each of the three spherical or revolute
joint groups (shoulder, elbow, wrist). Pure numpy: no viewer library is needed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidParameterError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import rot_y, rot_z

#: Link names in order from the base, each the segment between two :func:`arm_points`.
LINKS = (
    ("base", "base", "shoulder"),
    ("upper_arm", "shoulder", "elbow"),
    ("forearm", "elbow", "wrist"),
    ("hand", "wrist", "flange"),
    ("tool", "flange", "tcp"),
)
#: The joint groups drawn as spheres: S (joints 1-3), R (joint 4), S (joints 5-7).
JOINTS = ("shoulder", "elbow", "wrist")


@dataclass(frozen=True)
class Capsule:
    """A link: the segment ``start`` -> ``end`` ((3,) each, world, m) swept by a ball of
    ``radius`` (m)."""

    name: str
    start: np.ndarray
    end: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """|end - start|, m."""
        return float(np.linalg.norm(self.end - self.start))


def link_radius(arm: SRSArm) -> float:
    """The default capsule radius of ``arm``, m: 6 % of the outer reach d_se + d_ew."""
    check_arm(arm)
    return 0.06 * arm.outer_reach


def arm_points(arm: SRSArm, q: ArrayLike) -> dict[str, np.ndarray]:
    """The origins the links join, (3,) each, world frame, m, for the robot's joint angles
    ``q`` ((7,), rad): ``base`` (the base frame's origin), ``shoulder``, ``elbow``, ``wrist``
    (the wrist centre), ``flange`` and ``tcp`` (the TCP, the flange without a tool)."""
    check_arm(arm)
    q = as_vector(q, "q", (7,))
    base = np.zeros(3) if arm.base_pose is None else np.array(arm.base_pose)[:3, 3]
    return {
        "base": base,
        "shoulder": arm.shoulder,
        "elbow": arm.elbow(q),
        "wrist": arm.wrist_center(q),
        "flange": arm.flange_pose(q)[:3, 3],
        "tcp": arm.fk(q)[:3, 3],
    }


def arm_capsules(arm: SRSArm, q: ArrayLike, radius: float | None = None) -> tuple[Capsule, ...]:
    """The links of ``arm`` at ``q`` ((7,), rad) as capsules of ``radius`` (m; default
    :func:`link_radius`), in the order of :data:`LINKS`. A link of zero length (no base
    offset d_bs, no tool) is left out; the hand and the tool are drawn thinner (0.6 and
    0.3 of the radius)."""
    points = arm_points(arm, q)
    radius = (
        link_radius(arm) if radius is None else check_real(radius, "radius", minimum=0.0, unit=" m")
    )
    widths = {"hand": 0.6, "tool": 0.3}
    capsules = []
    for name, start, end in LINKS:
        if np.linalg.norm(points[end] - points[start]) > 1e-9:
            width = radius * widths.get(name, 1.0)
            capsules.append(Capsule(name, points[start], points[end], width))
    return tuple(capsules)


def joint_frames(arm: SRSArm, q: ArrayLike) -> np.ndarray:
    """World rotations (7, 3, 3) of the frames after joints 1..7 at the robot's angles ``q``
    ((7,), rad): joint i + 1 turns about the z (odd joints) or y (even joints) column of
    frame i, the base frame for joint 1."""
    check_arm(arm)
    model = arm.to_model(as_vector(q, "q", (7,)))
    base = np.eye(3) if arm.base_pose is None else np.array(arm.base_pose)[:3, :3]
    frames = np.empty((7, 3, 3))
    rotation = base
    for i, angle in enumerate(model.tolist()):
        rotation = rotation @ (rot_z(angle) if i % 2 == 0 else rot_y(angle))
        frames[i] = rotation
    return frames


def branch_fins(arm: SRSArm, q: ArrayLike, length: float | None = None) -> np.ndarray:
    """(3, 2, 3) short segments, world, m, from the shoulder, elbow and wrist centres along
    the x axes of the frames after joints 2, 4 and 6. The eight IK branches of one pose and arm
    angle put every link on the same segment (the arm angle fixes the elbow) and differ in
    these frames only: a shoulder, elbow or wrist flip turns its fin half a turn."""
    points = arm_points(arm, q)
    frames = joint_frames(arm, q)
    length = 0.15 * arm.outer_reach if length is None else length
    starts = [points["shoulder"], points["elbow"], points["wrist"]]
    return np.array(
        [
            [start, start + length * frames[k][:, 0]]
            for start, k in zip(starts, (1, 3, 5), strict=True)
        ]
    )


def segment_pose(start: ArrayLike, end: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(wxyz (4,), position (3,)): the frame at ``start`` ((3,), m) whose +z points to ``end``,
    the shortest rotation from the world z axis. A zero-length segment keeps the identity."""
    start = np.asarray(start, dtype=float)
    direction = np.asarray(end, dtype=float) - start
    length = float(np.linalg.norm(direction))
    if length == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0]), start
    d = direction / length
    if d[2] < -1.0 + 1e-12:  # pointing down: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0]), start
    quaternion = np.array([1.0 + d[2], -d[1], d[0], 0.0])
    return quaternion / np.linalg.norm(quaternion), start


def rotate(wxyz: np.ndarray, vector: ArrayLike) -> np.ndarray:
    """The vector ((3,)) turned by the unit quaternion ``wxyz`` ((4,))."""
    w, axis = wxyz[0], np.asarray(wxyz[1:])
    v = np.asarray(vector, dtype=float)
    return v + 2.0 * np.cross(axis, np.cross(axis, v) + w * v)


def capsule_mesh(
    length: float, radius: float, segments: int = 16, rings: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """A closed capsule mesh along +z from 0 to ``length`` (m) of ``radius`` (m): vertices
    (V, 3) float32 and triangles (F, 3) uint32, counter-clockwise seen from outside.
    ``segments`` around, ``rings`` per hemisphere from its pole to the cylinder."""
    length = check_real(length, "length", minimum=0.0, allow_minimum=True, unit=" m")
    radius = check_real(radius, "radius", minimum=0.0, unit=" m")
    # Profile (r, z) from the bottom pole to the top pole, without the poles themselves.
    steps = [(math.pi / 2) * (i / rings) for i in range(1, rings + 1)]
    profile = [(radius * math.sin(a), -radius * math.cos(a)) for a in steps]
    profile += [(radius * math.cos(a), length + radius * math.sin(a)) for a in steps[:-1]]
    profile.insert(rings, (radius, length))  # the top rim of the cylinder
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False).tolist()
    vertices = [(0.0, 0.0, -radius)]
    vertices += [(r * math.cos(phi), r * math.sin(phi), z) for r, z in profile for phi in angles]
    vertices.append((0.0, 0.0, length + radius))
    top = len(vertices) - 1
    ring = [[1 + j * segments + k for k in range(segments)] for j in range(len(profile))]
    faces = []
    for k in range(segments):
        faces.append((0, ring[0][(k + 1) % segments], ring[0][k]))
        faces.append((top, ring[-1][k], ring[-1][(k + 1) % segments]))
        for j in range(len(profile) - 1):
            a, b = ring[j][k], ring[j][(k + 1) % segments]
            c, d = ring[j + 1][k], ring[j + 1][(k + 1) % segments]
            faces += [(a, b, d), (a, d, c)]
    return np.array(vertices, dtype=np.float32), np.array(faces, dtype=np.uint32)


def wxyz_from_matrix(rotation: ArrayLike) -> np.ndarray:
    """The unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (3, 3) (Shepperd's
    method: the largest of the four squared components is taken first)."""
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    squares = [1.0 + trace, 1.0 + m[0, 0] - m[1, 1] - m[2, 2]]
    squares += [1.0 - m[0, 0] + m[1, 1] - m[2, 2], 1.0 - m[0, 0] - m[1, 1] + m[2, 2]]
    k = int(np.argmax(squares))
    big = 0.5 * math.sqrt(max(squares[k], 0.0))
    rest = 0.25 / big
    pairs = (
        m[2, 1] - m[1, 2],
        m[0, 2] - m[2, 0],
        m[1, 0] - m[0, 1],
        m[0, 1] + m[1, 0],
        m[0, 2] + m[2, 0],
        m[1, 2] + m[2, 1],
    )
    rows = (
        (big, pairs[0] * rest, pairs[1] * rest, pairs[2] * rest),
        (pairs[0] * rest, big, pairs[3] * rest, pairs[4] * rest),
        (pairs[1] * rest, pairs[3] * rest, big, pairs[5] * rest),
        (pairs[2] * rest, pairs[4] * rest, pairs[5] * rest, big),
    )
    quaternion = np.array(rows[k])
    return quaternion if quaternion[0] >= 0.0 else -quaternion


def matrix_from_wxyz(wxyz: ArrayLike) -> np.ndarray:
    """The rotation matrix (3, 3) of a quaternion (w, x, y, z), normalised first."""
    q = np.asarray(wxyz, dtype=float)
    norm = float(np.linalg.norm(q))
    if not norm > 0.0 or not math.isfinite(norm):
        raise InvalidParameterError("wxyz", q.tolist(), "must be a finite non-zero quaternion")
    w, x, y, z = q / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
