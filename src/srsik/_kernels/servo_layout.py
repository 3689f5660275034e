"""Offsets of the servo kernel's flat arrays (``srsik._kernels.servo_kernels``), shared with
the numpy reference (``srsik.servo.cycle``) so both read and write the same slots. Plain
integers; importing this module does not import numba."""

from __future__ import annotations

# ------------------------------------------------------------------ parameters (read only)
DT = 0  # the control period, s
HOLD_ON = 1  # 1 for boundary="hold"
R_HOLD = 2  # the shoulder-wrist distance at the hold margin, m
HOLD_GAIN = 3  # 1/s
D_SE, D_EW = 4, 5  # shoulder-elbow and elbow-wrist lengths, m
SIGN4, OFFSET4 = 6, 7  # model q4 = SIGN4 * robot q4 + OFFSET4
POSITION_GAIN = 8  # the solver's LimitPolicy.position_gain (0: no position bound in u)
ACCELERATIONS = 9  # 7 entries, rad/s^2
SPEEDS = 16  # 7 entries: the servo's joint speed bounds, rad/s
BRAKE_LOWER, BRAKE_UPPER = 23, 30  # 7 entries each: the limits less the margin (+-inf: none)
LOWER, UPPER = 37, 44  # 7 entries each: the arm's limits (+-inf: none)
SLIDE_SIN1, SLIDE_SIN2 = 51, 52  # sin(hold_slide_angle), sin(2 hold_slide_angle): 0 for none
WRIST_LEVER = 53  # |p_tcp - p_wrist|, m: |v_w| <= |v| + WRIST_LEVER |omega|
PARAMETER_SIZE = 54

# ------------------------------------------------------------------ one cycle's results
QDOT = 0  # 7 joint rates, rad/s
Q_NEXT = 7  # 7 joint angles, rad
SCALE = 14  # achieved / commanded twist
STATUS = 15  # ServoStatus bits
LIMITING_JOINT = 16  # 0-based, -1 for none
ABS_S4 = 17  # |sin q4|
WRIST_DISTANCE = 18  # r, m
HOLD_DISTANCE = 19  # r_hold - r, m
TIME_SCALE = 20  # lambda (following) or mu (braking)
HOLD = 21  # the hold factor h (along the slid twist in a slide: fade times the check)
DIRECTIONAL_ERROR = 22  # rad, the angle between the twist followed and the command
SLIDE = 23  # the slide's fade f (0: no slide; -1: the cycle asks for a slide, see servo.py)
RADIAL = 24  # dr/dt of the solver's rates, m/s (0 where it counts as tangential)
OUTPUT_SIZE = 25

# ------------------------------------------------------------------ status bits (ServoStatus)
ACCELERATING, DECELERATING, VELOCITY_LIMITED, POSITION_LIMITED = 1, 2, 4, 8
ELBOW_HOLD, COMMAND_TIMEOUT, REDIRECTING, ELBOW_SLIDE = 16, 32, 64, 128
SOLVER_INEXACT, SOLVER_SCALED = 256, 512

#: Relative margin under which a rate counts as at its bound (status flags only).
AT_BOUND = 1e-9
#: SOLVER_SCALED is reported where the solver's own |scale| is below 1 - this.
SCALED_TOLERANCE = 1e-9
#: A radial wrist speed at most this fraction of the wrist speed bound is tangential.
ROUND_OFF = 1e-9
#: ELBOW_HOLD is reported where the hold slows the motion below 1 - this (a slide cut to the
#: approach speed leaves h = 1 up to round-off, which must not flip the flag).
HOLD_FLAG_TOLERANCE = 1e-9
