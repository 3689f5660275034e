"""The streaming servo (``docs/servo.md``): :class:`Servo`, its :class:`ServoStep` and the
:class:`ServoStatus` flags."""

from srsik.servo.servo import Servo
from srsik.servo.status import ServoStatus
from srsik.servo.step import ServoStep

__all__ = ["Servo", "ServoStatus", "ServoStep"]
