"""Import an S-R-S arm from a URDF (``srsik.from_urdf``), with a check that it is one, and
export one (``to_urdf``).

The URDF is parsed by yourdfpy (optional extra ``urdf``). The chain from ``base_link`` to
``tip_link`` must hold exactly seven revolute (or continuous) joints, and fixed joints anywhere.
At the robot's zero configuration the joint axes are lines in the base link's frame, and the
chain is S-R-S when

* the three shoulder axes meet in one point S, and the three wrist axes in one point W;
* consecutive shoulder axes (1-2, 2-3) and wrist axes (5-6, 6-7) are perpendicular;
* the elbow axis 4 is perpendicular to the forearm E-W and meets the upper arm and the
  forearm at the same point E (no offset along the elbow axis); E is the foot of S on axis 4,
  so the upper arm is perpendicular to it by construction;
* axes 3 and 5 lie along the upper arm and the forearm, axis 7 along the tool direction;
* the tip lies on the last joint axis, away from the wrist centre.

Each condition is measured (metres or radians; "meet in one point" as the largest distance
between two of the axis lines) and compared with ``tolerance``; a failure names the condition
and its size. The model's lengths, the joint signs and offsets, the base pose and the tip
rotation are then derived one joint at a time (docs/derivation.md, section 14), and the result
is checked against the URDF at zero (tip pose and all joint axes).

:func:`to_urdf` goes the other way: a URDF without meshes or inertia of an :class:`SRSArm`,
whose joint angles are the arm's (robot convention) and whose tip frame is the srsik flange, so
other kinematics libraries (Pinocchio, Drake, ...) can be run on the very same arm.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from srsik._validation import check_arm, check_real
from srsik.arm import SRSArm
from srsik.exceptions import InvalidParameterError, SrsikError
from srsik.rotations import rot_y, rot_z


class NotSRSError(SrsikError, ValueError):
    """The URDF chain is not an S-R-S arm (within the tolerance).

    Attributes:
        condition: What failed, e.g. "shoulder axes meet in one point".
        measured: How far from it the chain is (m or rad).
        tolerance: The tolerance it was compared with.
    """

    def __init__(self, condition: str, measured: float, tolerance: float, unit: str) -> None:
        self._arguments = (condition, measured, tolerance, unit)
        self.condition, self.measured, self.tolerance = condition, measured, tolerance
        super().__init__(
            f"not an S-R-S chain: {condition} fails by {measured:.3g} {unit} "
            f"(tolerance {tolerance:.3g}); pass a larger tolerance= to accept it as an "
            "idealised S-R-S arm"
        )


@dataclass(frozen=True)
class _Joint:
    name: str
    axis: np.ndarray  # unit, base-link frame, at the zero configuration
    point: np.ndarray  # a point on the axis, base-link frame
    lower: float | None
    upper: float | None
    velocity: float | None


def _load(source: str | Path):
    try:
        import yourdfpy
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise ImportError("from_urdf needs yourdfpy: pip install 'srsik[urdf]'") from error
    text = str(source)
    handle: io.StringIO | str = io.StringIO(text) if "<robot" in text else str(Path(source))
    return yourdfpy.URDF.load(
        handle,
        build_scene_graph=False,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )


def _chain(robot, base_link: str, tip_link: str) -> tuple[list[_Joint], np.ndarray]:
    """Revolute joints from base to tip (zero configuration) and the tip pose, base frame."""
    by_child = {joint.child: joint for joint in robot.joints}
    links = {link.name for link in robot.links}
    for name, link in (("base_link", base_link), ("tip_link", tip_link)):
        if link not in links:
            raise InvalidParameterError(name, link, f"not a link of the URDF ({sorted(links)})")
    path = []
    link = tip_link
    while link != base_link:
        if link not in by_child:
            raise InvalidParameterError(
                "tip_link", tip_link, f"no chain of joints from {base_link!r} to it"
            )
        path.append(by_child[link])
        link = by_child[link].parent
    pose = np.eye(4)
    joints = []
    for joint in reversed(path):
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        pose = pose @ origin
        if joint.type in ("revolute", "continuous"):
            axis = pose[:3, :3] @ np.asarray(joint.axis, dtype=float)
            limit = joint.limit
            bounded = joint.type == "revolute" and limit is not None
            joints.append(
                _Joint(
                    name=joint.name,
                    axis=axis / np.linalg.norm(axis),
                    point=pose[:3, 3].copy(),
                    lower=float(limit.lower) if bounded and limit.lower is not None else None,
                    upper=float(limit.upper) if bounded and limit.upper is not None else None,
                    velocity=float(limit.velocity)
                    if limit is not None and limit.velocity is not None
                    else None,
                )
            )
        elif joint.type != "fixed":
            raise InvalidParameterError(
                "urdf", joint.name, f"joint type {joint.type!r} is not revolute or fixed"
            )
    if len(joints) != 7:
        raise InvalidParameterError(
            "tip_link",
            tip_link,
            f"the chain from {base_link!r} holds {len(joints)} revolute joints; an S-R-S arm has 7",
        )
    return joints, pose


def _common_point(joints: list[_Joint]) -> tuple[np.ndarray, float]:
    """Least-squares meeting point of the joints' axis lines, and how far the lines are from
    meeting: the largest distance between two of them."""
    system = np.zeros((3, 3))
    right = np.zeros(3)
    for joint in joints:
        projector = np.eye(3) - np.outer(joint.axis, joint.axis)
        system += projector
        right += projector @ joint.point
    point = np.linalg.lstsq(system, right, rcond=None)[0]
    miss = max(_line_distance(a, b) for i, a in enumerate(joints) for b in joints[i + 1 :])
    return point, miss


def _line_distance(a: _Joint, b: _Joint) -> float:
    """Distance between two axis lines (0 where they meet)."""
    normal = np.cross(a.axis, b.axis)
    size = float(np.linalg.norm(normal))
    if size < 1e-12:  # parallel lines
        return _distance_to_line(b.point, a)
    return abs(float((b.point - a.point) @ normal)) / size


def _distance_to_line(point: np.ndarray, joint: _Joint) -> float:
    relative = point - joint.point
    return float(np.linalg.norm(relative - (relative @ joint.axis) * joint.axis))


def _foot(point: np.ndarray, joint: _Joint) -> np.ndarray:
    """The point of the joint's axis line nearest to ``point``."""
    return joint.point + ((point - joint.point) @ joint.axis) * joint.axis


