"""Import an S-R-S arm from a URDF (``srsik.from_urdf``), with a check that it is one, and
export one (``to_urdf``).

The URDF is parsed by yourdfpy (optional extra ``urdf``). The chain from ``base_link`` to
``tip_link`` must hold exactly seven revolute (or continuous) joints, and fixed joints anywhere;
the links must form a tree (a link that is the child of two joints, or a loop of joints, is
refused), and no joint of the chain may mimic another. At the robot's zero configuration the
joint axes are lines in the base link's frame, and the chain is S-R-S when

* the three shoulder axes meet in one point S, and the three wrist axes in one point W;
* consecutive shoulder axes (1-2, 2-3) and wrist axes (5-6, 6-7) are perpendicular;
* the elbow axis 4 is perpendicular to the forearm E-W and meets the upper arm and the
  forearm at the same point E (no offset along the elbow axis); E is the foot of S on axis 4,
  so the upper arm is perpendicular to it by construction;
* axes 3 and 5 lie along the upper arm and the forearm, axis 7 along the tool direction;
* the flange lies on the last joint axis, away from the wrist centre: the tip itself, or, for
  a tip off that axis (an offset tool), the tip's foot on it, with the tip as the arm's tool
  (``SRSArm.tool_pose``, a pure offset in the tip's frame; :class:`ToolOffsetWarning` says so).

Each condition is measured (metres or radians; "meet in one point" as the largest distance
between two of the axis lines) and compared with ``length_tolerance`` (m) or
``angle_tolerance`` (rad); a failure names the condition and its size. The model's lengths, the
joint signs and offsets, the base pose and the tip rotation are then derived one joint at a time
(docs/derivation.md, section 14), and the result is checked against the URDF at zero (tip pose
and all joint axes). Where a condition holds only within the tolerances, the arm is an
idealisation: its flange is compared with the description's own chain (the product of the
joints' screw motions, exact for any serial chain) over sampled joint angles within the joint
ranges, and an :class:`~srsik.exceptions.IdealisationWarning` reports the largest differences.
The same checks and derivation serve :func:`srsik.from_mjcf`.

:func:`to_urdf` goes the other way: a URDF without meshes or inertia of an :class:`SRSArm`,
whose joint angles are the arm's (robot convention) and whose tip frame is the srsik flange, so
other kinematics libraries (Pinocchio, Drake, ...) can be run on the very same arm.
"""

from __future__ import annotations

import io
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.etree import ElementTree
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from srsik._validation import check_real
from srsik.exceptions import (
    IdealisationWarning,
    InvalidParameterError,
    NotSRSError,
    PlaceholderVelocityWarning,
    RobotDescriptionError,
    ToolOffsetWarning,
)
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import rot_y, rot_z

#: Default tolerances. 1e-4 rad accepts pi/2 written as 1.5708 (3.7e-6 rad off), and 1e-5 m
#: the axis misses that follows from it over links of up to a metre or two (0.75 um on the
#: iiwa); both are far below what these arms repeat to (~0.1 mm).
LENGTH_TOLERANCE = 1e-5
ANGLE_TOLERANCE = 1e-4
#: Joint rates above this (rad/s, 360 deg/s) are taken for placeholders: no joint of a 7-DOF
#: arm of this class is that fast (KUKA LBR 1.3-3.1, Franka 2.2-2.6, Kinova Gen3 1.2-1.4 rad/s).
PLACEHOLDER_RATE = 2.0 * math.pi
#: Idealisations whose flange differs from the description by less than this (m and rad) are
#: round-off, not reported.
_REPORTED_ERROR = 1e-9
_SAMPLES = 256


@dataclass(frozen=True)
class _Joint:
    name: str
    axis: np.ndarray  # unit, base-link frame, at the zero configuration
    point: np.ndarray  # a point on the axis, base-link frame
    lower: float | None
    upper: float | None
    velocity: float | None


