"""A robot description's serial chain as an :class:`SRSArm`: the part the URDF and MJCF importers
share (:func:`srsik.from_urdf`, :func:`srsik.from_mjcf`).

An importer reads its format into seven :class:`ChainJoint` (each joint's axis line at the zero
configuration, in the base link's frame) and the tip pose there; :func:`arm_from_chain` checks
that the chain is S-R-S and derives the arm from it:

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
between two of the axis lines) and compared with the length or angle tolerance; a failure
names the condition and its size. The model's lengths, the joint signs and offsets, the base
pose and the tip rotation are derived one joint at a time (docs/derivation.md, section 14),
and the result is checked against the description at zero (tip pose and all joint axes).
Where a condition holds only within the tolerances, the arm is an idealisation: its flange is
compared with the description's own chain (the product of the joints' screw motions, exact
for any serial chain) over sampled joint angles within the joint ranges, and an
:class:`~srsik.exceptions.IdealisationWarning` reports the largest differences.

The reading of the description (a file path or XML text, well-formed XML with the expected
root) and the tolerance and velocity-limit arguments are checked here too, alike for both
formats.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from srsik.exceptions import (
    IdealisationWarning,
    InvalidParameterError,
    NotSRSError,
    RobotDescriptionError,
    ToolOffsetWarning,
)
from srsik.model.arm import SRSArm
from srsik.model.rotations import rot_y, rot_z

#: Default tolerances. 1e-4 rad accepts pi/2 written as 1.5708 (3.7e-6 rad off), and 1e-5 m
#: the axis misses that follows from it over links of up to a metre or two (0.75 um on the
#: iiwa); both are far below what these arms repeat to (~0.1 mm).
LENGTH_TOLERANCE = 1e-5
ANGLE_TOLERANCE = 1e-4
#: Idealisations whose flange differs from the description by less than this (m and rad) are
#: round-off, not reported.
_REPORTED_ERROR = 1e-9
_SAMPLES = 256


@dataclass(frozen=True)
class ChainJoint:
    """One revolute joint of a described chain at the zero configuration (base-link frame)."""

    name: str
    axis: np.ndarray  # unit (3,)
    point: np.ndarray  # a point on the axis (3,), m
    lower: float | None  # position limits, rad (None: none)
    upper: float | None
    velocity: float | None  # rad/s (None: none)


# ------------------------------------------------------------------------ the description
def is_xml_text(text: str) -> bool:
    """Whether a source string is XML text (starts with ``<``) rather than a path."""
    return text.lstrip("\ufeff \t\r\n").startswith("<")


def read_source(source: object, kind: str) -> tuple[bytes, str]:
    """The bytes of a description given as a file path or as its XML text, and a label for
    messages. A string that starts with ``<`` is XML text; anything else is a path."""
    if isinstance(source, str) and is_xml_text(source):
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


def check_xml(data: bytes, label: str, root: str, kind: str) -> None:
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


def _positive(value: object, parameter: str) -> float:
    if not (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and value > 0
    ):
        raise InvalidParameterError(parameter, value, "must be finite and > 0")
    return float(value)


def check_tolerances(
    length_tolerance: float, angle_tolerance: float, tolerance: float | None
) -> tuple[float, float]:
    """The (length m, angle rad) tolerances, with the deprecated single ``tolerance`` for both."""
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


def check_velocity_override(velocity_limits: object) -> tuple[float, ...] | None:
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


# ------------------------------------------------------------------------------ geometry
def _common_point(joints: list[ChainJoint]) -> tuple[np.ndarray, float]:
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


def _line_distance(a: ChainJoint, b: ChainJoint) -> float:
    """Distance between two axis lines (0 where they meet)."""
    normal = np.cross(a.axis, b.axis)
    size = float(np.linalg.norm(normal))
    if size < 1e-12:  # parallel lines
        return _distance_to_line(b.point, a)
    return abs(float((b.point - a.point) @ normal)) / size


def _distance_to_line(point: np.ndarray, joint: ChainJoint) -> float:
    relative = point - joint.point
    return float(np.linalg.norm(relative - (relative @ joint.axis) * joint.axis))


def _foot(point: np.ndarray, joint: ChainJoint) -> np.ndarray:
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


# ---------------------------------------------------------------------- the S-R-S checks
@dataclass
class _Conditions:
    """The tolerances, and the conditions that held only within them (the idealisation)."""

    length_tolerance: float
    angle_tolerance: float
    idealised: list[tuple[str, float, str]] = field(default_factory=list)

    def require(self, condition: str, measured: float, unit: str = "m") -> None:
        """Refuse ``condition`` if it misses by more than its tolerance; note a small miss."""
        tolerance = self.angle_tolerance if unit == "rad" else self.length_tolerance
        if measured > tolerance:
            raise NotSRSError(condition, measured, tolerance, unit)
        if measured > 1e-12:
            self.idealised.append((condition, measured, unit))


@dataclass(frozen=True)
class _Centres:
    """The shoulder S, elbow E and wrist W centres (base-link frame, m) and the arm segments."""

    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    d_se: float
    d_ew: float
    upper_arm: np.ndarray  # unit, S -> E
    forearm: np.ndarray  # unit, E -> W


def _centres(joints: list[ChainJoint], conditions: _Conditions) -> _Centres:
    """S, E and W, with the conditions on the shoulder, elbow and wrist axes."""
    require = conditions.require
    shoulder, miss = _common_point(joints[:3])
    require("shoulder axes 1-3 meet in one point", miss)
    wrist, miss = _common_point(joints[4:])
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
    elbow = _foot(shoulder, joints[3])
    require(
        "the elbow axis meets the upper arm and the forearm at one point",
        float(np.linalg.norm(_foot(wrist, joints[3]) - elbow)),
    )
    d_se = float(np.linalg.norm(elbow - shoulder))
    d_ew = float(np.linalg.norm(wrist - elbow))
    for label, length in (("shoulder-elbow", d_se), ("elbow-wrist", d_ew)):
        if length <= conditions.length_tolerance:
            raise NotSRSError(
                f"a non-zero {label} length", length, conditions.length_tolerance, "m"
            )
    return _Centres(
        shoulder, elbow, wrist, d_se, d_ew, (elbow - shoulder) / d_se, (wrist - elbow) / d_ew
    )


@dataclass(frozen=True)
class _Flange:
    """The flange point on axis 7 (base-link frame, m), and whether the tip is a tool off it."""

    point: np.ndarray
    d_wf: float
    direction: np.ndarray  # unit, W -> flange
    off_axis: float  # the tip's distance from axis 7, m
    has_tool: bool


def _flange(
    joints: list[ChainJoint],
    tip: np.ndarray,
    wrist: np.ndarray,
    length_tolerance: float,
    tip_argument: tuple[str, str],
) -> _Flange:
    """The flange: the tip, or for a tip off axis 7 (a tool) the tip's foot on that axis."""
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
    return _Flange(flange, d_wf, (flange - wrist) / d_wf, off_axis, has_tool)