def _angle_from_perpendicular(a: np.ndarray, b: np.ndarray) -> float:
    return abs(math.asin(max(-1.0, min(1.0, float(a @ b)))))


def _angle_from_parallel(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, abs(float(a @ b)))))


def _split(vector_in_frame: np.ndarray) -> tuple[float, float]:
    """(offset, sign) for an axis (-sin o, cos o, 0) * sign in a z-y-z frame: |offset| <= pi/2."""
    angle = math.atan2(-vector_in_frame[0], vector_in_frame[1])
    if abs(angle) <= math.pi / 2:
        return angle, 1.0
    return angle - math.copysign(math.pi, angle), -1.0


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in matrix)


def from_urdf(
    source: str | Path,
    base_link: str,
    tip_link: str,
    *,
    tolerance: float = 1e-6,
    name: str | None = None,
) -> SRSArm:
    """An :class:`SRSArm` equivalent to the URDF chain ``base_link`` -> ``tip_link``.

    The returned arm takes the URDF's joint angles (its joint order, signs and zero) and gives
    world = base-link-frame results; the joint limits are the URDF's.

    Args:
        source: A URDF file path, or the URDF XML text.
        base_link, tip_link: The chain's first and last links; the tip is the flange frame.
        tolerance: How far (m, or rad for angles) the chain may miss each S-R-S condition. With
            a larger value a nearly S-R-S chain is accepted as the idealised arm.
        name: Label of the arm (default: the URDF's robot name).

    Raises:
        NotSRSError: a condition fails by more than ``tolerance`` (the message says which and by
            how much).
        InvalidParameterError: unknown links, no chain between them, or a prismatic joint.
    """
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise InvalidParameterError("tolerance", tolerance, "must be finite and > 0")
    robot = _load(source).robot
    joints, tip_pose = _chain(robot, base_link, tip_link)
    shoulder_joints, elbow, wrist_joints = joints[:3], joints[3], joints[4:]

    def require(condition: str, measured: float, unit: str = "m") -> None:
        if measured > tolerance:
            raise NotSRSError(condition, measured, tolerance, unit)

    shoulder, miss = _common_point(shoulder_joints)
    require("shoulder axes 1-3 meet in one point", miss)
    wrist, miss = _common_point(wrist_joints)
    require("wrist axes 5-7 meet in one point", miss)
    for first, second, label in (
        (0, 1, "1 and 2"),
        (1, 2, "2 and 3"),
        (4, 5, "5 and 6"),
        (5, 6, "6 and 7"),
    ):
        require(
            f"joint axes {label} are perpendicular",
            _angle_from_perpendicular(joints[first].axis, joints[second].axis),
            "rad",
        )
    elbow_point = _foot(shoulder, elbow)
    require(
        "the elbow axis meets the upper arm and the forearm at one point",
        float(np.linalg.norm(_foot(wrist, elbow) - elbow_point)),
    )
    d_se = float(np.linalg.norm(elbow_point - shoulder))
    d_ew = float(np.linalg.norm(wrist - elbow_point))
    for label, length in (("shoulder-elbow", d_se), ("elbow-wrist", d_ew)):
        if length <= tolerance:
            raise NotSRSError(f"a non-zero {label} length", length, tolerance, "m")
    upper_arm = (elbow_point - shoulder) / d_se
    forearm = (wrist - elbow_point) / d_ew
    tip = tip_pose[:3, 3]
    d_wf = float(np.linalg.norm(tip - wrist))
    if d_wf <= tolerance:
        raise InvalidParameterError(
            "tip_link",
            tip_link,
            "the tip is at the wrist centre (d_wf = 0), which the model does not support; "
            "choose a tip link away from it along the last axis",
        )
    tool = (tip - wrist) / d_wf
    require("the tip lies on the last joint axis", _distance_to_line(tip, joints[6]))

    # ---- model base frame: z along axis 1 towards the shoulder, origin on axis 1 ----------
    axis_1 = joints[0].axis
    origin = _foot(np.zeros(3), joints[0])  # the base-link origin's foot on axis 1
    height = float((shoulder - origin) @ axis_1)  # S lies on axis 1 (within the tolerance)
    z_axis = axis_1 if height >= 0.0 else -axis_1
    d_bs = abs(height)
    if d_bs <= tolerance:
        d_bs, origin = 0.0, shoulder
    y_axis = joints[1].axis - (joints[1].axis @ z_axis) * z_axis
    y_axis /= np.linalg.norm(y_axis)
    frame = np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis])  # base-link <- model
    signs = [float(np.sign(axis_1 @ z_axis)), 1.0]
    offsets = [0.0]

    # ---- each model joint in turn (q = signs * theta + offsets) -----------------------------
    # The shoulder and the wrist are the same z-y-z pattern: bend about y into the arm segment
    # (an offset), the joint along the segment (a sign), the next y-axis joint (offset, sign).
    rotation = frame  # R1 (o1 = 0) in the base-link frame
    for segment, along, across, label, y_axis_name, along_name in (
        (upper_arm, joints[2], joints[3], "upper arm", "axis 2", "axis 3"),
        (forearm, joints[4], joints[5], "forearm", "the elbow axis", "axis 5"),
    ):
        local = rotation.T @ segment
        require(f"the {label} is perpendicular to {y_axis_name}", abs(local[1]), "rad")
        offsets.append(math.atan2(local[0], local[2]))
        rotation = rotation @ rot_y(offsets[-1])
        require(
            f"{along_name} lies along the {label}", _angle_from_parallel(along.axis, segment), "rad"
        )
        signs.append(float(np.sign(along.axis @ segment)))
        offset, sign = _split(rotation.T @ across.axis)
        offsets.append(offset)
        signs.append(sign)
        rotation = rotation @ rot_z(offset)  # R123, then R12345
    local = rotation.T @ tool
    require("the tool direction is perpendicular to axis 6", abs(local[1]), "rad")
    offsets.append(math.atan2(local[0], local[2]))
    rotation = rotation @ rot_y(offsets[5])  # R123456
    require(
        "axis 7 lies along the tool direction", _angle_from_parallel(joints[6].axis, tool), "rad"
    )
    signs.append(float(np.sign(joints[6].axis @ tool)))
    offsets.append(0.0)  # the flange's turn about axis 7 goes into the tip rotation

    base_pose = np.eye(4)
    base_pose[:3, :3], base_pose[:3, 3] = frame, origin
    tip_rotation = rotation.T @ tip_pose[:3, :3]
    # Per joint: a joint without limits (continuous, or no <limit>) gets +-inf / inf.
    limits = None
    if any(j.lower is not None or j.upper is not None for j in joints):
        limits = tuple(
            (
                -math.inf if j.lower is None else j.lower,
                math.inf if j.upper is None else j.upper,
            )
            for j in joints
        )
    velocity_limits = None
    if any(j.velocity for j in joints):
        velocity_limits = tuple(j.velocity if j.velocity else math.inf for j in joints)

    arm = SRSArm(
        d_bs=d_bs,
        d_se=d_se,
        d_ew=d_ew,
        d_wf=d_wf,
        joint_signs=tuple(int(s) for s in signs),
        joint_offsets=tuple(offsets),
        position_limits=limits,
        velocity_limits=velocity_limits,
        base_pose=None if np.allclose(base_pose, np.eye(4), atol=1e-15) else _rows(base_pose),
        tip_rotation=None
        if np.allclose(tip_rotation, np.eye(3), atol=1e-15)
        else _rows(tip_rotation),
        name=name or robot.name,
    )
    _check_against_urdf(arm, joints, tip_pose, tolerance)
    return arm


