"""Commands: the constant twist's curve and the circle of Fig. 4 against independent geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model.rotations import rotation_angle
from srsik.paths.commands import CircularWristPath, CommandSample, ConstantTwist

TWIST = np.array([0.1, 0.4, -0.2, 0.2, -0.1, 0.3])


def test_constant_twist_curve_has_the_twist_as_velocity(paper_arm):
    command = ConstantTwist(TWIST)
    start = paper_arm.fk(np.radians([70, 20, 20, 50, 50, 20, 0]))
    h = 1e-6
    for s in (-1.0, 0.0, 0.7, 3.0):
        plus, minus = command.reference_pose(start, s + h), command.reference_pose(start, s - h)
        assert np.allclose((plus[:3, 3] - minus[:3, 3]) / (2 * h), TWIST[:3], atol=1e-8)
        rate = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ command.reference_pose(start, s)[:3, :3].T
        assert np.allclose([rate[2, 1], rate[0, 2], rate[1, 0]], TWIST[3:], atol=1e-8)
    assert np.allclose(command.reference_pose(start, 0.0), start)
    assert command(1.0, None) is command.twist


def test_constant_twist_deviation(paper_arm):
    command = ConstantTwist(TWIST)
    start = paper_arm.fk(np.zeros(7))
    on_curve = command.reference_pose(start, 1.3)
    position, orientation = command.deviation(start, on_curve)
    assert position < 1e-12 and orientation < 1e-12
    off = on_curve.copy()
    off[:3, 3] += (
        0.01 * np.cross(TWIST[:3], [0, 0, 1]) / np.linalg.norm(np.cross(TWIST[:3], [0, 0, 1]))
    )
    assert command.deviation(start, off)[0] == pytest.approx(0.01)
    assert command.path_parameter(start, off[:3, 3]) == pytest.approx(1.3)


def test_rotation_angle_is_accurate_near_zero_and_pi():
    from srsik.model.rotations import exp_so3

    for angle in (1e-9, 0.3, math.pi - 1e-7):
        axis = np.array([0.3, -0.5, 0.81])
        axis /= np.linalg.norm(axis)
        assert rotation_angle(exp_so3(angle * axis)) == pytest.approx(angle, rel=1e-6)


@pytest.fixture
def circle(paper_arm):
    return CircularWristPath(paper_arm, radius=0.4, duration=10.0, s4_sign=-1)


def test_circle_geometry_is_tangent_to_the_boundary(paper_arm, circle):
    assert circle.center_distance == pytest.approx(0.55)
    assert np.allclose(circle.position(-math.pi / 2), [0.55, -0.4, 0.0])
    assert np.linalg.norm(circle.position(0.0) - paper_arm.shoulder) == pytest.approx(0.95)
    for gamma in np.linspace(-1.5, 1.5, 31):
        r_s = np.linalg.norm(circle.position(gamma) - paper_arm.shoulder)
        assert r_s <= 0.95 + 1e-15
        assert circle.shoulder_wrist_distance(gamma) == pytest.approx(r_s)
        assert circle.deviation(circle.position(gamma)) < 1e-15


def test_circle_velocity_is_the_derivative_of_its_position(circle):
    h = 1e-6
    for t in (0.5, 4.0, 5.0, 9.5):
        numeric = (circle.position(circle.gamma(t + h)) - circle.position(circle.gamma(t - h))) / (
            2 * h
        )
        assert np.allclose(circle.velocity(t), numeric, atol=1e-8)
    # The end point belongs to the motion (the last integrator stage needs it); after it, rest.
    assert np.allclose(circle.velocity(10.0), circle.velocity(10.0 - 1e-12))
    assert np.array_equal(circle.velocity(10.0 + 1e-9), np.zeros(3))
    assert np.allclose(np.linalg.norm(circle.velocity(3.0)), 0.4 * math.pi / 10)


def test_eq24_elbow_index_matches_the_triangle(paper_arm, circle):
    """|S4| from eq. (24) equals |sin q4| of the elbow angle that gives the path's r_s."""
    for gamma in np.linspace(-1.5, 1.5, 31):
        r_s = circle.shoulder_wrist_distance(gamma)
        c4 = (r_s**2 - 0.45**2 - 0.5**2) / (2 * 0.45 * 0.5)
        # sqrt(1 - c4^2) amplifies round-off to ~1e-8 at the tangency point (c4 = 1).
        expected = math.sqrt(max(1 - c4**2, 0.0))
        assert abs(circle.elbow_index(gamma)) == pytest.approx(expected, abs=1e-7)
    # The sign of eq. (24) is negative: S4 > 0 before the tangency point, < 0 after.
    assert circle.elbow_index(-0.5) > 0 > circle.elbow_index(0.5)


