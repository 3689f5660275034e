"""Teleoperate a simulated KUKA iiwa 14 in MuJoCo through full extension, srsik against DLS.

The arm is MuJoCo Menagerie's iiwa 14 (``tests/data/menagerie/iiwa14_kinematics.xml``),
simulated at 1 kHz (``timestep`` 1 ms) with its own position actuators: each joint has
Menagerie's PD position actuator, torque = kp (ctrl - q) - kv qdot with kp = 2000 N m/rad and
kv = 200 N m s/rad, ``ctrl`` the servo's position command for the next cycle. A position
actuator alone lags a moving command (by kv / kp = 0.1 s at constant speed) and sags under
gravity, which no real position-controlled iiwa does, so every cycle adds the feed-forward a
joint-position controller applies (``qfrc_applied``): the bias forces (gravity, Coriolis), the
inertia of the commanded acceleration (M(q) qddot, and dt kv qddot for the implicit damping)
and minus the PD's own share on the commanded motion, so that the PD acts on the tracking
error alone (the arm then tracks the commands to round-off). srsik's FK is not used: the
TCP (site ``attachment_site``, the flange) and the wrist centre (joint 6's anchor) are read
from MuJoCo's kinematics (``mj_step1`` runs ``mj_kinematics`` at the start of every cycle).

The operator's signal (a spacemouse pushed in world axes, TCP velocity in m/s, the orientation
held): push outwards along the shoulder-wrist line to the stretched arm and keep pushing, then
slide sideways (tangential to the reach sphere at the wrist, as an operator steers along it),
then pull inwards, then a smooth random motion. Blends between phases take 0.25 s.

Each servo runs on its own commanded joint positions (the reference the joint controllers
track, as a position-controlled robot reports them) and is measured on the simulated arm:

* path error: distance of the achieved TCP from the geometric path the command traces (the
  curve whose tangent is the commanded direction, advanced by the achieved progress: every
  achieved displacement across the commanded direction adds to it), and the angle between the
  achieved and commanded TCP velocity (where the arm moves at >= 5 % of the command and the
  servo does not report braking off the command, ``REDIRECTING`` or ``COMMAND_TIMEOUT``;
  the time it does is a column of its own);
* time stalled: commanded speed > 0 but achieved < 5 % of it, outside a deliberate hold (the
  servo's elbow hold of a command that points outwards, reported on its own; a hold of a
  tangential or inward command counts as a stall);
* peak joint acceleration over its limit, peak joint-4 rate, joint-4 rate sign flips.

Run:  python examples/servo_mujoco_teleoperation.py [--seconds 20] [--noise 0.001]
(``--noise``: white noise on the operator's command, m/s per axis.)
Needs: pip install 'srsik[mujoco]'
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import srsik

MENAGERIE = Path(__file__).resolve().parents[1] / "tests" / "data" / "menagerie"
MODEL = MENAGERIE / "iiwa14_kinematics.xml"
DT = 1e-3  # s, the servo's cycle and MuJoCo's timestep
SPEED = 0.15  # m/s, the operator's push
BLEND = 0.25  # s, the operator's turn from one phase to the next
Q0 = np.radians([10.0, 40.0, 0.0, -70.0, 0.0, 60.0, 0.0])  # MuJoCo's qpos, rad
# The scripted phases: (name, end time in s); the random segment runs to the end.
PHASES = (("outwards", 2.5), ("tangential", 4.5), ("inwards", 6.5), ("random", math.inf))
DAMPING = 0.05  # the DLS damping lambda, in the Jacobian's units (the project's baseline)
STALL_FRACTION = 0.05  # achieved speed below 5 % of the command: stalled
# The SC region |S4| <= sin(pi / 2^(n + 1)) inside the hold margin (|q4| = 0.1): n = 4
# (eps = 0.098), so b = 1 wherever the held arm moves (n = 2: b = sin(4 q4) = 0.39 at the hold).
SC_ORDER = 4
RADIAL_TOLERANCE = 1e-6  # a command within 1e-6 rad of tangential to the reach is tangential
FLIP_THRESHOLD = 1e-4  # rad/s: a joint-4 rate sign flip counts between rates beyond this


def iiwa_arm() -> srsik.SRSArm:
    """The Menagerie iiwa 14 as srsik sees it: from the MJCF, with KUKA's velocity limits."""
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits
    return srsik.from_mjcf(str(MODEL), "base", "attachment_site", velocity_limits=rates)