def _check_against_urdf(
    arm: SRSArm, joints: list[_Joint], tip_pose: np.ndarray, tolerance: float
) -> None:
    """The derived arm must reproduce the URDF's tip pose at zero and its joint axes."""
    zero = arm.fk(np.zeros(7))
    reach = arm.d_bs + arm.d_se + arm.d_ew + arm.d_wf
    error = float(np.linalg.norm(zero[:3, 3] - tip_pose[:3, 3]))
    if error > 10 * tolerance + 1e-12 * reach:
        raise NotSRSError("the derived model reproduces the tip position", error, tolerance, "m")
    angle = float(np.linalg.norm(zero[:3, :3].T @ tip_pose[:3, :3] - np.eye(3)))
    if angle > 10 * tolerance + 1e-12:
        raise NotSRSError(
            "the derived model reproduces the tip orientation", angle, tolerance, "rad"
        )
    axes = arm.jacobian(np.zeros(7))[3:]
    for i, joint in enumerate(joints):
        if float(np.linalg.norm(axes[:, i] - joint.axis)) > 10 * tolerance + 1e-12:
            raise NotSRSError(
                f"the derived model reproduces the axis of joint {i + 1}",
                float(np.linalg.norm(axes[:, i] - joint.axis)),
                tolerance,
                "rad",
            )


