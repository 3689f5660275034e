"""Import an S-R-S arm from a URDF (:func:`srsik.from_urdf`), with a check that it is one.

The URDF is parsed by yourdfpy (optional extra ``urdf``). The chain from ``base_link`` to
``tip_link`` must hold exactly seven revolute (or continuous) joints, and fixed joints anywhere;
the links must form a tree (a link that is the child of two joints, or a loop of joints, is
refused), and no joint of the chain may mimic another. At the robot's zero configuration the
joint axes are lines in the base link's frame; :mod:`srsik.model.chain` checks that they are
S-R-S (within ``length_tolerance`` m and ``angle_tolerance`` rad) and derives the arm from them
(docs/derivation.md, section 14), alike for :func:`srsik.from_mjcf`. A tip off the last joint
axis is an offset tool (``SRSArm.tool_pose``; :class:`~srsik.exceptions.ToolOffsetWarning`).

The export, :func:`to_urdf`, is :mod:`srsik.model.urdf_export`'s, importable from here too.
"""

from __future__ import annotations

import io
import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from srsik.exceptions import (
    InvalidParameterError,
    NotSRSError,  # noqa: F401 (raised through model.chain; the old srsik.urdf.NotSRSError)
    PlaceholderVelocityWarning,
    RobotDescriptionError,
)
from srsik.model.arm import SRSArm
from srsik.model.chain import (
    ANGLE_TOLERANCE,
    LENGTH_TOLERANCE,
    ChainJoint,
    arm_from_chain,
    check_tolerances,
    check_velocity_override,
    check_xml,
    read_source,
)
from srsik.model.urdf_export import to_urdf

#: Joint rates above this (rad/s, 360 deg/s) are taken for placeholders: no joint of a 7-DOF
#: arm of this class is that fast (KUKA LBR 1.3-3.1, Franka 2.2-2.6, Kinova Gen3 1.2-1.4 rad/s).
PLACEHOLDER_RATE = 2.0 * math.pi


def _load(source: str | Path) -> Any:
    try:
        import yourdfpy
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise ImportError("from_urdf needs yourdfpy: pip install 'srsik[urdf]'") from error
    data, label = read_source(source, "URDF")
    check_xml(data, label, "robot", "URDF")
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


def _check_links(robot: Any, base_link: object, tip_link: object) -> None:
    links = {link.name for link in robot.links}
    for name, link in (("base_link", base_link), ("tip_link", tip_link)):
        if not isinstance(link, str):
            raise InvalidParameterError(name, link, "must be a link name (str)")
        if link not in links:
            raise InvalidParameterError(name, link, f"not a link of the URDF ({sorted(links)})")


def _path(robot: Any, base_link: str, tip_link: str) -> list[Any]:
    """The URDF joints from the tip up to the base link (tip first)."""
    by_child = _tree_parents(robot)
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
    return path


def _revolute(joint: Any, pose: np.ndarray) -> ChainJoint:
    """A revolute or continuous URDF joint whose frame is ``pose`` (base-link frame, zero)."""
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
    return ChainJoint(
        name=joint.name,
        axis=axis / np.linalg.norm(axis),
        point=pose[:3, 3].copy(),
        lower=lower,
        upper=upper,
        velocity=velocity or None,  # 0: no limit
    )


def _chain(robot: Any, base_link: str, tip_link: str) -> tuple[list[ChainJoint], np.ndarray]:
    """Revolute joints from base to tip (zero configuration) and the tip pose, base frame."""
    _check_links(robot, base_link, tip_link)
    pose = np.eye(4)
    joints = []
    for joint in reversed(_path(robot, base_link, tip_link)):
        origin = np.eye(4) if joint.origin is None else _vector(joint.origin, 16)
        if origin is None:
            raise RobotDescriptionError(
                "source", joint.name, "joint origin is not a finite rigid transform"
            )
        pose = pose @ origin.reshape(4, 4)
        if joint.type in ("revolute", "continuous"):
            joints.append(_revolute(joint, pose))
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


def _description_velocities(
    joints: list[ChainJoint], override: tuple[float, ...] | None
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
    tolerances = check_tolerances(length_tolerance, angle_tolerance, tolerance)
    override = check_velocity_override(velocity_limits)
    robot = _load(source)
    joints, tip_pose = _chain(robot, base_link, tip_link)
    rates, placeholder = _description_velocities(joints, override)
    arm = arm_from_chain(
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


__all__ = ["ANGLE_TOLERANCE", "LENGTH_TOLERANCE", "PLACEHOLDER_RATE", "from_urdf", "to_urdf"]
