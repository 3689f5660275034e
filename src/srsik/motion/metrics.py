"""Metrics of a simulated run, computed from the recorded trajectory.

Every number here is measured from what the joint rates did (the achieved velocity J(q) qdot
and the forward kinematics of the integrated q), not from what a solver claims.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srsik.method.scaling import region_threshold
from srsik.motion.simulation import Trajectory
from srsik.paths.commands import CircularWristPath, ConstantTwist
from srsik.solvers.base import NEGLIGIBLE_FRACTION, angles_between


@dataclass(frozen=True)
class DirectionalError:
    """Directional errors of one part (linear or angular) of a run, per sample.

    Two conventions, both measured on the samples where the commanded part is not negligible
    (> 1e-9 |command|, so a part commanded as zero is excluded; its stray motion is reported
    separately):

    * ``against_scaled``: angle between achieved and scale * command. The SC method's own
      claim: the reflection (scale < 0) runs back along the path and is not an error.
    * ``to_line``: angle between the achieved velocity and the commanded *line*, min(theta,
      pi - theta) with theta the angle to the command itself. The same for every method
      (forwards or backwards along the path both count as on the line), in [0, pi/2].

    Attributes:
        against_scaled, to_line: (N,) radians (meaningful where ``valid``).
        valid: (N,) samples where the commanded part is not negligible.
        backwards: (N,) valid samples where the achieved velocity points against the command.
        stray: Largest |achieved| (m/s or rad/s) where the part was commanded as zero.
    """

    against_scaled: np.ndarray
    to_line: np.ndarray
    valid: np.ndarray
    backwards: np.ndarray
    stray: float

    @property
    def max_against_scaled(self) -> float:
        """Largest angle to scale * command over the valid samples, rad (0 if none)."""
        return float(self.against_scaled[self.valid].max(initial=0.0))

    @property
    def max_to_line(self) -> float:
        """Largest angle to the commanded line over the valid samples, rad (0 if none)."""
        return float(self.to_line[self.valid].max(initial=0.0))

    @property
    def backwards_fraction(self) -> float:
        """Fraction of the valid samples moving against the command (0 if none)."""
        count = int(self.valid.sum())
        return float(self.backwards.sum() / count) if count else 0.0


def directional_errors(trajectory: Trajectory) -> dict[str, DirectionalError]:
    """Directional errors of a run: ``{"linear": ...}`` and, for a flange twist, ``"angular"``."""
    command, achieved = trajectory.command, trajectory.achieved
    negligible = NEGLIGIBLE_FRACTION * np.linalg.norm(command, axis=1)
    scale = trajectory.scale[:, None]
    parts = {"linear": slice(0, 3), "angular": slice(3, 6)}
    result = {}
    for name, part in list(parts.items())[: command.shape[1] // 3]:
        commanded, done = command[:, part], achieved[:, part]
        commanded_zero = np.linalg.norm(commanded, axis=1) <= negligible
        valid = ~commanded_zero & (
            np.abs(trajectory.scale) * np.linalg.norm(commanded, axis=1) > negligible
        )
        raw = angles_between(done, commanded, negligible)
        to_line = np.minimum(raw, np.pi - raw)
        # Standing still where motion is commanded loses the direction entirely.
        to_line[np.linalg.norm(done, axis=1) <= negligible] = np.pi / 2
        stray_speeds = np.linalg.norm(done, axis=1)[commanded_zero]
        result[name] = DirectionalError(
            against_scaled=angles_between(done, scale * commanded, negligible),
            to_line=to_line,
            valid=valid,
            backwards=valid & (np.einsum("ij,ij->i", done, commanded) < 0.0),
            stray=float(stray_speeds.max(initial=0.0)),
        )
    return result


def crossing_times(trajectory: Trajectory) -> list[float]:
    """Times (s) at which S4 changes sign.

    Between consecutive non-zero samples of opposite sign the time is interpolated linearly; a
    run of exact zeros between them counts once, at its middle. Touching zero without a sign
    change, or starting or ending at zero, is not a crossing.
    """
    s4, t = trajectory.measures["s4"], trajectory.time
    nonzero = np.flatnonzero(s4 != 0.0)
    i, j = nonzero[:-1], nonzero[1:]
    change = s4[i] * s4[j] < 0.0
    i, j = i[change], j[change]
    a, b = s4[i], s4[j]
    interpolated = t[i] + (t[j] - t[i]) * a / (a - b)
    middle = 0.5 * (t[i + 1] + t[j - 1])
    return np.where(j == i + 1, interpolated, middle).tolist()


def changes_elbow_branch(trajectory: Trajectory) -> bool:
    """Whether the run ends on the other elbow branch (sgn S4 at the end != at the start)."""
    s4 = trajectory.measures["s4"]
    return bool(s4[0] * s4[-1] < 0.0)


def peak_joint_rates(trajectory: Trajectory) -> np.ndarray:
    """Largest |qdot| of each joint over the run, (n_q,) rad/s."""
    return np.abs(trajectory.qdot).max(axis=0)


def time_in_singular_region(trajectory: Trajectory, n: int = 2) -> float:
    """Time (s) spent with |S4| <= eps(n) (left-point rule over the samples)."""
    inside = np.abs(trajectory.measures["s4"][:-1]) <= region_threshold(n)
    return float(np.diff(trajectory.time)[inside].sum())


def twist_path_deviation(
    trajectory: Trajectory, command: ConstantTwist
) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample (position m, orientation rad) distance of the flange from the commanded curve.

    The curve starts at the run's first flange pose (see :meth:`ConstantTwist.deviation`).
    """
    if trajectory.flange_pose is None:
        raise ValueError("twist_path_deviation needs a 7-joint trajectory")
    return command.deviations(trajectory.flange_pose[0], trajectory.flange_pose)


