"""Import an S-R-S arm from MuJoCo's MJCF (``srsik.from_mjcf``), through the ``mujoco`` package
(optional extra ``mujoco``).

MuJoCo compiles the description (defaults, ``childclass``, quaternions or Euler angles, ...)
into an ``MjModel``; its kinematics at the zero configuration give what the URDF importer reads
from a URDF: each joint's axis and anchor point, and the tip pose, in the base body's frame.
The S-R-S checks, the tolerances, the derivation of the arm and the idealisation report are
:mod:`srsik.model.chain`'s, shared with the URDF importer, so the two importers accept and
refuse the same chains.

The chain runs from ``base_body`` down the body tree to the tip (a site, or a body), and must
hold exactly seven hinge joints; a slide, ball or free joint in it is refused, and so is a
joint equality constraint (a coupled joint, MuJoCo's form of a URDF mimic joint) or a connect /
weld constraint on a body of the chain (a closed loop). Joint angles are MuJoCo's ``qpos`` of the
seven hinges (measured from the ``ref`` pose, which is where ``qpos`` = 0 puts the bodies).
Joint ranges become the position limits (none where a joint is not limited); MJCF holds no
joint velocity limits, so the arm has none unless ``velocity_limits=`` gives them.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from srsik.exceptions import (
    InvalidParameterError,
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
    is_xml_text,
    read_source,
)


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise ImportError("from_mjcf needs mujoco: pip install 'srsik[mujoco]'") from error
    return mujoco


def _model(source: object) -> Any:
    """An MjModel from a model, a file path or the MJCF XML text."""
    mujoco = _mujoco()
    if isinstance(source, mujoco.MjModel):
        return source
    data, label = read_source(source, "MJCF")
    check_xml(data, label, "mujoco", "MJCF")
    is_text = isinstance(source, str) and is_xml_text(source)
    try:
        if is_text:
            return mujoco.MjModel.from_xml_string(source)
        return mujoco.MjModel.from_xml_path(str(source))  # includes resolve from its folder
    except Exception as error:  # MuJoCo's compiler reports every problem as ValueError
        raise RobotDescriptionError(
            "source", label, f"is not a model MuJoCo compiles ({error})"
        ) from error


def _name(model: Any, kind: Any, index: int) -> str:
    return str(_mujoco().mj_id2name(model, kind, index) or f"#{index}")


def _names(model: Any, kind: Any, count: int) -> list[str]:
    mujoco = _mujoco()
    return [n for n in (mujoco.mj_id2name(model, kind, i) for i in range(count)) if n]


def _find(model: Any, base_body: object, tip: object) -> tuple[int, int, int | None]:
    """Ids of the base body, of the tip's body, and of the tip site (None: the tip is a body)."""
    mujoco = _mujoco()
    body, site = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE
    for parameter, value in (("base_body", base_body), ("tip_site_or_body", tip)):
        if not isinstance(value, str):
            raise InvalidParameterError(parameter, value, "must be a body or site name (str)")
    base = mujoco.mj_name2id(model, body, base_body)
    if base < 0:
        raise InvalidParameterError(
            "base_body", base_body, f"not a body of the model ({_names(model, body, model.nbody)})"
        )
    tip_site = mujoco.mj_name2id(model, site, tip)
    if tip_site >= 0:
        return base, int(model.site_bodyid[tip_site]), tip_site
    tip_body = mujoco.mj_name2id(model, body, tip)
    if tip_body < 0:
        raise InvalidParameterError(
            "tip_site_or_body",
            tip,
            f"neither a site ({_names(model, site, model.nsite)}) nor a body of the model",
        )
    return base, tip_body, None


def _chain_bodies(model: Any, base: int, tip_body: int, tip: str) -> list[int]:
    """Bodies below ``base`` down to ``tip_body``, top first."""
    bodies = []
    body = tip_body
    while body != base:
        if body == 0:  # reached the world body without passing the base
            raise InvalidParameterError(
                "tip_site_or_body",
                tip,
                f"not below the base body {_name(model, _mujoco().mjtObj.mjOBJ_BODY, base)!r}",
            )
        bodies.append(body)
        body = int(model.body_parentid[body])
    return bodies[::-1]


