"""What the arm is asked to do: time-based twist commands (:mod:`srsik.paths.commands`),
geometric flange paths (:mod:`srsik.paths.flange`), and where a path meets the workspace
boundary with the path's own factor at a tangent contact (:mod:`srsik.paths.boundary`)."""

from srsik.paths import boundary, commands, flange
from srsik.paths.commands import CircularWristPath, Command, CommandSample, ConstantTwist
from srsik.paths.flange import (
    ArcPath,
    CallablePath,
    CompositePath,
    FlangePath,
    SplinePath,
    StraightPath,
    WristPath,
)

__all__ = [
    "ArcPath",
    "CallablePath",
    "CircularWristPath",
    "Command",
    "CommandSample",
    "CompositePath",
    "ConstantTwist",
    "FlangePath",
    "SplinePath",
    "StraightPath",
    "WristPath",
    "boundary",
    "commands",
    "flange",
]
