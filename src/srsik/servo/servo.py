"""The streaming servo: :class:`Servo` turns a stream of twists into joint rates and position
commands at a fixed control period, with the direction the solver's, exact for a
singularity-consistent solver (``docs/servo.md``)."""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik import _kernels as compiled
from srsik._kernels import servo_layout as L
from srsik._validation import as_vector, check_real
from srsik.exceptions import InvalidParameterError
from srsik.method.scaling import region_threshold
from srsik.model.arm import SRSArm
from srsik.servo.boundary import BOUNDARIES, inward_keep, slide_cut, slide_fade
from srsik.servo.cycle import servo_cycle
from srsik.servo.frames import FRAMES, tcp_twist
from srsik.servo.step import ServoStep
from srsik.solvers.singularity_consistent import PositioningSolver

#: Without ``acceleration_limits``: each joint reaches its velocity limit from rest in this
#: time (s). KUKA publishes no joint acceleration figures for the iiwa; this is a default.
DEFAULT_RAMP_TIME = 0.2
#: Smallest default hold margin: the model elbow angle |q4| (rad) at which an outward command
#: stops, unless the solver's SC region reaches farther (then its edge, :func:`hold_margin_for`).
HOLD_MARGIN = 0.1
#: Default gain (1/s) of the exponential approach to the hold margin.
HOLD_GAIN = 20.0
#: Default half-width (rad) of the slide band at the hold: a command within it of tangential
#: slides along the hold sphere at full speed, within twice it at a speed fading to the hold's.
HOLD_SLIDE_ANGLE = math.radians(3.0)
#: Default margin (rad) kept from each position limit by the braking-distance bound.
POSITION_MARGIN = math.radians(0.5)

_ndarray, _float64, _shape7, _shape6 = np.ndarray, np.dtype(np.float64), (7,), (6,)
_empty, _OUTPUT_SIZE = np.empty, L.OUTPUT_SIZE


def _positive_vector(value: object, name: str, count: int) -> np.ndarray:
    """A scalar (broadcast) or a (count,) vector of finite values > 0."""
    scalar = np.ndim(value) == 0  # type: ignore[arg-type]
    if scalar and not isinstance(value, (bool, np.bool_, str, bytes)):
        value = [value] * count  # a Python or NumPy scalar
    vector = as_vector(value, name, (count,))  # type: ignore[arg-type]
    if np.any(vector <= 0.0):
        raise InvalidParameterError(name, value, "every entry must be > 0")
    return vector


def _checked_solver(solver: object) -> SRSArm:
    """The arm of ``solver``, a solver of the full chain (flange twist (6,) in, 7 rates out)."""
    arm = getattr(solver, "arm", None)
    if not isinstance(arm, SRSArm) or not callable(getattr(solver, "solve", None)):
        raise InvalidParameterError("solver", solver, "must be an srsik solver with an arm")
    if isinstance(solver, PositioningSolver) or getattr(solver, "subchain", "full") != "full":
        raise InvalidParameterError(
            "solver",
            solver,
            "must solve for the flange twist (6,) of all seven joints, not the positioning "
            "subchain's wrist velocity",
        )
    return arm


def hold_margin_for(solver: object) -> float:
    """The default hold margin (rad, model |q4|) for ``solver``: the edge of a
    singularity-consistent solver's SC region, pi / 2^(n+1), where its scale b reaches 1, but
    at least :data:`HOLD_MARGIN`; :data:`HOLD_MARGIN` for any other solver. Inside the region
    b < 1 slows every motion (0.39 at |q4| = 0.1 for n = 2), so a hold inside it would make
    the arm crawl along the hold."""
    n = getattr(solver, "n", None)
    if getattr(solver, "rule", None) != "singularity_consistent" or not isinstance(n, int):
        return HOLD_MARGIN
    return max(HOLD_MARGIN, math.asin(region_threshold(n)))


