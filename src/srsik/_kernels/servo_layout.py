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
PARAMETER_SIZE = 51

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
HOLD = 21  # the hold factor h
OUTPUT_SIZE = 22

# ------------------------------------------------------------------ status bits (ServoStatus)
ACCELERATING, DECELERATING, VELOCITY_LIMITED, POSITION_LIMITED = 1, 2, 4, 8
ELBOW_HOLD, COMMAND_TIMEOUT, REDIRECTING = 16, 32, 64

#: Relative margin under which a rate counts as at its bound (status flags only).
AT_BOUND = 1e-9
