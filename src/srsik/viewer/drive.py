"""Live drive: move a model arm towards a target TCP pose through a velocity-level IK step.

The viewer's draggable gizmo and arm-angle slider set a :class:`Drive`'s target; each control
period :meth:`Drive.update` turns the pose error into a TCP twist (proportional, speed-capped)
and hands it to a step function ``step(q, twist) -> q_next`` (robot angles, rad; base-frame
twist [v (m/s); omega (rad/s)]). Any object of that shape plugs in, for example a streaming
servo through :func:`servo_step` (:func:`servo_drive`: the :class:`srsik.Servo` that
``srsik view --drive`` uses). :class:`SolverStep` is one explicit Euler step of the
singularity-consistent solver's joint rates (``srsik.motion.integrator.euler_step``), so a
target beyond the elbow boundary pushes the arm through S4 = 0 as the solver does.

Nothing here talks to a robot: the drive only returns joint angles to draw.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_pose, as_vector, check_real
from srsik.exceptions import InvalidParameterError, SrsikError
from srsik.model.arm import SRSArm, check_arm
from srsik.model.arm_angle import arm_angle_feedback
from srsik.motion.following import pose_error
from srsik.motion.integrator import euler_step
from srsik.servo import Servo
from srsik.solvers.singularity_consistent import SingularityConsistentSolver

#: The control period of :func:`servo_drive`'s servo, s.
SERVO_DT = 0.001


class StepFunction(Protocol):
    """``step(q, twist) -> q_next``: robot joint angles (7,) rad after one control period for
    the TCP twist (6,) [v m/s; omega rad/s], world frame."""

    def __call__(self, q: np.ndarray, twist: np.ndarray) -> np.ndarray: ...


class SolverStep:
    """One Euler step of ``dt`` (s) of ``solver.solve(q, twist).qdot``; an optional arm-angle
    rate (rad/s) is passed to solvers that take ``arm_angle_rate``."""

    def __init__(self, solver: Any, dt: float) -> None:
        if not callable(getattr(solver, "solve", None)):
            raise InvalidParameterError("solver", solver, "must have a solve(q, twist) method")
        self.solver = solver
        self.dt = check_real(dt, "dt", minimum=0.0, maximum=1.0, unit=" s")
        parameters = inspect.signature(solver.solve).parameters
        self.takes_arm_angle_rate = "arm_angle_rate" in parameters

    def __call__(
        self, q: np.ndarray, twist: np.ndarray, arm_angle_rate: float | None = None
    ) -> np.ndarray:
        if arm_angle_rate is not None and self.takes_arm_angle_rate:
            solution = self.solver.solve(q, twist, arm_angle_rate=arm_angle_rate)
        else:
            solution = self.solver.solve(q, twist)
        return euler_step(np.asarray(q, dtype=float), self.dt, solution.qdot)


class _ServoStep:
    """:func:`servo_step`'s step function."""

    def __init__(self, servo: Any) -> None:
        self.servo = servo
        dt = getattr(servo, "dt", None)
        self.dt = None if dt is None else check_real(dt, "servo.dt", minimum=0.0, unit=" s")
        parameters = inspect.signature(servo.step).parameters
        self.takes_arm_angle_rate = "arm_angle_rate" in parameters

    def __call__(
        self, q: np.ndarray, twist: np.ndarray, arm_angle_rate: float | None = None
    ) -> np.ndarray:
        if arm_angle_rate is not None and self.takes_arm_angle_rate:
            result = self.servo.step(q, twist, arm_angle_rate=arm_angle_rate)
        else:
            result = self.servo.step(q, twist)
        return np.asarray(result.q_next, dtype=float)


def servo_step(servo: Any) -> StepFunction:
    """A step function of a streaming servo whose ``step(q, twist)`` returns an object with
    ``q_next`` (rad, (7,)); an arm-angle rate is passed on where its ``step`` takes
    ``arm_angle_rate``. Its control period is the servo's ``dt`` (s) where it has one."""
    if not callable(getattr(servo, "step", None)):
        raise InvalidParameterError("servo", servo, "must have a step(q, twist) method")
    return _ServoStep(servo)