def test_radial_ratio_times_s4_is_the_radial_speed(circle):
    """(W p_z / S4) * S4(eq. 24) equals d r_s / dt along the path, by central differences."""
    h = 1e-6
    for t in (0.5, 3.0, 4.9, 5.2, 8.0):
        drs = (
            circle.shoulder_wrist_distance(circle.gamma(t + h))
            - circle.shoulder_wrist_distance(circle.gamma(t - h))
        ) / (2 * h)
        ratio = circle.radial_velocity_over_s4(t)
        assert ratio * circle.elbow_index(circle.gamma(t)) == pytest.approx(drs, rel=1e-6)
    # Finite and continuous at the tangency point (t = 5 s, gamma = 0).
    assert circle.radial_velocity_over_s4(5.0) == pytest.approx(
        circle.radial_velocity_over_s4(5.0 + 1e-7), rel=1e-6
    )
    sample = circle(5.0, None)
    assert isinstance(sample, CommandSample) and np.isfinite(sample.radial_velocity_over_s4)


def test_printed_eq25_sign_is_opposite(circle):
    """Eq. (25) as printed, +|p| (a/r_s) 2 sin(g/2) cos(g/2), has the wrong sign."""
    t = 2.0
    gamma = circle.gamma(t)
    printed = (
        np.linalg.norm(circle.velocity(t))
        * circle.center_distance
        / circle.shoulder_wrist_distance(gamma)
        * 2
        * math.sin(gamma / 2)
        * math.cos(gamma / 2)
    )
    actual = circle.radial_velocity_over_s4(t) * circle.elbow_index(gamma)
    assert actual == pytest.approx(-printed, rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"radius": 0.0}, "radius"),
        ({"radius": 0.95}, "radius"),
        ({"duration": -1.0}, "duration"),
        ({"s4_sign": 0}, "s4_sign"),
        ({"tangent_direction": (1.0, 0.0, 0.0)}, "orthogonal"),
        ({"radius": 0.475, "gamma_start": -math.pi}, "leaves the workspace"),
    ],
)
def test_circle_parameters_are_checked(paper_arm, kwargs, fragment):
    with pytest.raises(InvalidParameterError, match=fragment):
        CircularWristPath(paper_arm, **kwargs)


def test_twist_without_translation_has_no_line():
    command = ConstantTwist([0, 0, 0, 0.1, 0, 0])
    with pytest.raises(InvalidParameterError, match="linear velocity"):
        command.path_parameter(np.eye(4), np.zeros(3))
    with pytest.raises(srsik.exceptions.ShapeError):
        ConstantTwist([0, 0, 1])


def test_directions_are_normalised(paper_arm):
    path = CircularWristPath(
        paper_arm, center_direction=(2.0, 0.0, 0.0), tangent_direction=(0, 3, 0)
    )
    assert np.allclose(path.position(0.0), [0.95, 0.0, 0.0])


def test_a_mismatched_elbow_branch_is_refused(paper_arm, circle):
    """s4_sign = -1 expects S4 > 0 before the tangency point; q4 < 0 contradicts it."""
    q = np.radians([143.973, -137.310, 0.0, -88.727])
    with pytest.raises(srsik.exceptions.InvalidInputError, match="s4_sign=-1 does not match"):
        circle(0.0, q)
    assert circle(0.0, -q * np.array([-1, -1, -1, 1])) is not None  # the right branch


def test_the_circle_is_followed_to_its_end_point(paper_arm, circle):
    """The last RK4 stage sees the path's velocity: the wrist ends on the path's end point."""
    q0 = np.radians([143.973, -137.310, 0.0, 88.727])
    solver = srsik.PositioningSolver(paper_arm, rule="path_factor")
    for dt in (0.05, 0.01):
        run = srsik.simulate(solver, q0, circle, 10.0, dt, progress=False)
        end = paper_arm.wrist_center(run.q[-1])
        assert np.linalg.norm(end - circle.position(math.pi / 2)) < 2e-5
