"""PathFollower.run's start guard: a flange far from the path's pose at s0 is refused.

The distances in the messages are measured here independently: the flange position from the
arm's FK and the angle of R_path R^T from its trace.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model.rotations import exp_so3
from srsik.motion.following import START_TOLERANCE, PathFollower, StraightPath

ARM = srsik.SRSArm.paper()
Q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
START = ARM.fk(Q0)
END = ARM.fk(Q0 + np.radians([-10.0, 8.0, 0.0, -12.0, 0.0, 0.0, 0.0]))


def _follower() -> PathFollower:
    return PathFollower(srsik.SingularityConsistentSolver(ARM), StraightPath(START, END), 0.05)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    """The rotation angle between two poses' orientations, from the trace."""
    cosine = (np.trace(a[:3, :3] @ b[:3, :3].T) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, cosine)))


def test_a_start_0_44_m_off_is_refused_with_its_distance():
    """The lunge the guard is for: 0.44 m from the path's start the feedback would pull the
    arm over at its rate limits; refused, the message naming the distance in m and rad."""
    far = Q0 + np.radians([0.0, -28.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    distance = float(np.linalg.norm(ARM.fk(far)[:3, 3] - START[:3, 3]))
    assert distance == pytest.approx(0.44, abs=0.01)
    angle = _angle(ARM.fk(far), START)
    with pytest.raises(InvalidParameterError) as raised:
        _follower().run(far, 0.1, dt=1e-3, progress=False)
    message = str(raised.value)
    assert f"{distance:.3g} m" in message and f"{angle:.3g} rad" in message
    assert "q0" in message and "start_tolerance" in message


def test_an_orientation_alone_off_is_refused():
    """The flange on the path's start position, turned 0.3 rad (> 0.2 rad): refused; a
    0.1 rad turn is the feedback's job (it is removed during the run)."""
    follower = _follower()
    for angle, refused in ((0.3, True), (0.1, False)):
        target = START.copy()
        target[:3, :3] = exp_so3(np.array([0.0, angle, 0.0])) @ START[:3, :3]
        q = srsik.ik(ARM, target, srsik.arm_angle(ARM, Q0), srsik.branch(ARM, Q0))
        assert np.linalg.norm(ARM.fk(q)[:3, 3] - START[:3, 3]) < 1e-9
        assert _angle(ARM.fk(q), START) == pytest.approx(angle, abs=1e-9)
        if refused:
            with pytest.raises(InvalidParameterError, match=rf"m and {angle:.3g} rad"):
                follower.run(q, 0.1, dt=1e-3, progress=False)
        else:
            run = follower.run(q, 0.5, dt=1e-3, progress=False)
            assert run.orientation_error[0] == pytest.approx(angle, abs=1e-9)
            assert run.orientation_error[-1] < 1e-3


def test_the_distance_is_to_the_pose_at_s0():
    """Starting mid-path: the configuration on the path's pose at s0 is accepted with that s0
    and refused from s_start (it is 0.09 m from there)."""
    follower, path = _follower(), StraightPath(START, END)
    s0 = 0.9 * path.s_end
    q = srsik.ik(ARM, path.pose(s0), srsik.arm_angle(ARM, Q0), srsik.branch(ARM, Q0))
    assert np.linalg.norm(path.pose(s0)[:3, 3] - START[:3, 3]) > START_TOLERANCE[0]
    run = follower.run(q, 0.05, dt=1e-3, s0=s0, progress=False)
    assert run.s[0] == s0 and run.position_error[0] < 1e-9
    with pytest.raises(InvalidParameterError, match="at s = 0 "):
        follower.run(q, 0.05, dt=1e-3, progress=False)


def test_the_tolerance_is_the_documented_default_and_can_be_widened_or_dropped():
    far = Q0 + np.radians([0.0, -28.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    follower = _follower()
    assert START_TOLERANCE == (0.05, 0.2)
    assert "start_tolerance" in (PathFollower.run.__doc__ or "")
    wide = follower.run(far, 0.01, dt=1e-3, start_tolerance=(1.0, 3.0), progress=False)
    unchecked = follower.run(far, 0.01, dt=1e-3, start_tolerance=None, progress=False)
    assert np.array_equal(wide.q, unchecked.q) and wide.position_error[0] > 0.3


@pytest.mark.parametrize(
    "tolerance", [0.05, (0.05,), (-1.0, 0.2), (0.05, math.nan), ("a", 0.2), (0.0, 0.2)]
)
def test_a_bad_tolerance_is_refused_by_name(tolerance):
    with pytest.raises(InvalidParameterError, match="start_tolerance"):
        _follower().run(Q0, 0.01, dt=1e-3, start_tolerance=tolerance, progress=False)