# ------------------------------------------------------------------------------ export
@dataclass(frozen=True)
class _ExportedJoint:
    """One joint of an exported chain. The joint frame sits at ``translation`` (metres) in the
    parent link's frame, turned by ``rotation`` (parent <- joint, (3, 3)); the child link's
    frame is the joint frame turned by the joint angle about ``axis`` (joint frame, unit)."""

    name: str
    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: np.ndarray
    axis: tuple[float, float, float] | None = None  # None: a fixed joint
    lower: float = -math.inf  # position limits, rad (robot convention)
    upper: float = math.inf
    velocity: float = math.inf  # rad/s


def _export_joints(
    arm: SRSArm, base_link: str = "base_link", tip_link: str = "flange"
) -> list[_ExportedJoint]:
    """The arm as a chain of frames: a fixed joint ``base_link`` -> ``link0`` (the base pose),
    the revolute joints ``joint1`` ... ``joint7`` (links ``link1`` ... ``link7`` are the model
    frames 1-7) and a fixed joint ``link7`` -> ``tip_link`` (d_wf along z, the tip rotation).

    The model angle is q = sign * theta + offset: the offset turns the joint frame about the
    model axis, and the joint turns about sign * model axis by the robot angle theta.
    """
    base = np.eye(4) if arm.base_pose is None else np.array(arm.base_pose)
    tip = np.eye(3) if arm.tip_rotation is None else np.array(arm.tip_rotation)
    lower = arm.lower_limits if arm.lower_limits is not None else np.full(7, -math.inf)
    upper = arm.upper_limits if arm.upper_limits is not None else np.full(7, math.inf)
    rates = arm.max_joint_rates if arm.max_joint_rates is not None else np.full(7, math.inf)
    # Origins of joints 1-7 along the parent's z: shoulder (1-3), elbow (4), wrist centre (5-7).
    heights = (arm.d_bs, 0.0, 0.0, arm.d_se, arm.d_ew, 0.0, 0.0)
    joints = [
        _ExportedJoint(
            "base_joint", base_link, "link0", (base[0, 3], base[1, 3], base[2, 3]), base[:3, :3]
        )
    ]
    for i in range(7):
        about_z = i % 2 == 0  # joints 1, 3, 5, 7 turn about z, 2, 4, 6 about y
        offset, sign = arm.joint_offsets[i], float(arm.joint_signs[i])
        joints.append(
            _ExportedJoint(
                name=f"joint{i + 1}",
                parent=f"link{i}",
                child=f"link{i + 1}",
                translation=(0.0, 0.0, float(heights[i])),
                rotation=rot_z(offset) if about_z else rot_y(offset),
                axis=(0.0, 0.0, sign) if about_z else (0.0, sign, 0.0),
                lower=float(lower[i]),
                upper=float(upper[i]),
                velocity=float(rates[i]),
            )
        )
    joints.append(_ExportedJoint("flange_joint", "link7", tip_link, (0.0, 0.0, arm.d_wf), tip))
    return joints