def _refuse_constraints(model: Any, joint_ids: list[int], bodies: list[int]) -> None:
    """Joint couplings (a coupled joint) and connect/weld constraints on the chain (a loop)."""
    mujoco = _mujoco()
    kinds = mujoco.mjtEq
    for k in range(model.neq):
        kind = int(model.eq_type[k])
        objects = (int(model.eq_obj1id[k]), int(model.eq_obj2id[k]))
        label = _name(model, mujoco.mjtObj.mjOBJ_EQUALITY, k)
        if kind == int(kinds.mjEQ_JOINT) and any(o in joint_ids for o in objects):
            names = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, o) for o in objects if o >= 0]
            raise RobotDescriptionError(
                "source",
                label,
                f"equality constraint {label!r} couples joint(s) {names} of the chain; a "
                "coupled joint is not an independent joint of an S-R-S arm",
            )
        if kind in (int(kinds.mjEQ_CONNECT), int(kinds.mjEQ_WELD)) and (
            model.eq_objtype[k] == mujoco.mjtObj.mjOBJ_BODY
        ):
            if any(o in bodies for o in objects):
                raise RobotDescriptionError(
                    "source",
                    label,
                    f"equality constraint {label!r} ties a body of the chain: a closed loop",
                )


def _hinges(model: Any, bodies: list[int], base_body: str, tip: str) -> list[int]:
    """Ids of the chain's joints: seven hinges, else the error."""
    mujoco = _mujoco()
    joint_ids = [
        j
        for b in bodies
        for j in range(int(model.body_jntadr[b]), int(model.body_jntadr[b] + model.body_jntnum[b]))
    ]
    for j in joint_ids:
        if int(model.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE):
            kind = mujoco.mjtJoint(int(model.jnt_type[j])).name.removeprefix("mjJNT_").lower()
            raise RobotDescriptionError(
                "source",
                _name(model, mujoco.mjtObj.mjOBJ_JOINT, j),
                f"joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r} is a {kind} joint; an "
                "S-R-S arm has hinge joints only",
            )
    if len(joint_ids) != 7:
        raise InvalidParameterError(
            "tip_site_or_body",
            tip,
            f"the chain from {base_body!r} holds {len(joint_ids)} hinge joints; an S-R-S arm has 7",
        )
    return joint_ids


def _hinge(model: Any, data: Any, j: int, local: Any) -> ChainJoint:
    """Hinge ``j`` at the computed kinematics ``data``; ``local`` maps world points to the
    base body's frame."""
    mujoco = _mujoco()
    axis = local(data.xaxis[j], vector=True)
    limited = bool(model.jnt_limited[j])
    lower, upper = (float(v) for v in model.jnt_range[j]) if limited else (None, None)
    name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
    if limited and not lower < upper:  # type: ignore[operator]
        raise RobotDescriptionError("source", name, f"joint range {lower} >= {upper}")
    return ChainJoint(
        name=name,
        axis=axis / np.linalg.norm(axis),
        point=local(data.xanchor[j]),
        lower=lower,
        upper=upper,
        velocity=None,
    )


