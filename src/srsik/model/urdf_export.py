"""Export an :class:`SRSArm` as a URDF (:func:`srsik.to_urdf`): no meshes or inertia, its joint
angles the arm's (robot convention) and its tip frame the srsik flange, so that other
kinematics libraries (Pinocchio, Drake, ...) can be run on the very same arm.

:func:`export_joints` gives the same chain as frames, for writers of other formats (an MJCF of
the arm, for instance).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from srsik._validation import check_real
from srsik.exceptions import InvalidParameterError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.rotations import rot_y, rot_z

#: The links between the base link and the flange: the model frames 0-7.
_INTERNAL_LINKS = frozenset(f"link{i}" for i in range(8))


@dataclass(frozen=True)
class ExportedJoint:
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


def export_joints(
    arm: SRSArm, base_link: str = "base_link", tip_link: str = "flange"
) -> list[ExportedJoint]:
    """The arm as a chain of frames: a fixed joint ``base_link`` -> ``link0`` (the base pose),
    the revolute joints ``joint1`` ... ``joint7`` (links ``link1`` ... ``link7`` are the model
    frames 1-7) and a fixed joint ``link7`` -> ``tip_link`` (d_wf along z, the tip rotation).
    The tool, if any, is not part of it.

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
        ExportedJoint(
            "base_joint", base_link, "link0", (base[0, 3], base[1, 3], base[2, 3]), base[:3, :3]
        )
    ]
    for i in range(7):
        about_z = i % 2 == 0  # joints 1, 3, 5, 7 turn about z, 2, 4, 6 about y
        offset, sign = arm.joint_offsets[i], float(arm.joint_signs[i])
        joints.append(
            ExportedJoint(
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
    joints.append(ExportedJoint("flange_joint", "link7", tip_link, (0.0, 0.0, arm.d_wf), tip))
    return joints


def rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation (3, 3), radians.

    Yaw comes from the first column; roll and pitch from the rotation with the yaw removed,
    whose entries stay of order one, so the angles reproduce the rotation to round-off also
    near pitch = +-pi/2, where roll and yaw are not separately defined.
    """
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    rest = rot_z(-yaw) @ rotation  # = Ry(pitch) Rx(roll)
    pitch = math.atan2(-rest[2, 0], rest[0, 0])
    roll = math.atan2(-rest[1, 2], rest[1, 1])
    return roll, pitch, yaw


def _numbers(values: Iterable[float]) -> str:
    return " ".join(repr(float(v) + 0.0) for v in values)  # + 0.0: no "-0.0"


def _check_names(name: object, base_link: object, tip_link: object) -> None:
    """The robot name and the two link names of :func:`to_urdf`."""
    if name is not None and not (isinstance(name, str) and name):
        raise InvalidParameterError("name", name, "must be a non-empty str or None")
    for parameter, link in (("base_link", base_link), ("tip_link", tip_link)):
        if not (isinstance(link, str) and link):
            raise InvalidParameterError(parameter, link, "must be a non-empty str")
        if link in _INTERNAL_LINKS:
            raise InvalidParameterError(parameter, link, "clashes with the links link0 ... link7")
    if base_link == tip_link:
        raise InvalidParameterError("tip_link", tip_link, "must differ from base_link")


def _tool_joint(
    arm: SRSArm, joints: list[ExportedJoint], base_link: str, tip_link: str, tcp_link: str
) -> ExportedJoint:
    """The fixed joint flange -> TCP of an arm with a tool (its tool pose)."""
    if tcp_link in {base_link} | {joint.child for joint in joints}:
        raise InvalidParameterError("tcp_link", tcp_link, "must differ from the other links")
    tool = np.array(arm.tool_pose)
    offset = (float(tool[0, 3]), float(tool[1, 3]), float(tool[2, 3]))
    return ExportedJoint("tcp_joint", tip_link, tcp_link, offset, tool[:3, :3])


def _bounds(joint: ExportedJoint, unlimited_range: float | None) -> tuple[float, float] | None:
    """A revolute joint's written (lower, upper), rad; None: a continuous joint."""
    lower, upper = joint.lower, joint.upper
    finite = math.isfinite(lower), math.isfinite(upper)
    if all(finite):
        return lower, upper
    if unlimited_range is None:
        if not any(finite):
            return None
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
    return lower, upper


def _joint_element(joint: ExportedJoint, unlimited_range: float | None) -> list[str]:
    """The lines of one ``<joint>`` element."""
    kind, limit = "fixed", None
    if joint.axis is not None:
        bounds = _bounds(joint, unlimited_range)
        kind = "continuous" if bounds is None else "revolute"
        velocity = joint.velocity if math.isfinite(joint.velocity) else 0.0
        written = "" if bounds is None else f'lower="{bounds[0]!r}" upper="{bounds[1]!r}" '
        limit = f'<limit {written}effort="0" velocity="{velocity!r}"/>'
    lines = [
        f"  <joint name={quoteattr(joint.name)} type={quoteattr(kind)}>",
        f"    <parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>",
        f'    <origin xyz="{_numbers(joint.translation)}" rpy="{_numbers(rpy(joint.rotation))}"/>',
    ]
    if joint.axis is not None:
        lines.append(f'    <axis xyz="{_numbers(joint.axis)}"/>')
    if limit is not None:
        lines.append(f"    {limit}")
    lines.append("  </joint>")
    return lines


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
    tool; with ``tcp_link`` as the tip, one with the tool, see :func:`srsik.from_urdf`).

    Position limits become the joints' ``lower``/``upper`` and velocity limits their
    ``velocity`` (0: none, as read back by :func:`srsik.from_urdf`); ``effort`` is written as 0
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
    _check_names(name, base_link, tip_link)
    if unlimited_range is not None:
        unlimited_range = check_real(unlimited_range, "unlimited_range", minimum=0.0)
    joints = export_joints(arm, base_link, tip_link)
    if arm.tool_pose is not None:
        joints.append(_tool_joint(arm, joints, base_link, tip_link, tcp_link))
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
    links = [base_link, *(joint.child for joint in joints)]
    lines += [f"  <link name={quoteattr(link)}/>" for link in links]
    for joint in joints:
        lines += _joint_element(joint, unlimited_range)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


__all__ = ["ExportedJoint", "export_joints", "rpy", "to_urdf"]