def wrist_path_deviation(trajectory: Trajectory, path: CircularWristPath) -> np.ndarray:
    """Per-sample distance (m) of the wrist centre from the circle."""
    return path.deviations(trajectory.wrist_center)


def speed_at_crossings(trajectory: Trajectory) -> list[float]:
    """|achieved linear velocity| (m/s) interpolated at each S4 = 0 crossing."""
    speed = np.linalg.norm(trajectory.achieved[:, :3], axis=1)
    return [float(np.interp(t, trajectory.time, speed)) for t in crossing_times(trajectory)]


def crossing_path_parameters(trajectory: Trajectory, command: ConstantTwist) -> list[float]:
    """Path parameter s (s at full speed) of the flange at each S4 = 0 crossing.

    s locates the flange on the commanded line (nearest point), so comparing it with the
    solver-independent boundary contacts shows where on the path the crossings happen.
    """
    if trajectory.flange_pose is None:
        raise ValueError("crossing_path_parameters needs a 7-joint trajectory")
    start, positions = trajectory.flange_pose[0], trajectory.flange_pose[:, :3, 3]
    result = []
    for t in crossing_times(trajectory):
        point = np.array([np.interp(t, trajectory.time, positions[:, i]) for i in range(3)])
        result.append(command.path_parameter(start, point))
    return result


def rate_sign_flips_per_second(trajectory: Trajectory, joint: int = 3) -> float:
    """Chatter: how often the rate of ``joint`` (0-based; default the elbow) changes sign, 1/s.

    Rates below 1e-9 of the run's largest rate of that joint are ignored, so a joint at rest
    does not count as chattering.
    """
    rates = trajectory.qdot[:, joint]
    significant = rates[np.abs(rates) > 1e-9 * max(float(np.abs(rates).max()), 1e-300)]
    flips = int(np.count_nonzero(np.diff(np.sign(significant)) != 0))
    duration = float(trajectory.time[-1] - trajectory.time[0])
    return flips / duration if duration > 0 else 0.0


def orientation_drift(trajectory: Trajectory) -> np.ndarray:
    """Per-sample rotation angle (rad) of the flange from its initial orientation."""
    if trajectory.flange_pose is None:
        raise ValueError("orientation_drift needs a 7-joint trajectory")
    start = trajectory.flange_pose[0, :3, :3]
    relative = np.einsum("ji,njk->nik", start, trajectory.flange_pose[:, :3, :3])
    skew_norm = np.linalg.norm(
        np.stack(
            [
                relative[:, 2, 1] - relative[:, 1, 2],
                relative[:, 0, 2] - relative[:, 2, 0],
                relative[:, 1, 0] - relative[:, 0, 1],
            ],
            axis=1,
        ),
        axis=1,
    )
    return np.arctan2(0.5 * skew_norm, 0.5 * (np.trace(relative, axis1=1, axis2=2) - 1.0))


def peak_rate_over_limit(trajectory: Trajectory, limits: np.ndarray) -> float:
    """max over joints and time of |qdot_i| / limit_i (1.0 = at a velocity limit)."""
    n = trajectory.qdot.shape[1]
    return float(np.max(np.abs(trajectory.qdot) / limits[:n]))


def position_limit_margin(trajectory: Trajectory, lower: np.ndarray, upper: np.ndarray) -> float:
    """Smallest distance (rad) of any joint from its position limits over the run (< 0: beyond)."""
    n = trajectory.q.shape[1]
    return float(np.min(np.minimum(trajectory.q - lower[:n], upper[:n] - trajectory.q)))