def _chain(model: Any, base_body: str, tip: str) -> tuple[list[ChainJoint], np.ndarray, list[int]]:
    """The chain's 7 hinges (axes and anchors at qpos = 0, base-body frame), the tip pose
    there, and the hinges' qpos addresses."""
    mujoco = _mujoco()
    base, tip_body, tip_site = _find(model, base_body, tip)
    bodies = _chain_bodies(model, base, tip_body, tip)
    joint_ids = _hinges(model, bodies, base_body, tip)
    _refuse_constraints(model, joint_ids, bodies)
    data = mujoco.MjData(model)
    addresses = [int(model.jnt_qposadr[j]) for j in joint_ids]
    data.qpos[:] = model.qpos0
    data.qpos[addresses] = 0.0
    mujoco.mj_kinematics(model, data)
    base_rotation = data.xmat[base].reshape(3, 3)
    base_origin = data.xpos[base]

    def local(point: np.ndarray, vector: bool = False) -> np.ndarray:
        if vector:
            return base_rotation.T @ point
        return base_rotation.T @ (np.asarray(point, dtype=float) - base_origin)

    joints = [_hinge(model, data, j, local) for j in joint_ids]
    tip_pose = np.eye(4)
    if tip_site is None:
        tip_pose[:3, :3] = base_rotation.T @ data.xmat[tip_body].reshape(3, 3)
        tip_pose[:3, 3] = local(data.xpos[tip_body])
    else:
        tip_pose[:3, :3] = base_rotation.T @ data.site_xmat[tip_site].reshape(3, 3)
        tip_pose[:3, 3] = local(data.site_xpos[tip_site])
    values = [tip_pose] + [j.point for j in joints] + [j.axis for j in joints]
    if not all(np.all(np.isfinite(v)) for v in values):
        raise RobotDescriptionError(
            "source", tip, "the model's kinematics at qpos = 0 are not finite (a NaN in the model)"
        )
    return joints, tip_pose, addresses


def qpos_addresses(model: Any, base_body: str, tip_site_or_body: str) -> list[int]:
    """Where the chain's seven joint angles sit in MuJoCo's ``qpos`` (in the arm's order)."""
    return _chain(model, base_body, tip_site_or_body)[2]


def from_mjcf(
    source: Any,
    base_body: str,
    tip_site_or_body: str,
    *,
    length_tolerance: float = LENGTH_TOLERANCE,
    angle_tolerance: float = ANGLE_TOLERANCE,
    velocity_limits: Sequence[float] | np.ndarray | None = None,
    name: str | None = None,
) -> SRSArm:
    """An :class:`SRSArm` equivalent to the MJCF chain ``base_body`` -> ``tip_site_or_body``.

    The returned arm takes MuJoCo's joint angles (the seven hinges' ``qpos``, in chain order;
    :func:`qpos_addresses` says where they are) and gives results in the base body's frame.

    Args:
        source: An ``mujoco.MjModel``, an MJCF file path, or the MJCF XML text (a string
            starting with ``<``).
        base_body: The body the arm is mounted on (``"world"`` for the world frame).
        tip_site_or_body: The flange frame: a site's name, else a body's.
        length_tolerance, angle_tolerance: As in :func:`srsik.from_urdf` (m, rad).
        velocity_limits: 7 joint rates, rad/s (inf for none). MJCF has none: without this
            argument the arm has no velocity limits and a
            :class:`~srsik.exceptions.PlaceholderVelocityWarning` says so.
        name: Label of the arm (default: the model's name).

    Raises:
        NotSRSError: an S-R-S condition fails by more than its tolerance.
        RobotDescriptionError: a missing file, XML MuJoCo does not compile, a non-hinge joint
            in the chain, a coupled joint, a loop.
        InvalidParameterError: unknown names, no chain, not 7 hinges, bad tolerances or
            velocity limits.
    """
    tolerances = check_tolerances(length_tolerance, angle_tolerance, None)
    override = check_velocity_override(velocity_limits)
    model = _model(source)
    joints, tip_pose, _ = _chain(model, base_body, tip_site_or_body)
    label = bytes(model.names).split(b"\0", 1)[0].decode() or "MJCF arm"
    arm = arm_from_chain(
        joints,
        tip_pose,
        tolerances,
        name=name or label,
        tip_argument=("tip_site_or_body", tip_site_or_body),
        velocity_limits=override,
    )
    if override is None:  # an arm without rate limits would run a real robot at any speed
        warnings.warn(
            PlaceholderVelocityWarning(
                tuple(joint.name for joint in joints),
                (math.inf,) * 7,
                "none: MJCF carries no joint velocity limits",
            ),
            stacklevel=2,
        )
    return arm


__all__ = ["from_mjcf", "qpos_addresses"]