def _is_xml_text(text: str) -> bool:
    return text.lstrip("\ufeff \t\r\n").startswith("<")


def _read_source(source: object, kind: str) -> tuple[bytes, str]:
    """The bytes of a description given as a file path or as its XML text, and a label for
    messages. A string that starts with ``<`` is XML text; anything else is a path."""
    if isinstance(source, str) and _is_xml_text(source):
        return source.encode("utf-8"), f"the {kind} text"
    if not isinstance(source, (str, Path)) or isinstance(source, bool):
        raise RobotDescriptionError(
            "source",
            type(source).__name__,
            f"must be a {kind} file path or the {kind} XML text",
        )
    path = Path(source)
    if not path.is_file():
        raise RobotDescriptionError("source", str(path), f"no such {kind} file")
    try:
        return path.read_bytes(), str(path)
    except OSError as error:
        raise RobotDescriptionError("source", str(path), f"cannot be read: {error}") from error


def _check_xml(data: bytes, label: str, root: str, kind: str) -> None:
    """Refuse what is not well-formed XML with the given root element (a parser that repairs
    broken XML would otherwise read a truncated file as a shorter robot)."""
    try:
        element = ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        raise RobotDescriptionError("source", label, f"is not well-formed XML ({error})") from error
    if element.tag != root:
        raise RobotDescriptionError(
            "source", label, f"is not a {kind}: its root element is <{element.tag}>, not <{root}>"
        )