def _check_cap(value: float, name: str, unit: str) -> float:
    """A speed cap: a real number >= 0 (inf: no cap)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidParameterError(name, value, "must be a real number")
    if not float(value) >= 0.0:  # NaN fails too
        raise InvalidParameterError(name, value, f"must be >= 0{unit} (inf: no cap)")
    return float(value)


def pose_twist(
    current: ArrayLike, target: ArrayLike, gain: float, max_speed: float, max_turn: float
) -> np.ndarray:
    """The TCP twist (6,), world frame, that closes the pose error from ``current`` to
    ``target`` ((4, 4) each, m; :func:`srsik.motion.following.pose_error`) at the rate
    ``gain`` (1/s, >= 0), its linear part capped at ``max_speed`` (m/s) and its angular part
    at ``max_turn`` (rad/s), both >= 0 (inf: no cap)."""
    current, target = as_pose(current, "current"), as_pose(target, "target")
    gain = check_real(gain, "gain", minimum=0.0, allow_minimum=True, unit=" 1/s")
    caps = (_check_cap(max_speed, "max_speed", " m/s"), _check_cap(max_turn, "max_turn", " rad/s"))
    twist = gain * pose_error(target, current)
    for part, cap in zip((twist[:3], twist[3:]), caps, strict=True):
        norm = float(np.linalg.norm(part))
        if norm > cap:
            part *= cap / norm
    return twist


def servo_drive(
    arm: SRSArm, *, gain: float = 4.0, max_speed: float = 0.3, max_turn: float = 1.0
) -> Drive:
    """The live drive of ``srsik view --drive``: a :class:`Drive` through
    :func:`servo_step` of ``srsik.Servo(SingularityConsistentSolver(arm, n=4),
    dt=SERVO_DT)`` (the servo's time scaling keeps every joint inside its rate and
    acceleration limits); ``gain``, ``max_speed``, ``max_turn``: as for :class:`Drive`.

    An arm without finite velocity limits (``SRSArm.paper()``) has nothing for the servo to
    scale against: it gets the :class:`SolverStep` drive at 10 ms instead."""
    check_arm(arm)
    limits = arm.max_joint_rates
    if limits is None or not np.all(np.isfinite(limits)):
        return Drive(arm, gain=gain, max_speed=max_speed, max_turn=max_turn)
    servo = Servo(SingularityConsistentSolver(arm, n=4), dt=SERVO_DT)
    return Drive(arm, servo_step(servo), gain=gain, max_speed=max_speed, max_turn=max_turn)


class Drive:
    """The arm ``arm`` driven towards a target TCP pose and, where the step function takes
    it, a target arm angle.

    Args:
        step: a :class:`StepFunction` (default: :class:`SolverStep` of a
            :class:`SingularityConsistentSolver` with ``dt``).
        dt: the control period, s: one :meth:`update` stands for ``dt`` of time. Default:
            the step's own ``dt`` (a :class:`SolverStep` or :func:`servo_step` has one), else
            0.01; a ``dt`` other than the step's is refused.
        gain: pose-error gain, 1/s; max_speed: m/s; max_turn: rad/s (inf: no cap).
    """

    def __init__(
        self,
        arm: SRSArm,
        step: StepFunction | Callable[..., np.ndarray] | None = None,
        *,
        dt: float | None = None,
        gain: float = 4.0,
        max_speed: float = 0.3,
        max_turn: float = 1.0,
    ) -> None:
        check_arm(arm)
        self.arm = arm
        self.gain = check_real(gain, "gain", minimum=0.0, unit=" 1/s")
        self.max_speed = _check_cap(max_speed, "max_speed", " m/s")
        self.max_turn = _check_cap(max_turn, "max_turn", " rad/s")
        if step is not None and not callable(step):
            raise InvalidParameterError("step", step, "must be callable as step(q, twist)")
        own = getattr(step, "dt", None)
        if dt is None:
            dt = 0.01 if own is None else own
        self.dt = check_real(dt, "dt", minimum=0.0, maximum=1.0, unit=" s")
        if own is not None and not math.isclose(self.dt, float(own), rel_tol=1e-12):
            raise InvalidParameterError("dt", dt, f"must be the step's own dt, {own:g} s")
        if step is None:
            step = SolverStep(SingularityConsistentSolver(arm, n=2), self.dt)
        self.step: Callable[..., np.ndarray] = step
        self.target: np.ndarray | None = None
        self.arm_angle_target: float | None = None
        self.arm_angle_elbow = 1

    def set_target(self, pose: ArrayLike) -> None:
        """The TCP pose (4, 4), world, m, to move to."""
        self.target = as_pose(pose, "pose")

    def set_arm_angle(self, psi: float | None, elbow: int = 1) -> None:
        """The arm angle (rad) to hold, taken on elbow branch ``elbow`` (+1 or -1,
        ``arm.elbow_branch``); None: no hold."""
        if isinstance(elbow, bool) or elbow not in (1, -1):
            raise InvalidParameterError("elbow", elbow, "must be +1 or -1")
        self.arm_angle_target = None if psi is None else check_real(psi, "psi", minimum=-math.inf)
        self.arm_angle_elbow = int(elbow)

    @property
    def steers_arm_angle(self) -> bool:
        """Whether the step function takes an arm-angle rate."""
        return bool(getattr(self.step, "takes_arm_angle_rate", False))

    def update(self, q: ArrayLike) -> np.ndarray:
        """The joint angles (7,), rad, one control period after ``q`` (rad, (7,))."""
        q = as_vector(q, "q", (7,))
        target = self.arm.fk(q) if self.target is None else self.target
        twist = pose_twist(self.arm.fk(q), target, self.gain, self.max_speed, self.max_turn)
        if self.arm_angle_target is not None and self.steers_arm_angle:
            try:
                rate = arm_angle_feedback(
                    self.arm, q, self.arm_angle_target, 2.0, target_elbow=self.arm_angle_elbow
                )
            except SrsikError:  # psi undefined here (elbow straight): no arm-angle request
                rate = 0.0
            q_next = self.step(q, twist, arm_angle_rate=rate)
        else:
            q_next = self.step(q, twist)
        return np.array(as_vector(q_next, "step(q, twist)", (7,)))