def _base_frame(
    joints: list[ChainJoint], shoulder: np.ndarray, length_tolerance: float
) -> tuple[np.ndarray, float, float]:
    """The model base pose (4, 4; base-link <- model): z along axis 1 towards the shoulder,
    y along axis 2's part across it, origin on axis 1; d_bs; the sign of joint 1."""
    axis_1 = joints[0].axis
    origin = _foot(np.zeros(3), joints[0])  # the base-link origin's foot on axis 1
    height = float((shoulder - origin) @ axis_1)  # S lies on axis 1 (within the tolerance)
    z_axis = axis_1 if height >= 0.0 else -axis_1
    d_bs = abs(height)
    if d_bs <= length_tolerance:
        d_bs, origin = 0.0, shoulder
    y_axis = joints[1].axis - (joints[1].axis @ z_axis) * z_axis
    y_axis /= np.linalg.norm(y_axis)
    base_pose = np.eye(4)
    base_pose[:3, :3] = np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis])
    base_pose[:3, 3] = origin
    return base_pose, d_bs, float(np.sign(axis_1 @ z_axis))


def _signs_and_offsets(
    joints: list[ChainJoint],
    centres: _Centres,
    flange: _Flange,
    base_rotation: np.ndarray,
    conditions: _Conditions,
) -> tuple[list[float], list[float], np.ndarray]:
    """Each model joint in turn (q = sign * theta + offset): the signs, the offsets and the
    rotation R123456 (base-link frame) from which the tip rotation follows.

    The shoulder and the wrist are the same z-y-z pattern: bend about y into the arm segment
    (an offset), the joint along the segment (a sign), the next y-axis joint (offset, sign).
    """
    require = conditions.require
    signs, offsets = [1.0], [0.0]  # joint 2 of the model frame is axis 2 itself
    rotation = base_rotation  # R1 (o1 = 0) in the base-link frame
    for segment, along, across, label, y_axis_name, along_name in (
        (centres.upper_arm, joints[2], joints[3], "upper arm", "axis 2", "axis 3"),
        (centres.forearm, joints[4], joints[5], "forearm", "the elbow axis", "axis 5"),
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
    local = rotation.T @ flange.direction
    require("the tool direction is perpendicular to axis 6", abs(local[1]), "rad")
    offsets.append(math.atan2(local[0], local[2]))
    rotation = rotation @ rot_y(offsets[5])  # R123456
    require(
        "axis 7 lies along the tool direction",
        _angle_from_parallel(joints[6].axis, flange.direction),
        "rad",
    )
    signs.append(float(np.sign(joints[6].axis @ flange.direction)))
    offsets.append(0.0)  # the flange's turn about axis 7 goes into the tip rotation
    return signs, offsets, rotation


def _position_limits(
    joints: list[ChainJoint],
) -> tuple[tuple[float, float], ...] | None:
    """Per joint (lower, upper), rad; a joint without limits gets -inf / inf. None: no limits."""
    if not any(j.lower is not None or j.upper is not None for j in joints):
        return None
    return tuple(
        (
            -math.inf if j.lower is None else j.lower,
            math.inf if j.upper is None else j.upper,
        )
        for j in joints
    )


def arm_from_chain(
    joints: list[ChainJoint],
    tip_pose: np.ndarray,
    tolerances: tuple[float, float],
    *,
    name: str,
    tip_argument: tuple[str, str],
    velocity_limits: tuple[float, ...] | None,
) -> SRSArm:
    """The S-R-S checks and the derivation of the arm from 7 joint axes at zero and the tip
    pose (4, 4, base-link frame); ``tolerances`` is (length m, angle rad) and ``tip_argument``
    the (parameter, value) that named the tip, for messages.

    Called by an importer's public function: the warnings point at that function's caller.

    Raises:
        NotSRSError: a condition misses by more than its tolerance.
        InvalidParameterError: a tip at the wrist centre.
    """
    conditions = _Conditions(*tolerances)
    centres = _centres(joints, conditions)
    tip = tip_pose[:3, 3]
    flange = _flange(joints, tip, centres.wrist, tolerances[0], tip_argument)
    base_pose, d_bs, sign_1 = _base_frame(joints, centres.shoulder, tolerances[0])
    signs, offsets, rotation = _signs_and_offsets(
        joints, centres, flange, base_pose[:3, :3], conditions
    )
    tip_rotation = rotation.T @ tip_pose[:3, :3]
    tool_pose = None
    if flange.has_tool:  # the tip's offset from the flange, in the tip's (= flange's) frame
        tool_pose = np.eye(4)
        tool_pose[:3, 3] = tip_pose[:3, :3].T @ (tip - flange.point)
        warnings.warn(
            ToolOffsetWarning(
                tip_argument[1],
                flange.off_axis,
                flange.d_wf,
                tuple(float(x) for x in tool_pose[:3, 3]),
            ),
            stacklevel=3,
        )
    arm = SRSArm(
        d_bs=d_bs,
        d_se=centres.d_se,
        d_ew=centres.d_ew,
        d_wf=flange.d_wf,
        joint_signs=tuple(int(s) for s in [sign_1, *signs]),
        joint_offsets=tuple(offsets),
        position_limits=_position_limits(joints),
        velocity_limits=velocity_limits,
        base_pose=None if np.allclose(base_pose, np.eye(4), atol=1e-15) else _rows(base_pose),
        tip_rotation=None
        if np.allclose(tip_rotation, np.eye(3), atol=1e-15)
        else _rows(tip_rotation),
        tool_pose=None if tool_pose is None else _rows(tool_pose),
        name=name,
    )
    _check_against_description(arm, joints, tip_pose, tolerances)
    if conditions.idealised:
        _report_idealisation(arm, joints, tip_pose, tuple(conditions.idealised))
    return arm


# ------------------------------------------------------- checks against the description
def _check_against_description(
    arm: SRSArm, joints: list[ChainJoint], tip_pose: np.ndarray, tolerances: tuple[float, float]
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


def _chain_fk(joints: list[ChainJoint], tip_pose: np.ndarray, theta: np.ndarray) -> np.ndarray:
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
    joints: list[ChainJoint],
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
    joints: list[ChainJoint],
    tip_pose: np.ndarray,
    conditions: tuple[tuple[str, float, str], ...],
) -> None:
    position, orientation = _idealisation_error(arm, joints, tip_pose)
    if position > _REPORTED_ERROR or orientation > _REPORTED_ERROR:
        warnings.warn(
            IdealisationWarning(position, orientation, _SAMPLES + 1, conditions), stacklevel=4
        )


__all__ = [
    "ANGLE_TOLERANCE",
    "LENGTH_TOLERANCE",
    "ChainJoint",
    "arm_from_chain",
    "check_tolerances",
    "check_velocity_override",
    "check_xml",
    "is_xml_text",
    "read_source",
]
