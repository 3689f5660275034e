"""The S-R-S arm model: geometry, joint convention, limits, FK and the geometric Jacobian.

Model convention (the paper's, ``docs/derivation.md`` section 1): in the model base frame the
shoulder sits ``d_bs`` above the origin on the z axis and

    R(q) = Rz(q1) Ry(q2) Rz(q3) [d_se along z] Ry(q4) [d_ew along z] Rz(q5) Ry(q6) Rz(q7)
           [d_wf along z],

so at q = 0 the arm is stretched along +z. Joints 1-3 form the shoulder (S), joint 4 the elbow
(E) and joints 5-7 the wrist (W). Lengths in metres, angles in radians.

Real robots differ from the model by a joint convention and frames, which an :class:`SRSArm`
carries and every public method applies:

* the robot's joint angles theta map to the model's q = joint_signs * theta + joint_offsets;
* ``base_pose`` places the model base frame in the world (4x4, world_T_base);
* ``tip_rotation`` rotates the model's flange frame into the robot's flange frame (3x3);
* ``tool_pose`` places a tool centre point (TCP) in the robot's flange frame (4x4,
  flange_T_tcp), anywhere, also off axis 7 (:meth:`SRSArm.with_tool`).

With a tool, ``fk`` and ``jacobian`` are those of the TCP, and the solvers, ``simulate`` and
``PathFollower`` take TCP twists and TCP paths; ``flange_pose`` still gives the flange. The
singularity analysis is that of the wrist centre and does not depend on the tool.

So ``fk``, ``jacobian``, ``wrist_center``, ``elbow``, the solvers and the simulation take the
robot's joint angles and return world-frame quantities. The singularity measures (S4, S6, ...)
are those of the model angles q, the ones the paper's analysis uses. With the defaults the
mapping is the identity and is skipped, so the paper's results are bit-for-bit unchanged.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import (
    MAX_LENGTH,
    MAX_MAGNITUDE,
    as_array,
    as_pose,
    as_rows,
    as_scalar,
    as_vector,
    check_length,
    check_real,
)
from srsik.exceptions import InvalidParameterError
from srsik.model.rotations import cross, rot_y, rot_z, shoulder_rotation

_EZ = np.array([0.0, 0.0, 1.0])
_SEVEN = 7


#: Narrowest joint range (upper - lower) and smallest velocity limit accepted, rad and rad/s.
MIN_JOINT_RANGE = MIN_RATE_LIMIT = 1e-6


def _real_array(value: object, parameter: str) -> np.ndarray:
    """``value`` as a float array, or InvalidParameterError (strings, complex, bool, ragged)."""
    try:
        array = np.asarray(value)
    except (ValueError, TypeError):  # a ragged nested sequence
        raise InvalidParameterError(parameter, value, "is a ragged sequence") from None
    if array.dtype.kind not in "iuf":
        raise InvalidParameterError(parameter, value, f"must be real numbers, not {array.dtype}")
    return array.astype(float)


def _tuple7(value: object, parameter: str, default: tuple) -> tuple:
    if value is None:
        return default
    items = tuple(_real_array(value, parameter).ravel().tolist())
    if len(items) != _SEVEN:
        raise InvalidParameterError(parameter, value, "needs one entry per joint (7)")
    return items


def _matrix(value: object, parameter: str, shape: tuple[int, int]) -> np.ndarray:
    matrix = _real_array(value, parameter)
    if matrix.shape != shape or not np.all(np.abs(matrix) <= MAX_MAGNITUDE):
        raise InvalidParameterError(parameter, value, f"must be a finite {shape} matrix")
    return matrix


def _check_rotation(rotation: np.ndarray, parameter: str, value: object) -> None:
    if not (
        np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9)
        and np.isclose(np.linalg.det(rotation), 1.0, atol=1e-9)
    ):
        raise InvalidParameterError(parameter, value, "must be a rotation (orthonormal, det +1)")


def _rigid(value: object, parameter: str) -> np.ndarray:
    """A finite (4, 4) rigid transform (rotation block, last row 0 0 0 1), or the error."""
    pose = _matrix(value, parameter, (4, 4))
    _check_rotation(pose[:3, :3], parameter, value)
    if not np.allclose(pose[3], [0.0, 0.0, 0.0, 1.0]):
        raise InvalidParameterError(parameter, value, "last row must be 0 0 0 1")
    if not np.all(np.abs(pose[:3, 3]) <= MAX_LENGTH):
        raise InvalidParameterError(
            parameter, value, f"translation must be within {MAX_LENGTH:g} m"
        )
    return pose


def _rotation(value: object, parameter: str) -> np.ndarray:
    """A (3, 3) rotation matrix, or the error."""
    rotation = _matrix(value, parameter, (3, 3))
    _check_rotation(rotation, parameter, value)
    return rotation


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(row) for row in matrix.tolist())


def _joint_signs(value: object) -> tuple[int, ...]:
    """Seven entries +1 or -1 (None: all +1)."""
    signs = _tuple7(value, "joint_signs", (1,) * _SEVEN)
    if any(s not in (1, -1) for s in signs):
        raise InvalidParameterError("joint_signs", value, "entries must be +1 or -1")
    return tuple(int(s) for s in signs)


def _joint_offsets(value: object) -> tuple[float, ...]:
    """Seven finite offsets, rad (None: all 0)."""
    offsets = _tuple7(value, "joint_offsets", (0.0,) * _SEVEN)
    return tuple(check_real(o, "joint_offsets", minimum=-math.inf) for o in offsets)


def _position_limits(value: object) -> tuple[tuple[float, float], ...] | None:
    """Seven (lower, upper) pairs, rad, at least MIN_JOINT_RANGE apart (+-inf: none)."""
    if value is None:
        return None
    limits = _real_array(value, "position_limits")
    if (
        limits.shape != (_SEVEN, 2)
        or np.any(np.isnan(limits))
        or not np.all(limits[:, 1] - limits[:, 0] >= MIN_JOINT_RANGE)
        or np.any(np.isfinite(limits) & (np.abs(limits) > MAX_MAGNITUDE))
    ):
        raise InvalidParameterError(
            "position_limits",
            value,
            "needs 7 (lower, upper) pairs with lower < upper, at least 1e-6 apart (rad; "
            "+-inf for none; finite ones within +-1e100)",
        )
    return tuple((float(a), float(b)) for a, b in limits)


def _velocity_limits(value: object) -> tuple[float, ...] | None:
    """Seven rates >= MIN_RATE_LIMIT, rad/s (inf: none)."""
    if value is None:
        return None
    speeds = np.asarray(_tuple7(value, "velocity_limits", ()), dtype=float)
    if not np.all((speeds >= MIN_RATE_LIMIT) & ((speeds <= MAX_MAGNITUDE) | (speeds == np.inf))):
        raise InvalidParameterError(
            "velocity_limits",
            value,
            "entries must be >= 1e-6 rad/s (inf for none; finite ones <= 1e100)",
        )
    return tuple(float(v) for v in speeds)


def _mapping_cache(arm: SRSArm) -> dict[str, np.ndarray | None]:
    """Read-only arrays of a checked arm for the joint and frame mappings (None where the
    mapping is the identity: skipped entirely)."""
    identity_joints = arm.joint_signs == (1,) * _SEVEN and arm.joint_offsets == (0.0,) * _SEVEN
    table = None if arm.position_limits is None else np.array(arm.position_limits)
    tool = tool_offset = tool_inverse = None
    if arm.tool_pose is not None:
        tool = np.array(arm.tool_pose)
        tool_inverse = np.eye(4)
        tool_inverse[:3, :3] = tool[:3, :3].T
        tool_inverse[:3, 3] = -tool[:3, :3].T @ tool[:3, 3]
        # The TCP's offset from the flange in the model's flange frame (tip rotation applied).
        tool_offset = tool[:3, 3].copy()
        if arm.tip_rotation is not None:
            tool_offset = np.array(arm.tip_rotation) @ tool_offset
    maps = {
        "signs": None if identity_joints else np.array(arm.joint_signs, dtype=float),
        "offsets": None if identity_joints else np.array(arm.joint_offsets),
        "base": None if arm.base_pose is None else np.array(arm.base_pose),
        "tip": None if arm.tip_rotation is None else np.array(arm.tip_rotation),
        "tool": tool,
        "tool_inverse": tool_inverse,
        "tool_offset": tool_offset,
        "lower": None if table is None else table[:, 0].copy(),
        "upper": None if table is None else table[:, 1].copy(),
        "rates": None if arm.velocity_limits is None else np.array(arm.velocity_limits),
    }
    for key in ("lower", "upper", "rates", "tool", "tool_inverse", "tool_offset"):
        array = maps[key]
        if array is not None:
            array.flags.writeable = False
    return maps


@dataclass(frozen=True)
class SRSArm:
    """Immutable model of a 7-DOF S-R-S arm.

    Args:
        d_bs: Base-to-shoulder distance along the model base z axis, metres (may be 0).
        d_se: Shoulder-to-elbow length (the paper's d3), metres.
        d_ew: Elbow-to-wrist length (the paper's d5), metres.
        d_wf: Wrist-centre-to-flange length (the paper's d7), metres.
        joint_signs: Per joint, +1 or -1: the robot's joint turns along (+1) or against (-1)
            the model's axis.
        joint_offsets: Per joint, the model angle at the robot's zero, radians.
        position_limits: Per joint (lower, upper) in the robot's convention, radians (+-inf for
            a joint without limits); None for no limits at all.
        velocity_limits: Per joint maximum |rate| in rad/s (inf for none); None for no limits.
        base_pose: world_T_base, (4, 4) rigid transform (translation within 1e6 m); None for
            the identity.
        tip_rotation: rotation from the model's flange frame to the robot's flange frame,
            (3, 3); None for the identity.
        tool_pose: flange_T_tcp, the tool centre point's pose in the robot's flange frame,
            (4, 4) rigid transform, metres; None for no tool (the TCP is the flange).
        name: A label for reports.

    Valid ranges (refused otherwise, with an :class:`srsik.exceptions.InvalidParameterError`
    naming the field): lengths in [1e-6, 1e6] m (d_bs may also be 0); joint offsets within
    +-1e100 rad; finite position limits within +-1e100 rad and at least 1e-6 rad apart;
    velocity limits >= 1e-6 rad/s. Outside them products of lengths overflow or underflow.
    """

    d_bs: float = 0.0
    d_se: float = 0.45
    d_ew: float = 0.5
    d_wf: float = 0.08
    joint_signs: tuple[int, ...] = (1,) * _SEVEN
    joint_offsets: tuple[float, ...] = (0.0,) * _SEVEN
    position_limits: tuple[tuple[float, float], ...] | None = None
    velocity_limits: tuple[float, ...] | None = None
    base_pose: tuple[tuple[float, ...], ...] | None = None
    tip_rotation: tuple[tuple[float, ...], ...] | None = None
    tool_pose: tuple[tuple[float, ...], ...] | None = None
    name: str = field(default="S-R-S arm", compare=False)
    _maps: dict = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        # Store plain floats and tuples, so that equality, hashing and repr are predictable.
        set_ = object.__setattr__
        set_(self, "d_bs", check_length(self.d_bs, "d_bs", allow_zero=True))
        for name in ("d_se", "d_ew", "d_wf"):
            set_(self, name, check_length(getattr(self, name), name))
        set_(self, "joint_signs", _joint_signs(self.joint_signs))
        set_(self, "joint_offsets", _joint_offsets(self.joint_offsets))
        set_(self, "position_limits", _position_limits(self.position_limits))
        set_(self, "velocity_limits", _velocity_limits(self.velocity_limits))
        if self.base_pose is not None:
            set_(self, "base_pose", _rows(_rigid(self.base_pose, "base_pose")))
        if self.tip_rotation is not None:
            set_(self, "tip_rotation", _rows(_rotation(self.tip_rotation, "tip_rotation")))
        if self.tool_pose is not None:
            set_(self, "tool_pose", _rows(_rigid(self.tool_pose, "tool_pose")))
        if not isinstance(self.name, str):
            raise InvalidParameterError("name", self.name, "must be a str")
        self._maps.update(_mapping_cache(self))

    @classmethod
    def paper(cls) -> SRSArm:
        """The arm of the paper's section V: d3 = 0.45 m, d5 = 0.5 m, d7 = 0.08 m."""
        return cls(d_bs=0.0, d_se=0.45, d_ew=0.5, d_wf=0.08, name="paper arm")

    @classmethod
    def _preset(cls, overrides: dict[str, object], **fields: object) -> SRSArm:
        return cls(**(fields | overrides))  # type: ignore[arg-type]

    @classmethod
    def kuka_iiwa14(cls, d_wf: float = 0.126, **overrides: object) -> SRSArm:
        """KUKA LBR iiwa 14 R820.

        Lengths 0.36 / 0.42 / 0.40 m (base-A2, A2-A4, A4-A6) and 0.126 m from A6 to the flange
        face; joint axes at zero +z +y +z -y +z +y +z (stretched straight up); position
        limits +-170, +-120, +-170, +-120, +-170, +-120, +-175 deg; velocity limits 85, 85,
        100, 75, 130, 135, 135 deg/s (with rated payload).

        Sources: KUKA "LBR iiwa 7 R800, LBR iiwa 14 R820 Specification" (Spez LBR iiwa,
        sections 4.3.1-4.3.2, Fig. 4-4), as cited in Drake's ``iiwa_constants.cc``; geometry,
        axes and limits as in IFL-CAMP ``iiwa14.xacro`` and MuJoCo Menagerie ``iiwa14.xml``.

        Args:
            d_wf: Wrist centre to the tool point, metres (0.126: the flange face).
            overrides: Any other :class:`SRSArm` field (e.g. ``base_pose``).
        """
        return cls._preset(
            overrides,
            d_bs=0.36,
            d_se=0.42,
            d_ew=0.40,
            d_wf=d_wf,
            joint_signs=(1, 1, 1, -1, 1, 1, 1),
            position_limits=_symmetric_limits(170, 120, 170, 120, 170, 120, 175),
            velocity_limits=_degrees(85, 85, 100, 75, 130, 135, 135),
            name="KUKA LBR iiwa 14 R820",
        )

    @classmethod
    def kuka_iiwa7(cls, d_wf: float = 0.126, **overrides: object) -> SRSArm:
        """KUKA LBR iiwa 7 R800.

        Lengths 0.34 / 0.40 / 0.40 m and 0.126 m from A6 to the flange face; axes at zero +z
        +y +z -y +z +y +z (stretched straight up); position limits as the iiwa 14; velocity
        limits 98, 98, 100, 130, 140, 180, 180 deg/s (with rated payload).

        Sources: KUKA Spez LBR iiwa (section 4.2.2, Fig. 4-1) as transcribed in three
        independent repositories (lbr-stack ``iiwa7/joint_limits.yaml``, epfl-lasa
        ``iiwa7.xacro``, IFL-CAMP ``iiwa7.xacro``); Drake's ``iiwa7_no_collision.sdf`` agrees
        to 0.5 mm. d_se = d_ew: the folded arm puts the wrist at the shoulder (refused).
        """
        return cls._preset(
            overrides,
            d_bs=0.34,
            d_se=0.40,
            d_ew=0.40,
            d_wf=d_wf,
            joint_signs=(1, 1, 1, -1, 1, 1, 1),
            position_limits=_symmetric_limits(170, 120, 170, 120, 170, 120, 175),
            velocity_limits=_degrees(98, 98, 100, 130, 140, 180, 180),
            name="KUKA LBR iiwa 7 R800",
        )

    @classmethod
    def kuka_med7(cls, d_wf: float = 0.126, **overrides: object) -> SRSArm:
        """KUKA LBR Med 7 R800 (the medical variant of the LBR iiwa 7 R800).

        Lengths 0.34 / 0.40 / 0.40 m and 0.126 m from A6 to the flange (link_ee); axes at zero
        +z +y +z -y +z +y +z (stretched straight up); position limits +-170, +-120, +-170,
        +-120, +-170, +-120, +-175 deg; velocity limits 98, 98, 100, 130, 140, 180, 180 deg/s.

        Sources: lbr-stack ``lbr_description/urdf/med7/med7_description.xacro`` (joint origins
        A1 0.1475, A2 0.1925, A3 0.2075, A4 0.1925, A5 0.2075, A6 0.1925, A7 0.091 m, link_ee
        0.035 m) and ``med7/joint_limits.yaml`` (velocities; its position limits are set 1 deg
        inside, as it says). Not confirmed by a KUKA document: the figures are those of the
        iiwa 7 R800 specification. As for the iiwa 7, d_se = d_ew: the folded arm puts the
        wrist at the shoulder (refused).
        """
        return cls.kuka_iiwa7(d_wf, **({"name": "KUKA LBR Med 7 R800"} | overrides))

    @classmethod
    def kuka_med14(cls, d_wf: float = 0.126, **overrides: object) -> SRSArm:
        """KUKA LBR Med 14 R820 (the medical variant of the LBR iiwa 14 R820).

        Lengths 0.36 / 0.42 / 0.40 m and 0.126 m from A6 to the flange (link_ee); axes at zero
        +z +y +z -y +z +y +z; position limits +-170, +-120, +-170, +-120, +-170, +-120, +-175
        deg; velocity limits 85, 85, 100, 75, 130, 135, 135 deg/s.

        Sources: lbr-stack ``lbr_description/urdf/med14/med14_description.xacro`` (A2-A4
        0.228 + 0.192, A4-A6 0.2075 + 0.1925, A6-flange 0.091 + 0.035 m) and
        ``med14/joint_limits.yaml`` (limits, velocities); these equal the iiwa 14 R820
        specification. Not confirmed by a KUKA document; the one difference: that xacro puts
        A2 0.3595 m above the base (0.147 + 0.2125, a CAD extraction), 0.5 mm below the
        iiwa 14's 0.36 m used here.
        """
        return cls.kuka_iiwa14(d_wf, **({"name": "KUKA LBR Med 14 R820"} | overrides))

    @classmethod
    def kuka_lwr4(cls, d_wf: float = 0.078, **overrides: object) -> SRSArm:
        """KUKA LWR 4+ (the industrial DLR LWR III).

        Lengths 0.3105 / 0.40 / 0.39 m and 0.078 m from A6 to the last joint frame (the flange
        in the URDF models); axes at zero +z -y +z +y +z -y +z (stretched up); position
        limits +-170, +-120, +-170, +-120, +-170, +-120, +-170 deg.

        Velocity limits are not confirmed by a KUKA document: CentroEPiaggio ``kuka_lwr.urdf.
        xacro`` gives 110, 110, 128, 128, 204, 184, 184 deg/s and kuka-isir ``lwr.urdf.xacro``
        112.5 except 180 on A5; this preset uses the smaller of the two per joint (110, 110,
        112.5, 112.5, 180, 112.5, 112.5 deg/s). Geometry also as in Corke's Robotics Toolbox
        (after Gaz, Flacco and De Luca, ICRA 2014).
        """
        return cls._preset(
            overrides,
            d_bs=0.3105,
            d_se=0.40,
            d_ew=0.39,
            d_wf=d_wf,
            joint_signs=(1, -1, 1, 1, 1, -1, 1),
            position_limits=_symmetric_limits(170, 120, 170, 120, 170, 120, 170),
            velocity_limits=_degrees(110, 110, 112.5, 112.5, 180, 112.5, 112.5),
            name="KUKA LWR 4+",
        )

    def with_tool(self, tool_pose: ArrayLike | None) -> SRSArm:
        """This arm with a tool centre point at ``tool_pose`` = flange_T_tcp ((4, 4) rigid
        transform in the robot's flange frame, metres; it replaces any tool already set; None
        removes it).

        The returned arm's ``fk``, ``jacobian``, solvers, ``simulate`` and ``PathFollower``
        work at the TCP; its wrist centre and singularity measures are those of this arm.

        Raises:
            InvalidParameterError: ``tool_pose`` is not a finite rigid transform.
        """
        if tool_pose is None:
            return replace(self, tool_pose=None)
        rows = _rigid(tool_pose, "tool_pose").tolist()
        return replace(self, tool_pose=tuple(tuple(row) for row in rows))

    # ------------------------------------------------------------ joint convention
    def to_model(self, q: np.ndarray) -> np.ndarray:
        """Model angles q = joint_signs * theta + joint_offsets of robot angles theta ((7,) or
        (4,), validated), radians."""
        signs = self._maps["signs"]
        if signs is None:
            return q
        n = q.shape[0]
        return signs[:n] * q + self._maps["offsets"][:n]

    def rates_from_model(self, qdot: np.ndarray) -> np.ndarray:
        """Robot joint rates of model rates (the offsets do not enter), rad/s."""
        signs = self._maps["signs"]
        return qdot if signs is None else signs[: qdot.shape[0]] * qdot

    def vector_to_model(self, vector: np.ndarray) -> np.ndarray:
        """A world-frame vector (or stacked 3-vectors, e.g. a twist) in the model base frame."""
        base = self._maps["base"]
        if base is None:
            return vector
        rotation = base[:3, :3]
        return (vector.reshape(-1, 3) @ rotation).ravel()

    def vector_from_model(self, vector: np.ndarray) -> np.ndarray:
        """A model-base-frame vector (or stacked 3-vectors) in the world frame."""
        base = self._maps["base"]
        if base is None:
            return vector
        return (vector.reshape(-1, 3) @ base[:3, :3].T).ravel()

    def point_from_model(self, point: np.ndarray) -> np.ndarray:
        """A model-base-frame point in the world frame, metres."""
        base = self._maps["base"]
        return point if base is None else base[:3, :3] @ point + base[:3, 3]

    # ----------------------------------------------------------------- derived geometry
    def tool_lever(self, flange_rotation: np.ndarray) -> np.ndarray | None:
        """p_tcp - p_f in the model base frame, (3,), m, for the model flange rotation
        (``ArmState.flange_rotation``, (3, 3)); None without a tool."""
        offset = self._maps["tool_offset"]
        return None if offset is None else flange_rotation @ offset

    @property
    def shoulder(self) -> np.ndarray:
        """Shoulder centre in the world frame, shape (3,), metres."""
        return self.point_from_model(np.array([0.0, 0.0, self.d_bs]))

    @property
    def outer_reach(self) -> float:
        """Shoulder-wrist distance at full extension (S4 = 0, q4 = 0), metres."""
        return self.d_se + self.d_ew

    @property
    def inner_reach(self) -> float:
        """Shoulder-wrist distance with the arm folded (S4 = 0, q4 = pi), metres."""
        return abs(self.d_se - self.d_ew)

    def shoulder_wrist_distance(self, q4: float) -> float:
        """r_s = sqrt(d3^2 + d5^2 + 2 d3 d5 cos q4) for the model elbow angle q4, metres."""
        return math.hypot(*triangle_legs(self, as_scalar(q4, "q4")))

    def wrist_center_from_flange(self, pose: ArrayLike) -> np.ndarray:
        """Wrist centre (world, metres) of a flange pose (4, 4, world): d_wf back along the
        last joint axis.

        Raises:
            InvalidInputError: ``pose`` is not a finite rigid transform (4, 4) (rotation
                orthonormal to 1e-6, last row 0 0 0 1).
        """
        pose = as_pose(pose, "pose")
        tip = self._maps["tip"]
        axis = pose[:3, 2] if tip is None else (pose[:3, :3] @ tip.T)[:, 2]
        return pose[:3, 3] - self.d_wf * axis

    def flange_from_tcp(self, pose: ArrayLike) -> np.ndarray:
        """The flange pose T_f = T_tcp T_tool^-1 (4, 4, world, metres) of a TCP pose (what
        :meth:`fk` returns, (4, 4)); the pose itself without a tool."""
        pose = np.asarray(pose, dtype=float)
        inverse = self._maps["tool_inverse"]
        return pose if inverse is None else pose @ inverse

    def wrist_center_from_tcp(self, pose: ArrayLike) -> np.ndarray:
        """Wrist centre (world, metres) of a TCP pose (what :meth:`fk` returns, (4, 4)):
        that of the flange pose T_tcp T_tool^-1, w = p_f - d_wf z_f. Every path of the TCP
        gets its wrist-centre path from here."""
        return self.wrist_center_from_flange(self.flange_from_tcp(pose))

    # ------------------------------------------------------------ forward kinematics
    def _chain(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        """Model rotations R1, R12, R123, ... of the joint frames for model angles ``q``."""
        rotations = []
        rotation = np.eye(3)
        for i, angle in enumerate(q):
            rotation = rotation @ (rot_z(angle) if i % 2 == 0 else rot_y(angle))
            rotations.append(rotation)
        return tuple(rotations)

    def elbow(self, q: ArrayLike) -> np.ndarray:
        """Elbow centre (on the joint-4 axis) in the world frame, shape (3,), metres.

        ``q`` holds the robot's 7 joint angles or only the positioning joints 1-4, radians.
        """
        q = self.to_model(as_vector(q, "q", (7, 4)))
        model = np.array([0.0, 0.0, self.d_bs]) + self.d_se * shoulder_rotation(q)[:, 2]
        return self.point_from_model(model)

    def wrist_center(self, q: ArrayLike) -> np.ndarray:
        """Wrist centre W in the world frame, shape (3,), metres (eq. 1 plus the d_bs offset).

        ``q`` holds the robot's 7 joint angles or only the positioning joints 1-4, radians.
        """
        q = self.to_model(as_vector(q, "q", (7, 4)))
        forearm = self.d_ew * np.array([math.sin(q[3]), 0.0, math.cos(q[3])])
        model = np.array([0.0, 0.0, self.d_bs]) + shoulder_rotation(q) @ (self.d_se * _EZ + forearm)
        return self.point_from_model(model)

    def elbow_branch(self, q: ArrayLike) -> int:
        """The elbow branch of the robot's joint angles ``q`` ((7,) or (4,), rad): +1 when the
        robot's joint 4 is bent in its positive direction from the stretched arm, -1 when it is
        bent the other way, 0 on the boundary itself (S4 = 0 exactly: stretched or folded).

        It is joint_signs[3] * sign(S4) of the model angle q4 = joint_signs[3] theta4 +
        joint_offsets[3], so the same robot angles give the same branch however the
        :class:`SRSArm` was built (a preset, a URDF, mirrored joint signs). For a robot whose
        joint 4 is zero on the stretched arm (every preset) it is the sign of theta4.
        """
        q = as_vector(q, "q", (7, 4))
        s4 = math.sin(self.joint_signs[3] * float(q[3]) + self.joint_offsets[3])
        if s4 == 0.0:
            return 0
        return self.joint_signs[3] * (1 if s4 > 0.0 else -1)

    def wrist_position_ik(
        self, point: ArrayLike, elbow_sign: int = 1, q3: float = 0.0
    ) -> np.ndarray:
        """Robot joints 1-4 (4,), rad, that put the wrist centre at ``point`` (world, m), on
        the elbow branch ``elbow_sign`` (:meth:`elbow_branch`) and with the model q3 given.

        Closed form: q4 from the law of cosines |p - p_S|^2 = d3^2 + d5^2 + 2 d3 d5 C4; q1 the
        azimuth and q2 the polar angle of p - p_S minus that of the upper-arm-frame wrist
        direction (d5 S4, 0, d3 + d5 C4) turned by q3.

        Raises:
            InvalidParameterError: ``point`` outside the workspace |d3 - d5| <= r <= d3 + d5,
                a q3 whose elbow offset cannot reach it (q3 = 0 always can), or a bad
                elbow_sign.
        """
        if (
            not isinstance(elbow_sign, numbers.Integral)
            or isinstance(elbow_sign, bool)
            or (elbow_sign not in (1, -1))
        ):
            raise InvalidParameterError("elbow_sign", elbow_sign, "must be +1 or -1")
        point = as_vector(point, "point", (3,))
        base = self._maps["base"]
        relative = point - self.shoulder
        if base is not None:
            relative = base[:3, :3].T @ relative  # model base frame
        r = float(np.linalg.norm(relative))
        d3, d5 = self.d_se, self.d_ew
        c4 = (r * r - d3 * d3 - d5 * d5) / (2.0 * d3 * d5)
        if not -1.0 <= c4 <= 1.0:
            raise InvalidParameterError(
                "point",
                point,
                f"is {r:.6g} m from the shoulder, outside [{self.inner_reach:.6g},"
                f" {self.outer_reach:.6g}] m",
            )
        q4 = elbow_sign * self.joint_signs[3] * math.acos(c4)
        q3 = as_scalar(q3, "q3")
        # The wrist in the upper-arm frame after Rz(q3): (d5 S4 cos q3, d5 S4 sin q3, d3 + d5 C4).
        lateral, along = d5 * math.sin(q4), d3 + d5 * c4
        x, y = lateral * math.cos(q3), lateral * math.sin(q3)
        # Ry(q2) turns (x, y, along) in the xz-plane to (u, y, z) with z the target's height and
        # u^2 + y^2 its squared distance from the base axis (u >= 0); Rz(q1) then turns (u, y)
        # onto the target's azimuth.
        azimuth = math.atan2(relative[1], relative[0])
        planar = math.hypot(relative[0], relative[1])
        if abs(y) > planar * (1.0 + 1e-12):
            raise InvalidParameterError(
                "q3",
                q3,
                f"cannot reach this point (its distance from the base z axis, "
                f"{planar:.6g} m, is below the elbow's lateral offset {abs(y):.6g} m)",
            )
        u = math.sqrt(max(planar * planar - y * y, 0.0))
        q2 = math.atan2(u, relative[2]) - math.atan2(x, along)
        q1 = azimuth - math.atan2(y, u)
        model = np.array([q1, q2, q3, q4])
        signs = self._maps["signs"]
        if signs is None:
            return model
        return (model - self._maps["offsets"][:4]) * signs[:4]

    def fk(self, q: ArrayLike) -> np.ndarray:
        """TCP pose in the world frame, a (4, 4) homogeneous transform (metres): the flange
        pose (:meth:`flange_pose`) times the tool pose, the flange pose without a tool."""
        pose = self.flange_pose(q)
        tool = self._maps["tool"]
        return pose if tool is None else pose @ tool

    def flange_pose(self, q: ArrayLike) -> np.ndarray:
        """Flange pose in the world frame, a (4, 4) homogeneous transform (metres)."""
        q = self.to_model(as_vector(q, "q", (7,)))
        rotations = self._chain(q)
        pose = np.eye(4)
        pose[:3, :3] = rotations[6]
        pose[:3, 3] = (
            np.array([0.0, 0.0, self.d_bs])
            + self.d_se * rotations[2][:, 2]
            + self.d_ew * rotations[3][:, 2]
            + self.d_wf * rotations[6][:, 2]
        )
        tip, base = self._maps["tip"], self._maps["base"]
        if tip is not None:
            pose[:3, :3] = pose[:3, :3] @ tip
        return pose if base is None else base @ pose

    # ------------------------------------------------- many configurations at once
    def _model_chain_batch(self, q: np.ndarray) -> np.ndarray:
        """Model rotations R1, R12, ... for rows of model angles (N, k): (k, N, 3, 3)."""
        count, width = q.shape
        chain = np.empty((width, count, 3, 3))
        rotation = np.broadcast_to(np.eye(3), (count, 3, 3))
        cos, sin = np.cos(q), np.sin(q)
        for i in range(width):
            joint = np.zeros((count, 3, 3))
            c, s = cos[:, i], sin[:, i]
            if i % 2 == 0:  # about z
                joint[:, 0, 0], joint[:, 0, 1], joint[:, 1, 0], joint[:, 1, 1] = c, -s, s, c
                joint[:, 2, 2] = 1.0
            else:  # about y
                joint[:, 0, 0], joint[:, 0, 2], joint[:, 2, 0], joint[:, 2, 2] = c, s, -s, c
                joint[:, 1, 1] = 1.0
            rotation = chain[i] = rotation @ joint
        return chain

    def _model_points_batch(self, chain: np.ndarray) -> tuple[np.ndarray, ...]:
        """Shoulder, elbow, wrist centre (and flange if 7 joints), model frame, (N, 3) each."""
        count = chain.shape[1]
        shoulder = np.broadcast_to(np.array([0.0, 0.0, self.d_bs]), (count, 3))
        elbow = shoulder + self.d_se * chain[2][:, :, 2]
        wrist = elbow + self.d_ew * chain[3][:, :, 2]
        if chain.shape[0] < 7:
            return shoulder, elbow, wrist
        return shoulder, elbow, wrist, wrist + self.d_wf * chain[6][:, :, 2]

    def _rows_to_model(self, q: ArrayLike, widths: tuple[int, ...]) -> np.ndarray:
        array = as_array(q, "q", " or ".join(f"(N, {w})" for w in widths))
        width = array.shape[-1] if array.ndim == 2 and array.shape[-1] in widths else widths[0]
        rows = as_rows(q, "q", width)
        signs = self._maps["signs"]
        return rows if signs is None else signs[:width] * rows + self._maps["offsets"][:width]

    def _points_to_world(self, points: np.ndarray) -> np.ndarray:
        base = self._maps["base"]
        return points if base is None else points @ base[:3, :3].T + base[:3, 3]

    def wrist_center_batch(self, q: ArrayLike) -> np.ndarray:
        """:meth:`wrist_center` for rows of joint angles (N, 7) or (N, 4), rad: (N, 3), m."""
        model = self._rows_to_model(q, (7, 4))
        chain = self._model_chain_batch(model[:, :4])
        return self._points_to_world(self._model_points_batch(chain)[2])

    def fk_batch(self, q: ArrayLike) -> np.ndarray:
        """:meth:`fk` for rows of joint angles (N, 7), rad: TCP poses (N, 4, 4), world, m."""
        poses = self.flange_pose_batch(q)
        tool = self._maps["tool"]
        return poses if tool is None else poses @ tool

    def flange_pose_batch(self, q: ArrayLike) -> np.ndarray:
        """:meth:`flange_pose` for rows of joint angles (N, 7), rad: (N, 4, 4), world, m."""
        chain = self._model_chain_batch(self._rows_to_model(q, (7,)))
        poses = np.zeros((chain.shape[1], 4, 4))
        poses[:, 3, 3] = 1.0
        poses[:, :3, :3] = chain[6]
        poses[:, :3, 3] = self._model_points_batch(chain)[3]
        tip, base = self._maps["tip"], self._maps["base"]
        if tip is not None:
            poses[:, :3, :3] = poses[:, :3, :3] @ tip
        return poses if base is None else base @ poses

    def position_jacobian_batch(self, q: ArrayLike) -> np.ndarray:
        """:meth:`position_jacobian` for rows of joint angles (N, 7) or (N, 4), rad: (N, 3, 4)."""
        model = self._rows_to_model(q, (7, 4))
        chain = self._model_chain_batch(model[:, :4])
        shoulder, elbow, wrist = self._model_points_batch(chain)
        count = chain.shape[1]
        axes = (
            np.broadcast_to(_EZ, (count, 3)),
            chain[0][:, :, 1],
            chain[1][:, :, 2],
            chain[2][:, :, 1],
        )
        origins = (shoulder, shoulder, shoulder, elbow)
        jac = np.empty((count, 3, 4))
        for i in range(4):
            jac[:, :, i] = np.cross(axes[i], wrist - origins[i])
        signs, base = self._maps["signs"], self._maps["base"]
        if signs is not None:
            jac = jac * signs[:4]
        return jac if base is None else base[:3, :3] @ jac

    def jacobian_batch(self, q: ArrayLike) -> np.ndarray:
        """:meth:`jacobian` for rows of joint angles (N, 7), rad: (N, 6, 7), world frame (of
        the TCP with a tool)."""
        chain = self._model_chain_batch(self._rows_to_model(q, (7,)))
        shoulder, elbow, wrist, flange = self._model_points_batch(chain)
        offset = self._maps["tool_offset"]
        if offset is not None:  # the TCP, model base frame
            flange = flange + chain[6] @ offset
        count = chain.shape[1]
        identity = np.broadcast_to(np.eye(3), (count, 3, 3))
        origins = (shoulder,) * 3 + (elbow,) + (wrist,) * 3
        jac = np.empty((count, 6, 7))
        for i in range(7):
            previous = identity if i == 0 else chain[i - 1]
            axis = previous[:, :, 2] if i % 2 == 0 else previous[:, :, 1]
            jac[:, :3, i] = np.cross(axis, flange - origins[i])
            jac[:, 3:, i] = axis
        signs, base = self._maps["signs"], self._maps["base"]
        if signs is not None:
            jac = jac * signs
        if base is not None:
            rotation = base[:3, :3]
            jac[:, :3], jac[:, 3:] = rotation @ jac[:, :3], rotation @ jac[:, 3:]
        return jac

    # -------------------------------------------------------------------- Jacobians
    def _model_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian of the flange origin (the TCP with a tool) for model angles,
        model base frame."""
        rotations = self._chain(q)
        shoulder = np.array([0.0, 0.0, self.d_bs])
        elbow = shoulder + self.d_se * rotations[2][:, 2]
        wrist = elbow + self.d_ew * rotations[3][:, 2]
        flange = wrist + self.d_wf * rotations[6][:, 2]
        offset = self._maps["tool_offset"]
        if offset is not None:  # the TCP: v_tcp = v_f + omega x (p_tcp - p_f)
            flange = flange + rotations[6] @ offset
        # Joint i rotates about z of frame i-1 (odd joints) or y (even joints); axes pass
        # through the shoulder (1-3), the elbow (4) or the wrist centre (5-7).
        previous = (np.eye(3),) + rotations[:6]
        origins = (shoulder,) * 3 + (elbow,) + (wrist,) * 3
        jac = np.empty((6, 7))
        for i in range(7):
            axis = previous[i][:, 2] if i % 2 == 0 else previous[i][:, 1]
            jac[:3, i] = cross(axis, flange - origins[i])
            jac[3:, i] = axis
        return jac

    def _to_world_jacobian(self, jac: np.ndarray) -> np.ndarray:
        """Columns per robot joint rate (signs) and rows in the world frame (base rotation)."""
        signs, base = self._maps["signs"], self._maps["base"]
        if signs is not None:
            jac = jac * signs[: jac.shape[1]]
        if base is not None:
            rotation = base[:3, :3]
            jac = np.vstack([rotation @ block for block in np.split(jac, jac.shape[0] // 3)])
        return jac

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Geometric Jacobian of the flange origin, shape (6, 7), rows [linear; angular].

        Both blocks are expressed in the world frame: ``J @ qdot = [v_flange; omega_flange]``
        with v in m/s and omega in rad/s for the robot's joint rates qdot in rad/s. With a
        tool it is the TCP's: the linear rows give the velocity of the TCP point.
        """
        q = as_vector(q, "q", (7,))
        return self._to_world_jacobian(self._model_jacobian(self.to_model(q)))

    def position_jacobian(self, q: ArrayLike) -> np.ndarray:
        """J_v of eq. (2): wrist-centre velocity (world) per robot joint rate 1-4, (3, 4).

        ``q`` may hold the 7 joint angles or only joints 1-4.
        """
        q = self.to_model(as_vector(q, "q", (7, 4)))
        rotations = self._chain(q[:4])
        shoulder = np.array([0.0, 0.0, self.d_bs])
        elbow = shoulder + self.d_se * rotations[2][:, 2]
        wrist = elbow + self.d_ew * rotations[3][:, 2]
        axes = (_EZ, rotations[0][:, 1], rotations[1][:, 2], rotations[2][:, 1])
        origins = (shoulder, shoulder, shoulder, elbow)
        jac = np.column_stack([cross(a, wrist - o) for a, o in zip(axes, origins, strict=True)])
        return self._to_world_jacobian(jac)

    # ---------------------------------------------------------------------- limits
    @property
    def lower_limits(self) -> np.ndarray | None:
        """Lower joint position limits, robot convention, (7,) rad (read-only), or None."""
        return self._maps["lower"]

    @property
    def upper_limits(self) -> np.ndarray | None:
        """Upper joint position limits, robot convention, (7,) rad (read-only), or None."""
        return self._maps["upper"]

    @property
    def max_joint_rates(self) -> np.ndarray | None:
        """Joint velocity limits, (7,) rad/s (read-only), or None."""
        return self._maps["rates"]


def _degrees(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


def _symmetric_limits(*degrees: float) -> tuple[tuple[float, float], ...]:
    return tuple((-math.radians(d), math.radians(d)) for d in degrees)


def triangle_legs(arm: SRSArm, q4: float) -> tuple[float, float]:
    """(d3 + d5 C4, d5 S4): the shoulder-wrist vector in the upper-arm frame {3}, metres.

    d3 + d5 C4 is evaluated as (d3 - d5) + 2 d5 cos^2(q4/2), which keeps full relative
    accuracy near the folded arm q4 = +-pi, where the direct form cancels when d3 ~ d5.
    """
    half = math.cos(0.5 * q4)
    return (arm.d_se - arm.d_ew) + 2.0 * arm.d_ew * half * half, arm.d_ew * math.sin(q4)


def check_arm(arm: object) -> None:
    """Check that ``arm`` is an :class:`SRSArm`."""
    if not isinstance(arm, SRSArm):
        raise InvalidParameterError("arm", arm, "must be an srsik.SRSArm")