def _load(source: str | Path) -> Any:
    try:
        import yourdfpy
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise ImportError("from_urdf needs yourdfpy: pip install 'srsik[urdf]'") from error
    data, label = _read_source(source, "URDF")
    _check_xml(data, label, "robot", "URDF")
    try:
        loaded = yourdfpy.URDF.load(
            io.BytesIO(data),
            build_scene_graph=False,
            load_meshes=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
        robot = loaded.robot
        if not (isinstance(robot.joints, list) and isinstance(robot.links, list)):
            raise TypeError("no joint and link lists")
    except Exception as error:  # the parser's errors are of any type (KeyError, TypeError, ...)
        hint = "; a xacro file must be expanded first (xacro in.urdf.xacro > out.urdf)"
        raise RobotDescriptionError(
            "source",
            label,
            f"is not a readable URDF ({type(error).__name__}: {error})"
            + (hint if b"xacro:" in data else ""),
        ) from error
    return robot


def _vector(value: object, size: int) -> np.ndarray | None:
    """``value`` as a finite float vector of ``size`` entries, or None."""
    try:
        vector = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        return None
    if vector.shape != (size,) or not np.all(np.isfinite(vector)):
        return None
    return vector


def _bound(joint: Any, attribute: str) -> float | None:
    """A finite limit attribute of a URDF joint, None where absent."""
    limit = joint.limit
    value = None if limit is None else getattr(limit, attribute, None)
    if value is None:
        return None
    number = _vector(value, 1)
    if number is None:
        raise RobotDescriptionError(
            "source", joint.name, f"joint limit {attribute}={value!r} is not a finite number"
        )
    return float(number[0])


def _tree_parents(robot: Any) -> dict[str, Any]:
    """The joint of which each link is the child; refuses a link that is the child of two."""
    parents: dict[str, Any] = {}
    for joint in robot.joints:
        for attribute in ("name", "parent", "child"):
            if not isinstance(getattr(joint, attribute, None), str):
                raise RobotDescriptionError(
                    "source", getattr(joint, "name", None), f"a joint without a {attribute} name"
                )
        if joint.child in parents:
            raise RobotDescriptionError(
                "source",
                joint.child,
                f"link {joint.child!r} is the child of two joints ({parents[joint.child].name!r} "
                f"and {joint.name!r}); a URDF's links must form a tree",
            )
        parents[joint.child] = joint
    return parents


def _chain(robot: Any, base_link: str, tip_link: str) -> tuple[list[_Joint], np.ndarray]:
    """Revolute joints from base to tip (zero configuration) and the tip pose, base frame."""
    by_child = _tree_parents(robot)
    links = {link.name for link in robot.links}
    for name, link in (("base_link", base_link), ("tip_link", tip_link)):
        if not isinstance(link, str):
            raise InvalidParameterError(name, link, "must be a link name (str)")
        if link not in links:
            raise InvalidParameterError(name, link, f"not a link of the URDF ({sorted(links)})")
    path = []
    link = tip_link
    visited = {link}
    while link != base_link:
        if link not in by_child:
            raise InvalidParameterError(
                "tip_link", tip_link, f"no chain of joints from {base_link!r} to it"
            )
        path.append(by_child[link])
        link = by_child[link].parent
        if link in visited:
            raise RobotDescriptionError(
                "source",
                link,
                f"the joints above {tip_link!r} form a loop through link {link!r} "
                f"({', '.join(repr(j.name) for j in path)})",
            )
        visited.add(link)
    pose = np.eye(4)
    joints = []
    for joint in reversed(path):
        origin = np.eye(4) if joint.origin is None else _vector(joint.origin, 16)
        if origin is None:
            raise RobotDescriptionError(
                "source", joint.name, "joint origin is not a finite rigid transform"
            )
        pose = pose @ origin.reshape(4, 4)
        if joint.type in ("revolute", "continuous"):
            if getattr(joint, "mimic", None) is not None:
                raise RobotDescriptionError(
                    "source",
                    joint.name,
                    f"joint {joint.name!r} mimics joint {joint.mimic.joint!r}; a coupled "
                    "joint is not an independent joint of an S-R-S arm",
                )
            local = _vector(joint.axis, 3)
            if local is None or float(np.linalg.norm(local)) < 1e-9:
                raise RobotDescriptionError(
                    "source",
                    joint.name,
                    f"joint axis {joint.axis!r} is not a finite non-zero 3-vector",
                )
            axis = pose[:3, :3] @ local
            bounded = joint.type == "revolute"
            lower = _bound(joint, "lower") if bounded else None
            upper = _bound(joint, "upper") if bounded else None
            if lower is not None and upper is not None and lower >= upper:
                raise RobotDescriptionError(
                    "source", joint.name, f"joint limits lower={lower} >= upper={upper}"
                )
            velocity = _bound(joint, "velocity")
            if velocity is not None and velocity < 0.0:
                raise RobotDescriptionError(
                    "source", joint.name, f"joint velocity limit {velocity} is negative"
                )
            joints.append(
                _Joint(
                    name=joint.name,
                    axis=axis / np.linalg.norm(axis),
                    point=pose[:3, 3].copy(),
                    lower=lower,
                    upper=upper,
                    velocity=velocity or None,  # 0: no limit
                )
            )
        elif joint.type != "fixed":
            raise RobotDescriptionError(
                "source", joint.name, f"joint type {joint.type!r} is not revolute or fixed"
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


def _positive(value: object, parameter: str) -> float:
    if not (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and value > 0
    ):
        raise InvalidParameterError(parameter, value, "must be finite and > 0")
    return float(value)


def _tolerances(
    length_tolerance: float, angle_tolerance: float, tolerance: float | None
) -> tuple[float, float]:
    """The (length, angle) tolerances, with the deprecated single ``tolerance`` for both."""
    if tolerance is not None:
        warnings.warn(
            "tolerance= is deprecated: it set one value for metres and radians alike; pass "
            "length_tolerance= (m) and angle_tolerance= (rad)",
            DeprecationWarning,
            stacklevel=3,
        )
        both = _positive(tolerance, "tolerance")
        return both, both
    return (
        _positive(length_tolerance, "length_tolerance"),
        _positive(angle_tolerance, "angle_tolerance"),
    )


def _velocity_override(velocity_limits: object) -> tuple[float, ...] | None:
    """A replacement for the description's velocity limits: 7 rates > 0 (inf: none), rad/s."""
    if velocity_limits is None:
        return None
    try:
        rates = np.asarray(velocity_limits, dtype=float)
    except (TypeError, ValueError):
        rates = np.full(1, np.nan)
    if (
        rates.shape != (7,)
        or getattr(np.asarray(velocity_limits), "dtype", None) == np.bool_
        or np.any(np.isnan(rates))
        or np.any(rates <= 0.0)
    ):
        raise InvalidParameterError(
            "velocity_limits", velocity_limits, "needs 7 rates > 0 in rad/s (inf for none)"
        )
    return tuple(float(v) for v in rates)


def _description_velocities(
    joints: list[_Joint], override: tuple[float, ...] | None
) -> tuple[tuple[float, ...] | None, PlaceholderVelocityWarning | None]:
    """The arm's velocity limits: the override, else the description's, and the warning to
    give (once the chain is accepted) where those look like placeholders."""
    if override is not None:
        return override, None
    if not any(j.velocity for j in joints):
        return None, None
    rates = tuple(j.velocity if j.velocity else math.inf for j in joints)
    written = [j.velocity for j in joints if j.velocity]
    reason = None
    if max(written) > PLACEHOLDER_RATE:
        reason = f"above {PLACEHOLDER_RATE:.3g} rad/s, 360 deg/s"
    elif len(written) == 7 and min(written) == max(written):
        reason = "all seven equal"
    if reason is None:
        return rates, None
    return rates, PlaceholderVelocityWarning(tuple(j.name for j in joints), rates, reason)


def from_urdf(
    source: str | Path,
    base_link: str,
    tip_link: str,
    *,
    length_tolerance: float = LENGTH_TOLERANCE,
    angle_tolerance: float = ANGLE_TOLERANCE,
    velocity_limits: Sequence[float] | np.ndarray | None = None,
    name: str | None = None,
    tolerance: float | None = None,
) -> SRSArm:
    """An :class:`SRSArm` equivalent to the URDF chain ``base_link`` -> ``tip_link``.

    The returned arm takes the URDF's joint angles (its joint order, signs and zero) and gives
    world = base-link-frame results; the joint limits are the URDF's.

    Args:
        source: A URDF file path, or the URDF XML text (a string starting with ``<``).
        base_link, tip_link: The chain's first and last links. A tip on the last joint axis
            is the flange frame. A tip off it is a tool centre point: the flange is the tip's
            foot on axis 7 (with the tip's orientation) and the arm's ``tool_pose`` the tip's
            offset from there, so ``fk`` still gives the tip pose; a
            :class:`~srsik.exceptions.ToolOffsetWarning` says so.
        length_tolerance: How far (m) the chain may miss each S-R-S condition on lengths
            (axes meeting, offsets); also the smallest accepted link length.
        angle_tolerance: How far (rad) it may miss each condition on angles (perpendicular,
            parallel axes). The default 1e-4 accepts pi/2 written as 1.5708. With larger values
            a nearly S-R-S chain is accepted as the idealised arm, and an
            :class:`~srsik.exceptions.IdealisationWarning` gives the resulting FK error.
        velocity_limits: 7 joint rates (rad/s, inf for none) replacing the URDF's; without it
            the URDF's are kept, with a :class:`~srsik.exceptions.PlaceholderVelocityWarning`
            where they look like placeholders (all seven equal, or above 2 pi rad/s).
        name: Label of the arm (default: the URDF's robot name).
        tolerance: Deprecated: one value for both tolerances.

    Raises:
        NotSRSError: a condition fails by more than its tolerance (the message says which and
            by how much).
        RobotDescriptionError: a missing file, unreadable XML, a link that is the child of two
            joints or a loop of joints, a mimic joint, a prismatic joint, a zero or non-finite
            axis or origin, bad limits in the chain.
        InvalidParameterError: unknown links, no chain between them, bad tolerances or
            velocity limits.
    """
    tolerances = _tolerances(length_tolerance, angle_tolerance, tolerance)
    override = _velocity_override(velocity_limits)
    robot = _load(source)
    joints, tip_pose = _chain(robot, base_link, tip_link)
    rates, placeholder = _description_velocities(joints, override)
    arm = _arm_from_chain(
        joints,
        tip_pose,
        tolerances,
        name=name or str(robot.name or "URDF arm"),
        tip_argument=("tip_link", tip_link),
        velocity_limits=rates,
    )
    if placeholder is not None:
        warnings.warn(placeholder, stacklevel=2)
    return arm


def _arm_from_chain(
    joints: list[_Joint],
    tip_pose: np.ndarray,
    tolerances: tuple[float, float],
    *,
    name: str,
    tip_argument: tuple[str, str],
    velocity_limits: tuple[float, ...] | None,
) -> SRSArm:
    """The S-R-S checks and the derivation of the arm from 7 joint axes at zero and the tip
    pose (base frame): shared by the URDF and MJCF importers."""
    length_tolerance, angle_tolerance = tolerances
    idealised: list[tuple[str, float, str]] = []
    shoulder_joints, elbow, wrist_joints = joints[:3], joints[3], joints[4:]

    def require(condition: str, measured: float, unit: str = "m") -> None:
        tolerance = angle_tolerance if unit == "rad" else length_tolerance
        if measured > tolerance:
            raise NotSRSError(condition, measured, tolerance, unit)
        if measured > 1e-12:
            idealised.append((condition, measured, unit))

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
        if length <= length_tolerance:
            raise NotSRSError(f"a non-zero {label} length", length, length_tolerance, "m")
    upper_arm = (elbow_point - shoulder) / d_se
    forearm = (wrist - elbow_point) / d_ew
    tip = tip_pose[:3, 3]
    # A tip off axis 7 is a tool: the flange is its foot on the axis, the tip the arm's TCP.
    off_axis = _distance_to_line(tip, joints[6])
    has_tool = off_axis > length_tolerance
    flange = _foot(tip, joints[6]) if has_tool else tip
    d_wf = float(np.linalg.norm(flange - wrist))
    if d_wf <= length_tolerance:
        where = "tip's foot on the last joint axis" if has_tool else "tip"
        raise InvalidParameterError(
            *tip_argument,
            f"the {where} is at the wrist centre (d_wf = 0), which the model does not "
            "support; choose a tip link away from it along the last axis",
        )
    tool = (flange - wrist) / d_wf

    # ---- model base frame: z along axis 1 towards the shoulder, origin on axis 1 ----------
    axis_1 = joints[0].axis
    origin = _foot(np.zeros(3), joints[0])  # the base-link origin's foot on axis 1
    height = float((shoulder - origin) @ axis_1)  # S lies on axis 1 (within the tolerance)
    z_axis = axis_1 if height >= 0.0 else -axis_1
    d_bs = abs(height)
    if d_bs <= length_tolerance:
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
    tool_pose = None
    if has_tool:  # the tip's offset from the flange, in the tip's (= flange's) frame
        tool_pose = np.eye(4)
        tool_pose[:3, 3] = tip_pose[:3, :3].T @ (tip - flange)
        warnings.warn(
            ToolOffsetWarning(
                tip_argument[1], off_axis, d_wf, tuple(float(x) for x in tool_pose[:3, 3])
            ),
            stacklevel=3,
        )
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
        tool_pose=None if tool_pose is None else _rows(tool_pose),
        name=name,
    )
    _check_against_urdf(arm, joints, tip_pose, tolerances)
    if idealised:
        _report_idealisation(arm, joints, tip_pose, tuple(idealised))
    return arm


def _check_against_urdf(
    arm: SRSArm, joints: list[_Joint], tip_pose: np.ndarray, tolerances: tuple[float, float]
) -> None:
    """The derived arm must reproduce the description's tip pose at zero and its joint axes
    (to what the tolerances allow: an angle error moves the tip by up to the reach times it)."""
    length_tolerance, angle_tolerance = tolerances
    reach = arm.d_bs + arm.d_se + arm.d_ew + arm.d_wf
    position_bound = 10 * (length_tolerance + angle_tolerance * reach) + 1e-12 * reach
    angle_bound = 10 * (angle_tolerance + length_tolerance / min(arm.d_se, arm.d_ew)) + 1e-12
    zero = arm.fk(np.zeros(7))
    error = float(np.linalg.norm(zero[:3, 3] - tip_pose[:3, 3]))
    if error > position_bound:
        raise NotSRSError(
            "the derived model reproduces the tip position", error, position_bound, "m"
        )
    angle = float(np.linalg.norm(zero[:3, :3].T @ tip_pose[:3, :3] - np.eye(3)))
    if angle > angle_bound:
        raise NotSRSError(
            "the derived model reproduces the tip orientation", angle, angle_bound, "rad"
        )
    axes = arm.jacobian(np.zeros(7))[3:]
    for i, joint in enumerate(joints):
        if float(np.linalg.norm(axes[:, i] - joint.axis)) > angle_bound:
            raise NotSRSError(
                f"the derived model reproduces the axis of joint {i + 1}",
                float(np.linalg.norm(axes[:, i] - joint.axis)),
                angle_bound,
                "rad",
            )


def _chain_fk(joints: list[_Joint], tip_pose: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Tip pose (4, 4, base frame) of the described chain for joint angles ``theta`` (7,), rad:
    the product of the joints' screw motions (rotation by theta_i about axis i through its
    point, both at zero) applied to the tip pose at zero. Exact for any serial revolute chain,
    S-R-S or not."""
    pose = np.eye(4)
    for joint, angle in zip(joints, theta, strict=True):
        k = joint.axis
        skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        rotation = np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * (skew @ skew)
        motion = np.eye(4)
        motion[:3, :3] = rotation
        motion[:3, 3] = joint.point - rotation @ joint.point
        pose = pose @ motion
    return pose @ tip_pose


def _rotation_angle(rotation: np.ndarray) -> float:
    """Angle of a rotation matrix, rad, accurate also for small angles."""
    sine = 0.5 * float(
        np.linalg.norm(
            [
                rotation[2, 1] - rotation[1, 2],
                rotation[0, 2] - rotation[2, 0],
                rotation[1, 0] - rotation[0, 1],
            ]
        )
    )
    cosine = 0.5 * (float(np.trace(rotation)) - 1.0)
    return math.atan2(sine, cosine)


def _idealisation_error(
    arm: SRSArm,
    joints: list[_Joint],
    tip_pose: np.ndarray,
    samples: int = _SAMPLES,
    seed: int = 0,
) -> tuple[float, float]:
    """Largest flange (position m, orientation rad) difference between ``arm`` and the
    described chain over the zero configuration and ``samples`` random joint angles, uniform
    within the arm's position limits (+-pi for a joint without them)."""
    lower = np.full(7, -math.pi) if arm.lower_limits is None else arm.lower_limits
    upper = np.full(7, math.pi) if arm.upper_limits is None else arm.upper_limits
    lower = np.where(np.isfinite(lower), lower, -math.pi)
    upper = np.where(np.isfinite(upper), upper, math.pi)
    angles = np.random.default_rng(seed).uniform(lower, upper, (samples, 7))
    position = orientation = 0.0
    for theta in np.vstack([np.zeros(7), angles]):
        model, described = arm.fk(theta), _chain_fk(joints, tip_pose, theta)
        position = max(position, float(np.linalg.norm(model[:3, 3] - described[:3, 3])))
        orientation = max(orientation, _rotation_angle(model[:3, :3].T @ described[:3, :3]))
    return position, orientation


def _report_idealisation(
    arm: SRSArm,
    joints: list[_Joint],
    tip_pose: np.ndarray,
    conditions: tuple[tuple[str, float, str], ...],
) -> None:
    position, orientation = _idealisation_error(arm, joints, tip_pose)
    if position > _REPORTED_ERROR or orientation > _REPORTED_ERROR:
        warnings.warn(
            IdealisationWarning(position, orientation, _SAMPLES + 1, conditions), stacklevel=4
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
    tcp_link: str = "tcp",
) -> str:
    """A URDF (XML text; no meshes, no inertia) of ``arm``: its kinematics and limits.

    The URDF's joints ``joint1`` ... ``joint7`` take the arm's joint angles (its robot
    convention: joint signs and offsets included) and the chain ``base_link`` -> ``tip_link``
    reproduces the arm: the pose of ``tip_link`` in the ``base_link`` frame is
    ``arm.flange_pose(q)`` (the base pose is the fixed joint ``base_joint``, the tip rotation
    ``flange_joint``). Without a tool that is ``arm.fk(q)`` and its Jacobian (about the flange
    origin, in the base-link frame) ``arm.jacobian(q)``; an arm with a tool gets a fixed joint
    ``tcp_joint`` from ``tip_link`` to ``tcp_link`` (the tool pose), whose pose is
    ``arm.fk(q)`` and Jacobian ``arm.jacobian(q)``.
    ``from_urdf(to_urdf(arm), base_link, tip_link)`` gives an equivalent arm (without its
    tool; with ``tcp_link`` as the tip, one with the tool, see :func:`from_urdf`).

    Position limits become the joints' ``lower``/``upper`` and velocity limits their
    ``velocity`` (0: none, as read back by :func:`from_urdf`); ``effort`` is written as 0
    (unknown). A joint without position limits becomes a ``continuous`` joint, unless
    ``unlimited_range`` is given.

    Args:
        arm: The arm to export.
        name: The robot name (default: ``arm.name``).
        base_link, tip_link: Names of the world (base-link) link and of the flange link.
        tcp_link: Name of the TCP link (written only when the arm has a tool).
        unlimited_range: If given, joints without position limits are written as revolute
            joints with limits +-unlimited_range (rad), for tools that give a continuous joint
            two coordinates (Pinocchio's cos/sin); a one-sided limit needs it.

    Raises:
        InvalidParameterError: ``arm`` not an SRSArm, a name or link name that is not a
            non-empty str (or links that clash with each other or with ``link0`` ...
            ``link7``), a bad ``unlimited_range``, or a joint with a one-sided limit and no
            ``unlimited_range``, or a ``tcp_link`` named as another link.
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
    if arm.tool_pose is not None:
        if tcp_link in {base_link} | {joint.child for joint in joints}:
            raise InvalidParameterError("tcp_link", tcp_link, "must differ from the other links")
        tool = np.array(arm.tool_pose)
        offset = (float(tool[0, 3]), float(tool[1, 3]), float(tool[2, 3]))
        joints.append(_ExportedJoint("tcp_joint", tip_link, tcp_link, offset, tool[:3, :3]))
    links = [base_link] + [joint.child for joint in joints]
    lines = [
        '<?xml version="1.0"?>',
        f"<robot name={quoteattr(name or arm.name)}>",
        "  <!-- Written by srsik.model.urdf.to_urdf: kinematics and limits only (no meshes, no "
        "inertia).",
        f"       {escape(tip_link)} is the srsik flange frame. effort: unknown (0); velocity 0:",
        "       no velocity limit. -->",
    ]
    if arm.tool_pose is not None:
        lines.append(f"  <!-- {escape(tcp_link)}: the tool centre point (the arm's tool_pose). -->")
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