class Servo:
    """Joint rates for a stream of twists, one :meth:`step` per control period.

    Each cycle the solver gives the rates u for the full command at q (its scale b, its
    limits' kappa); the servo applies the elbow ``boundary`` rule, scales the whole motion by
    one lambda in [0, 1] into the acceleration, velocity and braking-distance bounds (the
    direction stays the solver's: the command's for an SC solver, else reported by
    ``SOLVER_INEXACT``) and integrates q_next = q + dt qdot (``docs/servo.md``).

    Args:
        solver: Any srsik solver of the full chain (``solve(q, twist) -> Solution``, twist
            (6,)), normally a ``SingularityConsistentSolver`` with limits; the servo follows
            its backend. A positioning-subchain solver is refused.
        dt: The control period, s (> 0).
        acceleration_limits: rad/s^2 per joint, (7,) or one number; None: each joint reaches
            its velocity limit in :data:`DEFAULT_RAMP_TIME`.
        timeout: s (>= 0): ``step(q, None)`` keeps the last command until it is older than
            this, then brakes to a stop (``COMMAND_TIMEOUT``); 0 makes None an immediate stop.
        frame: ``"world"`` (default) or ``"tool"``: the frame of the commanded [v; omega].
        reference_point: The point (3,) in the TCP frame, m, whose velocity v is; None: the TCP.
        boundary: ``"hold"`` (default: stop outward commands at ``hold_margin`` from full
            extension), ``"reflect"`` (the paper's reflection past S4 = 0) or ``"pass"``
            (onto the other elbow branch: the solver's followed branch is switched at the
            crossing; needs a solver that follows its start's branch).
        hold_margin: The model elbow angle |q4| (rad, in (0, pi/2]) of the hold. None
            (default): :func:`hold_margin_for` the solver, the edge of its SC region
            (pi / 2^(n+1): 0.39 rad for n = 2, 16 mm short of the iiwa 14's reach) but at least
            :data:`HOLD_MARGIN`, so the arm moves at full speed (b = 1) all the way to the
            hold and along it; ``SingularityConsistentSolver(arm, n=4)`` holds at 0.1 rad.
        hold_gain: 1/s, the exponential approach to the hold (hold_gain * dt <= 1: a long
            period needs a smaller gain).
        hold_slide_angle: rad, in [0, pi/4]: the slide band at the hold. With c the
            command's outward fraction at the wrist centre, c <= sin(angle) slides along the
            hold sphere at full speed (the outward wrist component cut to the approach
            speed), sin(angle) < c <= sin(2 angle) slides with the speed fading to the exact
            hold's (``ELBOW_SLIDE``, off the command by ``ServoStep.directional_error``);
            0: the exact hold only (any outward component stops at the hold).
        position_margin: rad (>= 0) kept from the position limits by the braking bound.
        velocity_limits: rad/s (7,) or one number; None: the arm's (required then).
        velocity_scale: The fraction (0, 1] of the velocity limits the servo uses.
        command_filter: Time constant (s, >= 0) of a first-order low-pass filter on the
            commanded twist (in its frame) before the solve, run every cycle towards the last
            raw command (also on ``step(q, None)``); 0 (default): none. The direction is
            then that of the filtered twist (:attr:`ServoStep.twist`). A noisy device
            needs it: a command whose joint-space direction jumps by more than the
            acceleration allows in one period makes the servo brake (``REDIRECTING``).

    Raises:
        InvalidParameterError: a parameter out of range, named; an arm without velocity
            limits and none given (a servo without them is unsafe on a real robot).
    """

    def __init__(
        self,
        solver: object,
        dt: float,
        acceleration_limits: ArrayLike | float | None = None,
        timeout: float = 0.1,
        *,
        frame: str = "world",
        reference_point: ArrayLike | None = None,
        boundary: str = "hold",
        hold_margin: float | None = None,
        hold_gain: float = HOLD_GAIN,
        hold_slide_angle: float = HOLD_SLIDE_ANGLE,
        position_margin: float = POSITION_MARGIN,
        velocity_limits: ArrayLike | float | None = None,
        velocity_scale: float = 1.0,
        command_filter: float = 0.0,
    ) -> None:
        self.solver, self.arm = solver, _checked_solver(solver)
        self.dt = check_real(dt, "dt", minimum=0.0, unit=" s")
        self.timeout = check_real(timeout, "timeout", minimum=0.0, allow_minimum=True)
        self._set_frame(frame, reference_point)
        self._set_boundary(boundary, hold_margin, hold_gain, hold_slide_angle)
        self._set_limits(acceleration_limits, velocity_limits, velocity_scale, position_margin)
        tau = check_real(command_filter, "command_filter", minimum=0.0, allow_minimum=True)
        self.command_filter = tau
        self._filter = 0.0 if tau == 0.0 else 1.0 - math.exp(-self.dt / tau)
        try:
            parameters = inspect.signature(solver.solve).parameters  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            parameters = {}  # type: ignore[assignment]
        self._takes_arm_angle = "arm_angle_rate" in parameters
        self.backend = "compiled" if getattr(solver, "backend", "numpy") == "compiled" else "numpy"
        self._parameters = self._parameter_array()
        self._cycle: Callable[..., object] = (
            compiled.load_servo().servo_cycle if self.backend == "compiled" else servo_cycle
        )
        function = getattr(solver, "flange_pose_function", None)
        pose = function() if callable(function) else self.arm.fk
        self._pose = None if self.frame == "world" and self.reference_point is None else pose
        self._slide_pose, self._shoulder = pose, self.arm.shoulder
        rest = self.arm.fk(np.zeros(7))  # the wrist centre is fixed in the TCP frame
        lever = self.arm.wrist_center_from_tcp(rest) - rest[:3, 3]
        self._wrist_in_tcp = rest[:3, :3].T @ lever
        self.reset()

    def _set_frame(self, frame: str, reference_point: ArrayLike | None) -> None:
        if not isinstance(frame, str) or frame not in FRAMES:
            raise InvalidParameterError("frame", frame, f"must be one of {FRAMES}")
        self.frame = frame
        self.reference_point = (
            None if reference_point is None else as_vector(reference_point, "reference_point", (3,))
        )

    def _set_boundary(
        self, boundary: str, hold_margin: float | None, hold_gain: float, slide_angle: float
    ) -> None:
        if not isinstance(boundary, str) or boundary not in BOUNDARIES:
            raise InvalidParameterError("boundary", boundary, f"must be one of {BOUNDARIES}")
        if boundary == "pass" and not getattr(self.solver, "follows_start", False):
            raise InvalidParameterError(
                "boundary", boundary, "needs a solver that follows its start's elbow branch"
            )
        self.boundary = boundary
        if hold_margin is None:
            hold_margin = hold_margin_for(self.solver)
        self.hold_margin = check_real(
            hold_margin, "hold_margin", minimum=0.0, maximum=0.5 * math.pi, unit=" rad"
        )
        self.hold_gain = check_real(hold_gain, "hold_gain", minimum=0.0, unit=" 1/s")
        if self.hold_gain * self.dt > 1.0:
            raise InvalidParameterError(
                "hold_gain",
                hold_gain,
                f"hold_gain * dt must be <= 1 (dt = {self.dt:g} s); give a smaller hold_gain or dt",
            )
        self.hold_slide_angle = check_real(
            slide_angle,
            "hold_slide_angle",
            minimum=0.0,
            maximum=0.25 * math.pi,
            allow_minimum=True,
            unit=" rad",
        )

    def _set_limits(
        self,
        acceleration_limits: ArrayLike | float | None,
        velocity_limits: ArrayLike | float | None,
        velocity_scale: float,
        position_margin: float,
    ) -> None:
        self.velocity_limits = self._speeds(velocity_limits, velocity_scale)
        if acceleration_limits is None:
            self.acceleration_limits = self.velocity_limits / DEFAULT_RAMP_TIME
        else:
            self.acceleration_limits = _positive_vector(
                acceleration_limits, "acceleration_limits", 7
            )
        self.position_margin = check_real(
            position_margin, "position_margin", minimum=0.0, allow_minimum=True, unit=" rad"
        )

    def _speeds(self, velocity_limits: object, velocity_scale: float) -> np.ndarray:
        scale = check_real(velocity_scale, "velocity_scale", minimum=0.0, maximum=1.0)
        if velocity_limits is None:
            speeds = self.arm.max_joint_rates
            if speeds is None or not np.all(np.isfinite(speeds)):
                raise InvalidParameterError(
                    "velocity_limits",
                    None,
                    "the arm has no (finite) velocity limits: give them; a servo without "
                    "velocity limits is unsafe on a real robot",
                )
            return scale * np.array(speeds, dtype=float)
        return scale * _positive_vector(velocity_limits, "velocity_limits", 7)

    def _parameter_array(self) -> np.ndarray:
        """The cycle's parameters (``srsik._kernels.servo_layout``), read-only."""
        arm, p = self.arm, np.zeros(L.PARAMETER_SIZE)
        p[L.DT], p[L.HOLD_ON] = self.dt, 1.0 if self.boundary == "hold" else 0.0
        p[L.R_HOLD] = arm.shoulder_wrist_distance(self.hold_margin)
        p[L.HOLD_GAIN], p[L.D_SE], p[L.D_EW] = self.hold_gain, arm.d_se, arm.d_ew
        p[L.SIGN4], p[L.OFFSET4] = arm.joint_signs[3], arm.joint_offsets[3]
        limits = getattr(self.solver, "limits", None)
        p[L.POSITION_GAIN] = getattr(limits, "position_gain", 0.0) if limits is not None else 0.0
        p[L.ACCELERATIONS : L.ACCELERATIONS + 7] = self.acceleration_limits
        p[L.SPEEDS : L.SPEEDS + 7] = self.velocity_limits
        lower = np.full(7, -math.inf) if arm.lower_limits is None else arm.lower_limits
        upper = np.full(7, math.inf) if arm.upper_limits is None else arm.upper_limits
        p[L.LOWER : L.LOWER + 7], p[L.UPPER : L.UPPER + 7] = lower, upper
        m = self.position_margin
        finite = np.isfinite(lower) & np.isfinite(upper)
        middle = np.where(
            finite, 0.5 * (np.where(finite, lower, 0.0) + np.where(finite, upper, 0.0)), 0.0
        )
        p[L.BRAKE_LOWER : L.BRAKE_LOWER + 7] = np.where(
            finite, np.minimum(lower + m, middle), lower
        )
        p[L.BRAKE_UPPER : L.BRAKE_UPPER + 7] = np.where(
            finite, np.maximum(upper - m, middle), upper
        )
        p[L.SLIDE_SIN1] = math.sin(self.hold_slide_angle)
        p[L.SLIDE_SIN2] = math.sin(2.0 * self.hold_slide_angle)
        rest = np.zeros(7)
        p[L.WRIST_LEVER] = float(
            np.linalg.norm(arm.fk(rest)[:3, 3] - arm.wrist_center_from_tcp(arm.fk(rest)))
        )
        p.flags.writeable = False
        return p

    # ------------------------------------------------------------------ the motion state
    def reset(self) -> None:
        """Forget the motion: the next step starts from rest, with no command and the clock
        at zero; an SC solver following its start's branch takes the next q's branch."""
        self._previous = np.zeros(7)
        self._filtered = np.zeros(6)
        self._command: np.ndarray | None = None
        self._arm_angle_rate: float | None = None
        self._command_time = -math.inf
        self._time: float | None = None
        self._origin, self._ticks = 0.0, 0
        start = getattr(self.solver, "start", None)
        if callable(start):
            start()

    @property
    def qdot(self) -> np.ndarray:
        """The rates of the last step (zeros after :meth:`reset`), (7,), rad/s (a copy)."""
        return self._previous.copy()

    @property
    def time(self) -> float:
        """The servo's clock (s): the last step's time (dt per step, or its ``now``)."""
        return 0.0 if self._time is None else self._time

    def _clock(self, now: float | None) -> tuple[float, float, int]:
        """(t, origin, ticks) of this cycle, checked, not yet committed: ``now``, or dt
        (counted, not summed) after the last ``now``."""
        if now is None:
            if self._time is None:
                return 0.0, 0.0, 0
            return self._origin + (self._ticks + 1) * self.dt, self._origin, self._ticks + 1
        t = check_real(now, "now", minimum=-math.inf, unit=" s")
        if self._time is not None and t < self._time:
            raise InvalidParameterError("now", now, f"must not go back (last {self._time:g} s)")
        return t, t, 0

    # ------------------------------------------------------------------ one cycle
    def step(
        self,
        q: ArrayLike,
        twist: ArrayLike | None,
        *,
        now: float | None = None,
        arm_angle_rate: float | None = None,
    ) -> ServoStep:
        """One control cycle at robot joint angles ``q`` (7,), rad.

        Args:
            twist: [v; omega] (6,), m/s and rad/s, in the servo's ``frame``, v of its
                reference point; None: no new command this cycle (the last one is kept until
                it is older than ``timeout``, then the motion brakes to a stop). A zero twist
                brakes to a stop.
            now: The time of this cycle (s, non-decreasing), for callers running on real
                time; None: the servo's clock advances by dt.
            arm_angle_rate: d psi / dt (rad/s) for the solver's arm-angle rate (0 holds the
                arm angle; numpy arithmetic, about 58 us, ``benchmarks/bench_servo.py``); kept
                with the command.

        A step that raises changes nothing: the clock, the kept command and the filter are
        committed only after a successful cycle.

        Raises:
            InvalidInputError: bad shape or non-finite values of ``q`` or ``twist``.
            InvalidParameterError: ``now`` going back, a bad ``arm_angle_rate``.
        """
        if not (type(q) is _ndarray and q.dtype is _float64 and q.shape == _shape7):
            q = as_vector(q, "q", (7,))
        fresh = None if twist is None else self._checked(twist, arm_angle_rate)
        t, origin, ticks = self._clock(now)
        if fresh is None:
            stale = self.timeout == 0.0 or t - self._command_time > self.timeout
            command, rate, timed_out = self._command, self._arm_angle_rate, stale
            timed_out = timed_out or command is None
        else:
            command, rate, timed_out = fresh, arm_angle_rate, False
        stop = timed_out or command is None or (not rate and _zero(command))
        filtered, solution = _ZERO6, None
        if stop or command is None:
            q, u, scale, followed = as_vector(q, "q", (7,)), _ZERO, 0.0, _ZERO6
        else:
            target = command
            if self._filter:  # first order, towards the raw command, every cycle
                target = filtered = self._filtered + self._filter * (command - self._filtered)
            u, scale, followed, solution = self._solve(q, target, rate)
        out = _empty(_OUTPUT_SIZE)
        commanded = followed
        self._cycle(q, u, scale, stop, self._previous, self._parameters, out, followed, -1.0)
        if out[_SLIDE] < 0.0:  # held, and the command may lie in the slide band
            followed, solution = self._slide(q, u, scale, followed, rate, out, solution)
        inexact = None
        if solution is not None and out[L.SCALE] != 0.0 and not solution.exact:
            out[L.STATUS] = int(out[L.STATUS]) | L.SOLVER_INEXACT
            inexact = (solution, commanded)  # ServoStep measures the direction on demand
        if timed_out:
            out[L.STATUS] = int(out[L.STATUS]) | L.COMMAND_TIMEOUT
        # the cycle succeeded: commit the clock, the command and the filter
        self._time, self._origin, self._ticks, self._filtered = t, origin, ticks, filtered
        if fresh is not None:  # the raw command, kept for the cycles without one
            self._command, self._arm_angle_rate, self._command_time = fresh, rate, t
        return ServoStep(out, followed, inexact)

    def _checked(self, twist: ArrayLike, arm_angle_rate: float | None) -> np.ndarray:
        """The new twist (6,), checked (shape, finite), and its arm-angle rate checked."""
        if type(twist) is _ndarray and twist.dtype is _float64 and twist.shape == _shape6:
            command = twist.copy()
            if not math.isfinite(command.dot(command)):  # NaN, inf (or overflow): check all
                command = as_vector(twist, "twist", (6,))
        else:
            command = as_vector(twist, "twist", (6,))
        if arm_angle_rate is not None:
            check_real(arm_angle_rate, "arm_angle_rate", minimum=-math.inf, unit=" rad/s")
            if not self._takes_arm_angle:
                name = getattr(self.solver, "name", "the solver")
                raise InvalidParameterError(
                    "arm_angle_rate", arm_angle_rate, f"{name} takes no arm-angle rate"
                )
        return command

    def _solve(
        self, q: np.ndarray, twist: np.ndarray, rate: float | None
    ) -> tuple[np.ndarray, float, np.ndarray, Any]:
        """The solver's rates (7,) and scale for the command at q, the TCP twist (6,), world
        frame, it followed, and the solution."""
        if self._pose is not None:
            twist = tcp_twist(twist, self.frame, self._pose(q), self.reference_point)
        if self.boundary == "pass":
            self._follow_side(q)
        solution = self._solve_world(q, twist, rate)
        return solution.qdot, solution.scale, twist, solution

    def _solve_world(self, q: np.ndarray, twist: np.ndarray, rate: float | None) -> Any:
        """The solver's solution for the TCP twist (6,), world frame, at q."""
        solver = self.solver
        if rate is None:
            return solver.solve(q, twist)  # type: ignore[attr-defined]
        return solver.solve(q, twist, arm_angle_rate=rate)  # type: ignore[attr-defined]

    def _slide(
        self,
        q: np.ndarray,
        u: np.ndarray,
        scale: float,
        twist: np.ndarray,
        rate: float | None,
        out: np.ndarray,
        solution: Any,
    ) -> tuple[np.ndarray, Any]:
        """The cycle at the hold for a command that may lie in the slide band (the cycle
        asked for it): the exact hold above the band, else the cut twist solved and moved at
        the fade. Returns the TCP twist (6,), world frame, followed and its solution."""
        p = self._parameters
        pose = self._slide_pose(q)
        lever = pose[:3, :3] @ self._wrist_in_tcp  # TCP to wrist centre, world, m
        outwards = pose[:3, 3] + lever - self._shoulder
        e_r = outwards / math.sqrt(outwards.dot(outwards))
        v_w = twist[:3] + _cross(twist[3:], lever)
        radial, distance = float(out[L.RADIAL]), float(out[L.HOLD_DISTANCE])
        speed = scale * math.sqrt(v_w.dot(v_w))
        outward, sin1, sin2 = radial / speed, p[L.SLIDE_SIN1], p[L.SLIDE_SIN2]
        if radial < 0.0:  # inwards near the hold: keep a share of the inward speed
            reach = sin2 * speed / self.hold_gain
            allowed, fade = radial * inward_keep(outward, distance, reach, sin1, sin2), 1.0
        else:
            allowed = self.hold_gain * max(distance, 0.0)
            fade = slide_fade(outward, allowed / radial, sin1, sin2)
        if abs(outward) > sin2 or fade <= 0.0 or allowed == radial:  # the exact rule
            self._cycle(q, u, scale, False, self._previous, p, out, twist, 0.0)
            return twist, solution
        cut = twist.copy()
        cut[:3] -= slide_cut(radial, allowed, fade, scale) * e_r
        solution = self._solve_world(q, cut, rate)
        self._cycle(q, solution.qdot, solution.scale, False, self._previous, p, out, cut, fade)
        out[L.DIRECTIONAL_ERROR] = _angle(cut, twist)
        return cut, solution

    def _follow_side(self, q: np.ndarray) -> None:
        """boundary="pass": once the elbow is on the other branch, the solver follows it."""
        branch = self.arm.elbow_branch(q)
        followed = self.solver.elbow_sign  # type: ignore[attr-defined]
        if branch and followed is not None and branch != followed:
            self.solver.start(q)  # type: ignore[attr-defined]


def _zero(twist: np.ndarray) -> bool:
    """Whether every entry is zero (the dot product first: cheaper than ``any``)."""
    return bool(twist.dot(twist) == 0.0) and not twist.any()


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (rad) between two non-zero vectors, accurate also when it is small."""
    a, b = a / math.sqrt(a.dot(a)), b / math.sqrt(b.dot(b))
    d, s = a - b, a + b
    return 2.0 * math.atan2(math.sqrt(d.dot(d)), math.sqrt(s.dot(s)))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) vectors (np.cross costs about 10 us a call)."""
    a0, a1, a2, b0, b1, b2 = float(a[0]), float(a[1]), float(a[2]), b[0], b[1], b[2]
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


_SLIDE = L.SLIDE
_ZERO, _ZERO6 = np.zeros(7), np.zeros(6)
_ZERO.flags.writeable = _ZERO6.flags.writeable = False
