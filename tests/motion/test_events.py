"""The limits' active-set pattern the integrator splits steps at."""

from __future__ import annotations

import numpy as np

import srsik
from srsik.method.limits import DEFAULT_LIMIT_POLICY, bound_pattern


def test_bound_pattern_names_the_bound_each_joint_is_on():
    """iiwa 14 limits (deg): +-170, +-120, +-170, +-120, +-170, +-120, +-175 and 85, 85, 100,
    75, 130, 135, 135 deg/s; position_gain 10/s."""
    arm = srsik.SRSArm.kuka_iiwa14()
    high = np.radians([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0])
    speed = np.radians([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0])
    q = np.zeros(7)
    q[0] = high[0] - 0.05  # 10 * 0.05 = 0.5 rad/s < 85 deg/s: the position term bounds
    q[2] = high[2] + 0.01  # past the limit: the upper bound is 0
    rates = np.array([0.5, -speed[1], 0.0, 0.3, speed[4], -0.2, 1e-6])
    assert bound_pattern(arm, q, rates, DEFAULT_LIMIT_POLICY) == (2, -1, 3, 0, 1, 0, 0)
    # Within 1e-9 of a bound is on it; 1e-6 away is not.
    rates[0], rates[1] = 0.5 - 1e-11, -speed[1] + 1e-6
    assert bound_pattern(arm, q, rates, DEFAULT_LIMIT_POLICY)[:2] == (2, 0)
    # The lower position term: 0.02 rad above the lower limit of joint 4 (0.2 rad/s).
    q[3] = -high[3] + 0.02
    rates[3] = -0.2
    assert bound_pattern(arm, q, rates, DEFAULT_LIMIT_POLICY)[3] == -2
    # A positioning configuration (4,) and an arm without limits.
    assert bound_pattern(arm, q[:4], rates[:4], DEFAULT_LIMIT_POLICY) == (2, 0, 3, -2)
    assert bound_pattern(srsik.SRSArm.paper(), q, rates, DEFAULT_LIMIT_POLICY) == ()