def _rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation, radians.

    Yaw comes from the first column; roll and pitch from the rotation with the yaw removed,
    whose entries stay of order one, so the angles reproduce the rotation to round-off also
    near pitch = +-pi/2, where roll and yaw are not separately defined.
    """
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    rest = rot_z(-yaw) @ rotation  # = Ry(pitch) Rx(roll)
    pitch = math.atan2(-rest[2, 0], rest[0, 0])
    roll = math.atan2(-rest[1, 2], rest[1, 1])
    return roll, pitch, yaw


def _numbers(values) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)  # + 0.0: no "-0.0"


def to_urdf(
    arm: SRSArm,
    *,
    name: str | None = None,
    base_link: str = "base_link",
    tip_link: str = "flange",
    unlimited_range: float | None = None,
) -> str:
    """A URDF (XML text; no meshes, no inertia) of ``arm``: its kinematics and limits.

    The URDF's joints ``joint1`` ... ``joint7`` take the arm's joint angles (its robot
    convention: joint signs and offsets included) and the chain ``base_link`` -> ``tip_link``
    reproduces the arm: the pose of ``tip_link`` in the ``base_link`` frame is ``arm.fk(q)``
    (the base pose is the fixed joint ``base_joint``, the tip rotation ``flange_joint``), and
    its Jacobian (about the flange origin, in the base-link frame) ``arm.jacobian(q)``.
    ``from_urdf(to_urdf(arm), base_link, tip_link)`` gives an equivalent arm.

    Position limits become the joints' ``lower``/``upper`` and velocity limits their
    ``velocity`` (0: none, as read back by :func:`from_urdf`); ``effort`` is written as 0
    (unknown). A joint without position limits becomes a ``continuous`` joint, unless
    ``unlimited_range`` is given.

    Args:
        arm: The arm to export.
        name: The robot name (default: ``arm.name``).
        base_link, tip_link: Names of the world (base-link) link and of the flange link.
        unlimited_range: If given, joints without position limits are written as revolute
            joints with limits +-unlimited_range (rad), for tools that give a continuous joint
            two coordinates (Pinocchio's cos/sin); a one-sided limit needs it.

    Raises:
        InvalidParameterError: ``arm`` not an SRSArm, a name or link name that is not a
            non-empty str (or links that clash with each other or with ``link0`` ...
            ``link7``), a bad ``unlimited_range``, or a joint with a one-sided limit and no
            ``unlimited_range``.
    """
    check_arm(arm)
    if name is not None and not (isinstance(name, str) and name):
        raise InvalidParameterError("name", name, "must be a non-empty str or None")
    internal = {f"link{i}" for i in range(8)}
    for parameter, link in (("base_link", base_link), ("tip_link", tip_link)):
        if not (isinstance(link, str) and link):
            raise InvalidParameterError(parameter, link, "must be a non-empty str")
        if link in internal:
            raise InvalidParameterError(parameter, link, "clashes with the links link0 ... link7")
    if base_link == tip_link:
        raise InvalidParameterError("tip_link", tip_link, "must differ from base_link")
    if unlimited_range is not None:
        unlimited_range = check_real(unlimited_range, "unlimited_range", minimum=0.0)
    joints = _export_joints(arm, base_link, tip_link)
    links = [base_link] + [joint.child for joint in joints]
    lines = [
        '<?xml version="1.0"?>',
        f"<robot name={quoteattr(name or arm.name)}>",
        "  <!-- Written by srsik.urdf.to_urdf: kinematics and limits only (no meshes, no inertia).",
        f"       {escape(tip_link)} is the srsik flange frame. effort: unknown (0); velocity 0:",
        "       no velocity limit. -->",
    ]
    lines += [f"  <link name={quoteattr(link)}/>" for link in links]
    for joint in joints:
        kind, limit = "fixed", None
        if joint.axis is not None:
            lower, upper = joint.lower, joint.upper
            finite = math.isfinite(lower), math.isfinite(upper)
            kind = "revolute"
            if not any(finite) and unlimited_range is None:
                kind = "continuous"
            elif not all(finite):
                if unlimited_range is None:
                    raise InvalidParameterError(
                        "unlimited_range",
                        unlimited_range,
                        f"{joint.name} has a one-sided position limit ({lower}, {upper}); "
                        "give unlimited_range to bound its other side",
                    )
                lower = lower if finite[0] else -float(unlimited_range)
                upper = upper if finite[1] else float(unlimited_range)
                if lower >= upper:
                    raise InvalidParameterError(
                        "unlimited_range",
                        unlimited_range,
                        f"must reach past {joint.name}'s one-sided limit "
                        f"({lower if finite[0] else upper:g} rad)",
                    )
            velocity = joint.velocity if math.isfinite(joint.velocity) else 0.0
            bounds = "" if kind == "continuous" else f'lower="{lower!r}" upper="{upper!r}" '
            limit = f'<limit {bounds}effort="0" velocity="{velocity!r}"/>'
        lines.append(f"  <joint name={quoteattr(joint.name)} type={quoteattr(kind)}>")
        lines.append(
            f"    <parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>"
        )
        lines.append(
            f'    <origin xyz="{_numbers(joint.translation)}" '
            f'rpy="{_numbers(_rpy(joint.rotation))}"/>'
        )
        if joint.axis is not None:
            lines.append(f'    <axis xyz="{_numbers(joint.axis)}"/>')
        if limit is not None:
            lines.append(f"    {limit}")
        lines.append("  </joint>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
