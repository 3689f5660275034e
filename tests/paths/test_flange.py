"""srsik.paths.flange: every path's tangent against central differences of its pose, the
wrist path's derivative against differences of the wrist centre, and the validation."""

from __future__ import annotations

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model.rotations import exp_so3, log_so3, rotation_angle
from srsik.paths.flange import (
    ArcPath,
    CompositePath,
    SplinePath,
    StraightPath,
    WristPath,
    pose_distance,
)

ARM = srsik.SRSArm.paper()
Q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])
START = ARM.fk(Q0)


def _differences(path, s, step=1e-6):
    ahead, behind = path.pose(s + step), path.pose(s - step)
    velocity = (ahead[:3, 3] - behind[:3, 3]) / (2 * step)
    rate = log_so3(ahead[:3, :3] @ behind[:3, :3].T) / (2 * step)
    return np.concatenate([velocity, rate])


def _waypoints():
    rng = np.random.default_rng(5)
    steps = rng.uniform(-0.1, 0.1, size=(5, 3))
    steps[0] = 0.0
    return START[:3, 3] + np.cumsum(steps, axis=0), rng


def _spline(turning=True):
    points, rng = _waypoints()
    if not turning:
        return SplinePath(points, START[:3, :3])
    turns = np.cumsum(rng.uniform(-0.3, 0.3, size=(5, 3)), axis=0)
    turns[0] = 0.0
    return SplinePath(points, [exp_so3(turn) @ START[:3, :3] for turn in turns])


