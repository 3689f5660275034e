"""Motion over time: the integrator with event location, :func:`simulate` of a command, the
closed-loop :class:`PathFollower` of a flange path, and the metrics of a motion."""

from srsik.motion import metrics
from srsik.motion.following import FollowRun, PathFollower
from srsik.motion.simulation import Trajectory, simulate

__all__ = ["FollowRun", "PathFollower", "Trajectory", "metrics", "simulate"]
