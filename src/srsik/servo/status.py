"""What limited or stopped the servo's motion in one cycle: :class:`ServoStatus`."""

from __future__ import annotations

import enum


class ServoStatus(enum.Flag):
    """Flags of one :meth:`srsik.Servo.step` (several may be set; ``OK`` is none).

    ``OK``: nothing but the command set the motion: the servo follows it at the full scale,
    or (``scale`` 0, zero rates) is at rest with no motion wanted (a zero twist, no command
    yet). ``ACCELERATING``: the acceleration limits slow the start or a speed-up (direction
    exact). ``DECELERATING``: the motion slows to a stop (zero twist, timed-out command) or
    slows along the new command as fast as the acceleration limits allow.
    ``VELOCITY_LIMITED``: a joint runs at its velocity limit. ``POSITION_LIMITED``: a joint's
    approach to its position limit (the solver's position gain or the servo's braking
    distance) bounds the motion. ``ELBOW_HOLD``: the hold rule at full extension slows an
    outward command. ``COMMAND_TIMEOUT``: no command arrived for longer than the timeout.
    ``REDIRECTING``: the command's joint-space direction jumped further than the
    acceleration limits allow; the previous motion brakes. ``ELBOW_SLIDE``: at the hold, a
    command within the slide band (``hold_slide_angle``) of tangential is followed with its
    outward wrist component cut: the arm slides along the hold sphere, off the commanded
    direction by ``ServoStep.directional_error``. ``SOLVER_INEXACT``: the solver's rates are
    not along the command (``Solution.regularized``: the damping of a DLS solver, a bounded
    inverse of the SC solver, a recovery into the limits): the motion is off it by
    ``ServoStep.directional_error``, measured from J(q) qdot, and J qdot = scale * twist does
    not hold. ``SOLVER_SCALED``: the solver's own scale |b| is below 1 (the SC region near a
    singularity, the solver's limits' kappa): the motion is along the command but slower.
    """

    OK = 0
    ACCELERATING = 1
    DECELERATING = 2
    VELOCITY_LIMITED = 4
    POSITION_LIMITED = 8
    ELBOW_HOLD = 16
    COMMAND_TIMEOUT = 32
    REDIRECTING = 64
    ELBOW_SLIDE = 128
    SOLVER_INEXACT = 256
    SOLVER_SCALED = 512


#: The motion follows the commanded direction exactly (J qdot = scale * twist, scale >= 0)
#: unless one of these is set; with a singularity-consistent solver ``SOLVER_INEXACT`` is
#: rare (its bounded inverses), with a DLS or pseudoinverse solver it is the rule.
OFF_DIRECTION = (
    ServoStatus.REDIRECTING
    | ServoStatus.COMMAND_TIMEOUT
    | ServoStatus.ELBOW_SLIDE
    | ServoStatus.SOLVER_INEXACT
)
#: Every flag, for decoding a compiled status word.
ALL_FLAGS = tuple(flag for flag in ServoStatus if flag.value)
