"""Where the compiled kernels read their parameters and write their results (flat float64 arrays).

Shared by the kernels and by the Python side that fills and reads the arrays, so both use the
same offsets. Plain integers: numba freezes them as compile-time constants.
"""

from __future__ import annotations

# ------------------------------------------------------------------ parameters (read only)
D_BS, D_SE, D_EW, D_WF = 0, 1, 2, 3
REGION_ORDER = 4  # n of eq. (17)
ELBOW_SIGN = 5
RULE = 6  # 0: singularity-consistent scale, 1: path factor
SHOULDER_THRESHOLD, PLANAR_THRESHOLD, WRIST_THRESHOLD = 7, 8, 9  # Regularization
HAS_JOINT_MAP = 10  # 1 when joint_signs / joint_offsets are not the identity
JOINT_SIGNS = 11  # 7 entries
JOINT_OFFSETS = 18  # 7 entries
HAS_BASE = 25  # 1 when base_pose is not the identity
BASE_ROTATION = 26  # 9 entries, row-major world_R_base
HAS_POSITION_LIMITS = 35
LOWER_LIMITS = 36  # 7 entries
UPPER_LIMITS = 43  # 7 entries
HAS_VELOCITY_LIMITS = 50
MAX_RATES = 51  # 7 entries
LIMITS_ON = 58  # 1 when the solver respects the limits (a LimitPolicy is set)
POSITION_GAIN, SELF_MOTION_GAIN, SELF_MOTION_SPEED = 59, 60, 61
REGION_THRESHOLD = 62  # eps = sin(pi / 2^(n+1)) of eq. (18), corrected
DIAGNOSTICS = 63  # 1: keep J-bar_omega for its sigma_min (WRIST_MATRIX; solve, not batch)
# srsik.method.limits.avoidance_rate's gradient of H per joint, 2 (q - middle) / half^2: precomputed
# middle and 2 / half^2 (0 for a joint without a finite range).
LIMIT_MIDDLES, LIMIT_WEIGHTS = 64, 71  # 7 entries each
HAS_TOOL = 78  # 1 when the arm has a tool (SRSArm.tool_pose)
TOOL_OFFSET = 79  # 3 entries: p_tcp - p_f in the model's flange frame (tip rotation applied)
SELF_MOTION_WEIGHT = 82  # LimitPolicy.self_motion_weight
OUTSIDE_LIMIT_TOLERANCE = 83  # LimitPolicy.outside_tolerance (round-off without a policy)
PARAMETER_SIZE = 84

RULE_SINGULARITY_CONSISTENT, RULE_PATH_FACTOR = 0.0, 1.0

# ------------------------------------------------------------------ one step's results
QDOT = 0  # 7 robot joint rates, rad/s
SCALE = 7  # the applied b (times the limits' kappa)
VELOCITY_SCALE = 8  # kappa
AVOIDANCE_RATE = 9  # self-motion speed of the limit avoidance, rad/s
LIMITING_JOINTS = 10  # 2 entries, -1 for none
S4, R_S, S2, C3, SHOULDER_INDEX, S6, C5 = 12, 13, 14, 15, 16, 17, 18  # SingularityMeasures
WRIST_SIGMA_MIN = 19
PLANAR_ACTIVE, SHOULDER_ACTIVE, WRIST_ACTIVE = 20, 21, 22  # 1.0 where a bounded inverse acted
Q_COPY = 23  # 7 entries: the configuration solved at
COMMAND = 30  # 6 entries: the twist followed (world frame; of the TCP with a tool)
# Scratch space of the joint-limit step (no heap allocation where the limits do not bind):
# 4 vectors of 7 in use, 4 more free.
LIMIT_LOWER, LIMIT_UPPER, LIMIT_TASK, LIMIT_NULL = 36, 43, 50, 57
LIMIT_FIRST, LIMIT_SECOND, LIMIT_SLOPE, LIMIT_MOVING = 64, 71, 78, 85
# With the diagnostics, where the closed form solved the wrist: the normalised J-bar_omega
# (3, 4) row-major, whose smallest singular value Solution.wrist_sigma_min computes (an SVD)
# when it is read (WRIST_SIGMA_MIN is NaN until then).
WRIST_MATRIX = 92
OUTPUT_SIZE = 104

# ------------------------------------------------------------------ status codes
OK = 0
NON_FINITE_INPUT = 1  # NaN, inf or beyond srsik._validation.MAX_MAGNITUDE
WRIST_AT_SHOULDER = 2
SELF_MOTION_UNDEFINED = 3
WRONG_SHAPE = 4
OUTSIDE_LIMITS = 5  # a joint past a position limit: the reference raises or recovers

# ------------------------------------------------------------------ a baseline step's results
BASELINE_QDOT = 0  # 7 joint rates (the first 4 for the positioning subchain), rad/s
BASELINE_MEASURES = 7  # s4, r_s, s2, c3, shoulder_index, s6, c5 (NaN without joints 5-7)
DAMPED, INEXACT, CLIPPED_MASK = 14, 15, 16  # flags; bit i of the mask: joint i was clipped
BASELINE_OUTPUT_SIZE = 17
PSEUDOINVERSE, DAMPED_FIXED, DAMPED_ADAPTIVE = 0, 1, 2  # the baseline kinds
