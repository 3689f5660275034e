"""A run as the viewer plays it: joint angles over time, the commanded path and the readouts.

A :class:`Timeline` is built from a :class:`srsik.motion.simulation.Trajectory` or a
:class:`srsik.motion.following.FollowRun` and the arm that made it (neither keeps its arm).
The readouts are computed from the joint angles with the model's own functions, so a run
from any solver is read the same way: S4 (sin of the model's q4), the arm angle psi
(:func:`srsik.model.arm_angle.arm_angle`; NaN where it is undefined: the elbow straight or
folded, the wrist on the joint-1 axis), the smallest singular value of the 6 x 7 Jacobian and
each joint's rate against its limit.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.arm_angle import arm_angle
from srsik.motion.following import FollowRun
from srsik.motion.simulation import Trajectory
from srsik.viewer.meshes import UrdfGeometry


def _rows(value: ArrayLike, name: str, width: int | None, count: int | None) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    ndim = 1 if width is None else 2
    if array.ndim != ndim or (width is not None and array.shape[1] != width):
        shape = "(N,)" if width is None else f"(N, {width})"
        raise InvalidParameterError(name, array.shape, f"must have the shape {shape}")
    if count is not None and array.shape[0] != count:
        raise InvalidParameterError(name, array.shape, f"must have {count} rows (one per sample)")
    return array


@dataclass(frozen=True, eq=False)
class Timeline:
    """N samples of a run of ``arm``.

    Attributes:
        arm: the arm that made the run.
        time: (N,) s, increasing.
        q: (N, 7) robot joint angles, rad; qdot: (N, 7) joint rates, rad/s.
        scale: (N,) the scale b the solver applied (1: the command at full speed).
        commanded: (M, 3) TCP positions of the commanded path, world, m (M may be 0).
        label: a title for the viewer.
        urdf: the :class:`~srsik.viewer.meshes.UrdfGeometry` whose meshes draw the arm, or
            None (capsules).
    """

    arm: SRSArm
    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    scale: np.ndarray
    commanded: np.ndarray
    label: str = "run"
    urdf: UrdfGeometry | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        check_arm(self.arm)
        time = _rows(self.time, "time", None, None)
        if time.shape[0] < 1 or not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
            raise InvalidParameterError("time", time.shape, "must be finite and increasing")
        count = time.shape[0]
        set_ = object.__setattr__
        set_(self, "time", time)
        set_(self, "q", _rows(self.q, "q", 7, count))
        set_(self, "qdot", _rows(self.qdot, "qdot", 7, count))
        set_(self, "scale", _rows(self.scale, "scale", None, count))
        set_(self, "commanded", _rows(self.commanded, "commanded", 3, None))
        for name in ("q", "qdot", "scale", "commanded"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise InvalidParameterError(name, "non-finite", "must be finite")
        if not isinstance(self.label, str):
            raise InvalidParameterError("label", self.label, "must be a str")
        if self.urdf is not None:
            if not isinstance(self.urdf, UrdfGeometry):
                raise InvalidParameterError(
                    "urdf", type(self.urdf).__name__, "must be a srsik.viewer.UrdfGeometry or None"
                )
            self.urdf.check_arm(self.arm)

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def _memo(self, key: str, compute: Callable[[], np.ndarray]) -> np.ndarray:
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    @property
    def tcp(self) -> np.ndarray:
        """(N, 3) TCP positions reached, world, m (``arm.fk``): the achieved trail."""
        return self._memo("tcp", lambda: self.arm.fk_batch(self.q)[:, :3, 3])

    @property
    def wrist(self) -> np.ndarray:
        """(N, 3) wrist centres, world, m."""
        return self._memo("wrist", lambda: self.arm.wrist_center_batch(self.q))

    @property
    def s4(self) -> np.ndarray:
        """(N,) S4 = sin of the model's q4 (0 on the elbow boundary)."""
        sign, offset = self.arm.joint_signs[3], self.arm.joint_offsets[3]
        return self._memo("s4", lambda: np.sin(sign * self.q[:, 3] + offset))

    @property
    def arm_angle(self) -> np.ndarray:
        """(N,) the arm angle psi, rad, NaN where it is undefined."""
        return self._memo("psi", lambda: np.array([arm_angle_or_nan(self.arm, q) for q in self.q]))

    @property
    def sigma_min(self) -> np.ndarray:
        """(N,) the smallest singular value of the 6 x 7 Jacobian (m/rad for the linear rows)."""
        return self._memo(
            "sigma",
            lambda: np.linalg.svd(self.arm.jacobian_batch(self.q), compute_uv=False)[:, -1],
        )

    @property
    def rate_ratio(self) -> np.ndarray:
        """(N, 7) |qdot| over each joint's rate limit (1: at the limit); NaN for a joint
        without a limit."""
        limits = self.arm.max_joint_rates
        if limits is None:
            return np.full(self.qdot.shape, np.nan)
        limits = np.asarray(limits, dtype=float)
        bounded = np.where(np.isfinite(limits), limits, np.nan)
        return np.abs(self.qdot) / bounded

    def frames(self, count: int) -> np.ndarray:
        """Indices of at most ``count`` samples spread evenly over the run (first and last
        included), for playback."""
        if isinstance(count, bool) or not isinstance(count, numbers.Integral) or count < 2:
            raise InvalidParameterError("count", count, "must be an integer >= 2")
        count = int(count)
        n = len(self)
        if n <= count:
            return np.arange(n)
        return np.unique(np.round(np.linspace(0, n - 1, count)).astype(int))

    @classmethod
    def from_run(
        cls,
        run: Trajectory | FollowRun,
        arm: SRSArm,
        commanded: ArrayLike | None = None,
        label: str | None = None,
    ) -> Timeline:
        """The timeline of a ``run`` of ``arm``. ``commanded``: (M, 3) TCP positions of the
        commanded path (world, m), or a flange path (an object with ``pose(s)``, ``s_start``
        and ``s_end``, e.g. the one a :class:`PathFollower` followed: 200 samples of its
        origin); by default, for a :class:`Trajectory` with a 6-vector command, the TCP path
        the command would draw from the start (the twist's linear part integrated by the
        trapezoid rule), else none."""
        if isinstance(run, Trajectory):
            scale = run.scale
            name = run.solver_name
        elif isinstance(run, FollowRun):
            scale = run.scale
            name = "path follower"
        else:
            raise InvalidParameterError(
                "run", type(run).__name__, "must be a Trajectory or FollowRun"
            )
        check_arm(arm)
        if commanded is None:
            commanded = _integrated_command(run, arm)
        elif all(hasattr(commanded, name) for name in ("pose", "s_start", "s_end")):
            path: Any = commanded
            samples = np.linspace(float(path.s_start), float(path.s_end), 200)
            commanded = np.array([np.asarray(path.pose(s))[:3, 3] for s in samples])
        return cls(
            arm=arm,
            time=run.time,
            q=run.q,
            qdot=run.qdot,
            scale=scale,
            commanded=np.asarray(commanded, dtype=float),
            label=name if label is None else label,
        )


def arm_angle_or_nan(arm: SRSArm, q: np.ndarray) -> float:
    """The arm angle psi (rad) at ``q`` ((7,), rad), NaN where it is undefined."""
    try:
        return arm_angle(arm, q)
    except InvalidInputError:
        return float("nan")


def _integrated_command(run: Trajectory | FollowRun, arm: SRSArm) -> np.ndarray:
    """The TCP path a Trajectory's twist command draws from its first sample, (N, 3), m."""
    if not isinstance(run, Trajectory) or run.command.shape[1] != 6 or len(run) < 2:
        return np.zeros((0, 3))
    velocity = run.command[:, :3]
    steps = 0.5 * (velocity[1:] + velocity[:-1]) * np.diff(run.time)[:, None]
    start = arm.fk(run.q[0])[:3, 3]
    return start + np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