@dataclass
class Sensed:
    """What MuJoCo's kinematics say at the start of a cycle (world frame, m, rad)."""

    qpos: np.ndarray
    qvel: np.ndarray
    tcp: np.ndarray  # (3,) attachment_site position
    rotation: np.ndarray  # (3, 3) attachment_site orientation
    wrist: np.ndarray  # (3,) joint 6's anchor, the wrist centre
    shoulder: np.ndarray  # (3,) joint 2's anchor, the shoulder centre
    jacobian: np.ndarray  # (3, 7) MuJoCo's translational Jacobian of the site, m/rad


class MujocoIiwa:
    """Menagerie's iiwa 14 in MuJoCo at ``dt``, driven through its position actuators."""

    def __init__(self, q0: np.ndarray, dt: float = DT) -> None:
        import mujoco

        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_path(str(MODEL))
        self.model.opt.timestep = dt
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = q0
        self.data.ctrl[:] = q0
        self.kp = self.model.actuator_gainprm[:, 0].copy()  # N m/rad, 2000 for each joint
        self.kv = -self.model.actuator_biasprm[:, 2].copy()  # N m s/rad, 200 for each joint
        names = mujoco.mjtObj
        self._site = mujoco.mj_name2id(self.model, names.mjOBJ_SITE, "attachment_site")
        self._wrist = mujoco.mj_name2id(self.model, names.mjOBJ_JOINT, "joint6")
        self._shoulder = mujoco.mj_name2id(self.model, names.mjOBJ_JOINT, "joint2")
        self._inertia_times = np.empty(7)

    def sense(self) -> Sensed:
        """Run the position and velocity stages (kinematics, inertia, bias forces)."""
        self._mj.mj_step1(self.model, self.data)
        d = self.data
        jacobian = np.empty((3, self.model.nv))
        self._mj.mj_jacSite(self.model, d, jacobian, None, self._site)
        return Sensed(
            qpos=d.qpos.copy(),
            qvel=d.qvel.copy(),
            tcp=d.site_xpos[self._site].copy(),
            rotation=d.site_xmat[self._site].reshape(3, 3).copy(),
            wrist=d.xanchor[self._wrist].copy(),
            shoulder=d.xanchor[self._shoulder].copy(),
            jacobian=jacobian,
        )

    def actuate(
        self, q: np.ndarray, q_next: np.ndarray, qdot_previous: np.ndarray, qdot: np.ndarray
    ) -> None:
        """Command the next position ``q_next`` (the servo's step from ``q`` with ``qdot``),
        with the feed-forward of the commanded motion."""
        d, dt = self.data, self.model.opt.timestep
        qddot = (qdot - qdot_previous) / dt
        d.ctrl[:] = q_next
        # implicitfast integrates the actuators' damping implicitly: (M + dt kv) qacc = force.
        self._mj.mj_mulM(self.model, d, self._inertia_times, qddot)
        inverse_dynamics = d.qfrc_bias + self._inertia_times + dt * self.kv * qddot
        # What the PD applies on the commanded motion itself (q = q_cmd, qvel = qdot_previous);
        # taken out, so that the PD acts on the tracking error alone.
        pd_on_command = self.kp * (q_next - q) - self.kv * qdot_previous
        d.qfrc_applied[:] = inverse_dynamics - pd_on_command
        self._mj.mj_step2(self.model, d)