def _polyline():
    middle, end = START.copy(), START.copy()
    middle[:3, 3] += [0.1, 0.05, 0.0]
    middle[:3, :3] = exp_so3(np.array([0.0, 0.0, 0.4])) @ START[:3, :3]
    end[:3, 3] = middle[:3, 3] + [0.0, 0.1, -0.05]
    arc = ArcPath(end, end[:3, 3] + [0.05, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0, rotate=True)
    return CompositePath([StraightPath(START, middle), StraightPath(middle, end), arc])


@pytest.mark.parametrize(
    "path", [_spline(), _spline(turning=False), _polyline()], ids=["spline", "held", "polyline"]
)
def test_tangents_are_the_derivative_of_the_pose(path):
    corners = getattr(path, "corners", np.array([]))
    for s in np.linspace(path.s_start + 1e-3, path.s_end - 1e-3, 23):
        if corners.size and np.min(np.abs(corners - s)) < 1e-5:
            continue  # a corner: the one-sided tangents differ
        assert path.tangent(s) == pytest.approx(_differences(path, s), abs=2e-8)
    assert np.allclose(path.pose(path.s_start), START, atol=1e-15)


def test_a_spline_passes_through_its_waypoints_and_is_c2():
    path = _spline()
    points, _ = _waypoints()
    for knot, point in zip(path.knots, points, strict=True):
        assert path.pose(knot)[:3, 3] == pytest.approx(point, abs=1e-15)
    # The tangent is continuous across the interior knots (both sides agree to O(step)).
    for knot in path.knots[1:-1]:
        assert path.tangent(knot - 1e-9) == pytest.approx(path.tangent(knot + 1e-9), abs=1e-6)


def test_a_composite_path_runs_its_segments_in_order():
    path = _polyline()
    first = path.segments[0]
    assert path.corners == pytest.approx([first.s_end, first.s_end + path.segments[1].s_end])
    end = path.segments[-1].pose(path.segments[-1].s_end)
    assert max(pose_distance(path.pose(path.s_end), end)) < 1e-15
    # At a corner the tangent is the next segment's; just before it, the previous one's.
    corner = path.corners[0]
    assert path.tangent(corner) == pytest.approx(path.segments[1].tangent(0.0))
    assert path.tangent(np.nextafter(corner, 0.0)) == pytest.approx(first.tangent(first.s_end))


def test_the_wrist_path_and_its_derivative():
    """w(s) is the wrist centre of the pose (the arm's own FK at a configuration on it) and
    w' matches central differences of w."""
    path = _spline()
    wrist = WristPath(ARM, path)
    assert wrist(np.array([0.0]))[0] == pytest.approx(ARM.wrist_center(Q0), abs=1e-15)
    s = np.linspace(0.01, path.s_end - 0.01, 9)
    step = 1e-6
    differences = (wrist(s + step) - wrist(s - step)) / (2 * step)
    assert wrist.derivative(s) == pytest.approx(differences, abs=1e-8)
    single = np.array([wrist(np.array([x]))[0] for x in s])  # the batch and single paths agree
    assert wrist(s) == pytest.approx(single, abs=1e-15)


def test_bad_paths_are_refused():
    with pytest.raises(InvalidParameterError, match="positions"):
        SplinePath(np.zeros((1, 3)), np.eye(3))
    with pytest.raises(InvalidParameterError, match="equal consecutive"):
        SplinePath([[0, 0, 0], [0, 0, 0], [1, 0, 0]], np.eye(3))
    with pytest.raises(InvalidParameterError, match="orientations"):
        SplinePath([[0, 0, 0], [1, 0, 0]], np.eye(2))
    with pytest.raises(InvalidParameterError, match="no rotation"):
        SplinePath([[0, 0, 0], [1, 0, 0]], [np.eye(3), 2 * np.eye(3)])
    with pytest.raises(InvalidParameterError, match="pi/2 or more between"):
        SplinePath([[0, 0, 0], [1, 0, 0]], [np.eye(3), exp_so3(np.array([2.0, 0, 0]))])
    quarter = [exp_so3(np.array([0.0, 0.0, 0.45 * k * np.pi])) for k in range(5)]
    with pytest.raises(InvalidParameterError, match="3 pi / 2 or more"):
        SplinePath(np.outer(np.arange(5.0), [1.0, 0.0, 0.0]), quarter)
    away = START.copy()
    away[:3, 3] += 0.1
    with pytest.raises(InvalidParameterError, match="segment 1 starts"):
        CompositePath([StraightPath(START, away), StraightPath(START, away)])
    with pytest.raises(InvalidParameterError, match="empty"):
        CompositePath([])
    scaled = START.copy()
    scaled[:3, :3] *= 1.5
    with pytest.raises(InvalidParameterError, match="rigid transform"):
        StraightPath(scaled, away)
    mirrored = START.copy()
    mirrored[:3, 0] *= -1.0
    with pytest.raises(InvalidParameterError, match="rigid transform"):
        ArcPath(mirrored, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0)
    with pytest.raises(InvalidParameterError, match="axis"):
        ArcPath(START, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0)


def test_a_spline_turns_the_short_way_past_pi():
    """Waypoints 0, 0.45 pi, 0.9 pi, -0.9 pi (= 1.1 pi) about z: the last piece turns 0.2 pi,
    not 1.8 pi the other way (the rotation vectors are unwrapped), and every waypoint is met."""
    z = np.array([0.0, 0.0, 1.0])
    rotations = [exp_so3(angle * np.pi * z) for angle in (0.0, 0.45, 0.9, -0.9)]
    path = SplinePath(np.outer(np.arange(4.0), [1.0, 0.0, 0.0]), rotations)
    for knot, rotation in zip(path.knots, rotations, strict=True):
        assert rotation_angle(path.pose(knot)[:3, :3] @ rotation.T) < 1e-12
    for s in np.linspace(path.knots[2], path.knots[3], 21):
        turned = path.pose(s)[:3, :3]
        assert rotation_angle(turned @ rotations[2].T) <= 0.21 * np.pi
        assert rotation_angle(turned @ rotations[3].T) <= 0.21 * np.pi
        assert path.tangent(s) == pytest.approx(_differences(path, s), abs=2e-8)