def _unit(vector: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    return vector / norm if norm > 0.0 else np.zeros_like(vector)


def _smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


class Operator:
    """The scripted teleoperation signal: TCP velocity (m/s, world) from the time and what
    the operator sees (MuJoCo's wrist and shoulder); no rotation commanded."""

    def __init__(
        self, start: Sensed, speed: float = SPEED, noise: float = 0.0, seed: int = 7
    ) -> None:
        self.speed, self.noise = speed, noise
        self.outwards = _unit(start.wrist - start.shoulder)
        # Sideways: horizontal and across the shoulder-wrist line.
        self.sideways = _unit(np.cross([0.0, 0.0, 1.0], self.outwards))
        self.inwards: np.ndarray | None = None
        rng = np.random.default_rng(seed)
        self._frequencies = rng.uniform(0.15, 0.5, (3, 3))  # Hz, three tones per axis
        self._phases = rng.uniform(0.0, 2.0 * np.pi, (3, 3))
        self._weights = rng.uniform(0.5, 1.0, (3, 3))
        self._noise = np.random.default_rng(seed + 1)

    def _phase_velocity(self, name: str, t: float, seen: Sensed) -> np.ndarray:
        if name == "outwards":
            return self.speed * self.outwards
        if name == "tangential":
            radial = _unit(seen.wrist - seen.shoulder)
            return self.speed * _unit(self.sideways - (self.sideways @ radial) * radial)
        if name == "inwards":
            if self.inwards is None:  # the line the operator pulls along, fixed once
                self.inwards = -_unit(seen.wrist - seen.shoulder)
            return self.speed * self.inwards
        start = PHASES[2][1]
        waves = self._weights * np.sin(2 * np.pi * self._frequencies * (t - start) + self._phases)
        return 0.6 * self.speed * waves.sum(axis=1) / 2.0

    def __call__(self, t: float, seen: Sensed) -> np.ndarray:
        index = next(i for i, (_, end) in enumerate(PHASES) if t < end)
        velocity = self._phase_velocity(PHASES[index][0], t, seen)
        if index > 0:  # blend in from the previous phase
            since = t - PHASES[index - 1][1]
            if since < BLEND:
                weight = _smoothstep(since / BLEND)
                previous = self._phase_velocity(PHASES[index - 1][0], t, seen)
                velocity = (1.0 - weight) * previous + weight * velocity
        if self.noise > 0.0:  # a hand on a spacemouse: white noise, m/s per axis
            velocity = velocity + self.noise * self._noise.standard_normal(3)
        return np.concatenate([velocity, np.zeros(3)])


def phase_of(t: np.ndarray) -> np.ndarray:
    """The index into PHASES of each time."""
    ends = np.array([end for _, end in PHASES])
    return np.searchsorted(ends, t, side="right")


@dataclass
class ClippedStep:
    """One cycle of :class:`ClippedServo` (the fields a ServoStep has)."""

    qdot: np.ndarray
    q_next: np.ndarray
    scale: float
    status: str


@dataclass
class ClippedServo:
    """A servo in the usual style: the solver's joint rates (a DLS solver clips each joint to
    its velocity and position-limit bounds), then each joint clipped to its acceleration
    bound, q_next = q + dt qdot. Per-joint clipping changes the direction of the motion."""

    solver: Any
    dt: float
    acceleration_limits: np.ndarray
    previous: np.ndarray = field(default_factory=lambda: np.zeros(7))

    def step(self, q: np.ndarray, twist: np.ndarray) -> ClippedStep:
        wanted = self.solver.solve(q, twist).qdot
        reach = self.acceleration_limits * self.dt
        qdot = np.clip(wanted, self.previous - reach, self.previous + reach)
        self.previous = qdot
        status = "ok" if np.array_equal(qdot, wanted) else "acceleration_clipped"
        return ClippedStep(qdot, q + self.dt * qdot, math.nan, status)

    def reset(self) -> None:
        self.previous = np.zeros(7)


@dataclass
class Run:
    """A closed-loop run, sampled at every cycle start (index k: time k dt)."""

    name: str
    time: np.ndarray  # (N,) s
    command: np.ndarray  # (N, 6) operator twist at cycle k
    qdot: np.ndarray  # (N, 7) servo's joint rates at cycle k
    q_command: np.ndarray  # (N + 1, 7) commanded positions (q_command[k + 1] = q_next of k)
    held: np.ndarray  # (N,) the servo reported a deliberate hold at cycle k
    off_direction: np.ndarray  # (N,) it reported leaving the direction on purpose (braking)
    sensed: list[Sensed]  # (N + 1,) MuJoCo at the start of each cycle and after the last
    reported_error: np.ndarray | None = None  # (N,) the directional_error of a reported slide, rad

    def __len__(self) -> int:
        return len(self.time)


Flags = Callable[[Any], "tuple[bool, bool]"]


def _no_flags(step: Any) -> tuple[bool, bool]:
    """A servo that reports neither a deliberate hold nor braking off the direction."""
    return False, False


def run_loop(
    name: str,
    servo: Any,
    seconds: float,
    flags: Flags = _no_flags,
    dt: float = DT,
    noise: float = 0.0,
) -> Run:
    """Close the loop: sense in MuJoCo, ask the operator, step the servo, actuate."""
    sim = MujocoIiwa(Q0, dt)
    count = int(round(seconds / dt))
    seen = sim.sense()
    operator = Operator(seen, noise=noise)
    q = Q0.copy()
    previous = np.zeros(7)
    time, commands, rates, positions = np.arange(count) * dt, [], [], [q]
    held, off, sensed = np.zeros(count, dtype=bool), np.zeros(count, dtype=bool), [seen]
    reported = np.zeros(count)
    for k in range(count):
        twist = operator(time[k], seen)
        step = servo.step(q, twist)
        qdot = np.asarray(step.qdot, dtype=float)
        sim.actuate(q, np.asarray(step.q_next, dtype=float), previous, qdot)
        held[k], off[k] = flags(step)
        reported[k] = _slide_error(step)
        q, previous = np.array(step.q_next, dtype=float), qdot
        commands.append(twist)
        rates.append(qdot)
        positions.append(q)
        seen = sim.sense()
        sensed.append(seen)
    rates_array, commands_array = np.array(rates), np.array(commands)
    positions_array = np.array(positions)
    return Run(
        name, time, commands_array, rates_array, positions_array, held, off, sensed, reported
    )


def _rotation_angle(rotation: np.ndarray) -> float:
    cosine = 0.5 * (np.trace(rotation) - 1.0)
    axis = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0]])
    sine = 0.5 * math.hypot(*axis, rotation[1, 0] - rotation[0, 1])
    return math.atan2(sine, cosine)


def achieved_velocity(run: Run) -> np.ndarray:
    """(N, 3) the simulated TCP's velocity during cycle k, m/s: MuJoCo's site Jacobian at the
    cycle's start times the joint velocity MuJoCo integrated over the cycle."""
    return np.array([run.sensed[k].jacobian @ run.sensed[k + 1].qvel for k in range(len(run))])


def angles_to_command(run: Run) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per cycle: the angle between achieved and commanded TCP velocity (rad), whether motion
    was commanded, and whether the arm moved at >= STALL_FRACTION of the commanded speed."""
    commanded, achieved = run.command[:, :3], achieved_velocity(run)
    commanded_speed = np.linalg.norm(commanded, axis=1)
    wanted = commanded_speed > 1e-9
    moving = wanted & (np.linalg.norm(achieved, axis=1) >= STALL_FRACTION * commanded_speed)
    cross = np.linalg.norm(np.cross(achieved, commanded), axis=1)
    angle = np.arctan2(cross, np.sum(achieved * commanded, axis=1))
    return angle, wanted, moving


def outward_command(run: Run) -> np.ndarray:
    """(N,) the command moves the wrist centre outwards (no rotation is commanded, so the
    wrist moves with the TCP): its radial part, from MuJoCo's shoulder and wrist centre,
    exceeds RADIAL_TOLERANCE of its speed. Only these cycles can be a deliberate elbow hold."""
    radial = np.array([_unit(s.wrist - s.shoulder) for s in run.sensed[:-1]])
    along = np.sum(run.command[:, :3] * radial, axis=1)
    return along > RADIAL_TOLERANCE * np.linalg.norm(run.command[:, :3], axis=1)


def path_error(run: Run) -> np.ndarray:
    """(N + 1,) distance of MuJoCo's TCP from the geometric path the command traces, m: every
    cycle's achieved displacement across the commanded direction adds to the offset (where
    no motion is commanded, the whole displacement does)."""
    tcp = np.array([s.tcp for s in run.sensed])
    step = np.diff(tcp, axis=0)
    commanded = run.command[:, :3]
    speed = np.linalg.norm(commanded, axis=1)
    direction = commanded / np.where(speed > 1e-9, speed, 1.0)[:, None]
    across = step - np.sum(step * direction, axis=1)[:, None] * direction
    offset = np.vstack([np.zeros(3), np.cumsum(across, axis=0)])
    return np.linalg.norm(offset, axis=1)


def _sign_flips(rates: np.ndarray) -> float:
    """Sign changes between consecutive rates beyond FLIP_THRESHOLD (smaller ones skipped)."""
    return float(np.count_nonzero(np.diff(np.sign(rates[np.abs(rates) > FLIP_THRESHOLD]))))


def measure(run: Run, acceleration_limits: np.ndarray) -> dict[str, float]:
    """The metrics of a run, measured in MuJoCo's kinematics (and the servo's commands)."""
    dt = run.time[1] - run.time[0]
    angle, wanted, moving = angles_to_command(run)
    held = wanted & ~moving & run.held & outward_command(run)
    reported = np.zeros(len(run)) if run.reported_error is None else run.reported_error
    sliding = reported > 0.0  # the servo reports a slide at the hold, off the command
    exact = moving & ~run.off_direction & ~sliding  # it claims the commanded direction
    stalled = wanted & ~moving & ~held
    accel = np.diff(np.vstack([np.zeros(7), run.qdot]), axis=0) / dt
    qdot4 = run.qdot[:, 3]
    phase = phase_of(run.time)
    tangential = (phase == 1) & (run.time >= PHASES[0][1] + BLEND)  # after the blend
    speeds = np.linalg.norm(achieved_velocity(run), axis=1)
    commanded_speeds = np.linalg.norm(run.command[:, :3], axis=1)
    sim_q = np.array([s.qpos for s in run.sensed])
    start = run.sensed[0].rotation
    drift = max(_rotation_angle(start.T @ s.rotation) for s in run.sensed)
    branch = np.sign(sim_q[:, 3][np.abs(sim_q[:, 3]) > 1e-3])
    return {
        "max_path_error_m": float(path_error(run).max()),
        "max_angle_rad": float(angle[exact].max(initial=0.0)),
        "p99_angle_rad": float(np.quantile(angle[exact], 0.99)) if exact.any() else 0.0,
        "braking_s": float((wanted & run.off_direction).sum() * dt),
        "stalled_s": float(stalled.sum() * dt),
        "held_s": float(held.sum() * dt),
        **{
            f"stalled_{name}_s": float((stalled & (phase_of(run.time) == i)).sum() * dt)
            for i, (name, _) in enumerate(PHASES)
        },
        "max_orientation_drift_rad": float(drift),
        "peak_accel_over_limit": float(np.max(np.abs(accel) / acceleration_limits)),
        "peak_qdot4_rad_s": float(np.abs(qdot4).max()),
        "qdot4_flips_push": _sign_flips(qdot4[phase == 0]),
        "qdot4_flips_tangential": _sign_flips(qdot4[tangential]),
        "braking_tangential_s": float((wanted & run.off_direction & tangential).sum() * dt),
        "slide_s": float((wanted & sliding).sum() * dt),
        "max_slide_angle_rad": float(angle[moving & sliding].max(initial=0.0)),
        "max_reported_error_rad": float(reported.max(initial=0.0)),
        "tangential_progress": float(speeds[tangential].sum() / commanded_speeds[tangential].sum())
        if tangential.any()
        else math.nan,
        "elbow_flips": float(np.count_nonzero(np.diff(branch))),
        "max_tracking_error_rad": float(np.abs(sim_q - run.q_command).max()),
        "max_wrist_distance_m": float(
            max(np.linalg.norm(s.wrist - s.shoulder) for s in run.sensed)
        ),
    }


COLUMNS = (
    ("max path error (m)", "max_path_error_m", "{:.1e}"),
    ("max angle to command (rad)", "max_angle_rad", "{:.1e}"),
    ("p99 angle (rad)", "p99_angle_rad", "{:.1e}"),
    ("braking off the command (s)", "braking_s", "{:.3f}"),
    ("sliding at the hold (s)", "slide_s", "{:.3f}"),
    ("max angle in the slide (rad)", "max_slide_angle_rad", "{:.1e}"),
    ("stalled (s)", "stalled_s", "{:.3f}"),
    ("deliberate hold (s)", "held_s", "{:.3f}"),
    ("peak accel / limit", "peak_accel_over_limit", "{:.2f}"),
    ("peak joint-4 rate (rad/s)", "peak_qdot4_rad_s", "{:.3f}"),
    ("joint-4 sign flips (push)", "qdot4_flips_push", "{:.0f}"),
    ("elbow branch changes", "elbow_flips", "{:.0f}"),
    ("orientation drift (rad)", "max_orientation_drift_rad", "{:.1e}"),
    ("tracking error (rad)", "max_tracking_error_rad", "{:.1e}"),
)


PHASE_COLUMNS = tuple(
    (f"stalled: {name} (s)", f"stalled_{name}_s", "{:.3f}") for name, _ in PHASES
) + (
    ("tangential: achieved / commanded speed", "tangential_progress", "{:.2f}"),
    ("joint-4 sign flips (tangential)", "qdot4_flips_tangential", "{:.0f}"),
    ("braking off the command (tangential, s)", "braking_tangential_s", "{:.3f}"),
)


def table(results: dict[str, dict[str, float]], columns: tuple = COLUMNS) -> str:
    """A markdown table, one row per servo."""
    head = "| servo | " + " | ".join(title for title, _, _ in columns) + " |"
    rule = "|---" * (len(columns) + 1) + "|"
    rows = [
        f"| {name} | " + " | ".join(fmt.format(m[key]) for _, key, fmt in columns) + " |"
        for name, m in results.items()
    ]
    return "\n".join([head, rule, *rows])


def _slide_error(step: Any) -> float:
    """The directional error a servo reports for a slide at the hold (rad), else 0 (a DLS
    solver's own error, ``SOLVER_INEXACT``, is measured here, not taken from the servo)."""
    status = getattr(step, "status", None)
    if isinstance(status, srsik.ServoStatus) and srsik.ServoStatus.ELBOW_SLIDE in status:
        return float(step.directional_error)
    return 0.0


def _srsik_flags(step: Any) -> tuple[bool, bool]:
    """(deliberate hold, deliberately off the commanded direction) of a ServoStep."""
    status = step.status
    return (
        bool(status & srsik.ServoStatus.ELBOW_HOLD),
        bool(status & (srsik.ServoStatus.REDIRECTING | srsik.ServoStatus.COMMAND_TIMEOUT)),
    )


def servos(arm: srsik.SRSArm, dt: float = DT) -> dict[str, tuple[Any, Flags]]:
    """The servos compared, each with the reading of its status. All three have the same
    velocity limits (the arm's) and acceleration limits (srsik.Servo's default)."""
    sc = srsik.Servo(srsik.SingularityConsistentSolver(arm, n=SC_ORDER), dt)
    dls = srsik.DampedLeastSquaresSolver(arm, damping=DAMPING)
    return {
        "srsik Servo, SC solver": (sc, _srsik_flags),
        f"srsik Servo, DLS {DAMPING:g}": (srsik.Servo(dls, dt), _srsik_flags),
        f"DLS {DAMPING:g}, per-joint clipping": (
            ClippedServo(dls, dt, sc.acceleration_limits),
            _no_flags,
        ),
    }


def compare(
    seconds: float, dt: float = DT, noise: float = 0.0
) -> dict[str, tuple[Run, dict[str, float]]]:
    """Run every servo of :func:`servos` on the same signal: {name: (run, metrics)}."""
    results = {}
    for name, (servo, flags) in servos(iiwa_arm(), dt).items():
        run = run_loop(name, servo, seconds, flags, dt, noise)
        results[name] = (run, measure(run, servo.acceleration_limits))
    return results


def main(seconds: float = 20.0, noise: float = 0.0) -> dict[str, dict[str, float]]:
    results = {name: metrics for name, (_, metrics) in compare(seconds, noise=noise).items()}
    print(
        f"MuJoCo closed loop, Menagerie iiwa 14, {seconds:g} s at {1 / DT:.0f} Hz, "
        f"command noise {noise:g} m/s"
    )
    print(table(results))
    print()
    print("Per phase of the signal")
    print(table(results, PHASE_COLUMNS))
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="length of the run, s")
    parser.add_argument(
        "--noise", type=float, default=0.0, help="white noise on the command, m/s per axis"
    )
    arguments = parser.parse_args()
    main(arguments.seconds, arguments.noise)
