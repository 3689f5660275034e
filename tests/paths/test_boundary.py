"""srsik.paths.boundary: contacts of a wrist path with the elbow boundaries and the path's own
singular factor at a tangent contact, against closed forms (the paper's circle, eqs. 24-25;
straight lines) and against the arm's own S4."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.paths.boundary import (
    BoundaryContact,
    TangentFactor,
    TangentWristPath,
    boundary_function,
    find_boundary_contacts,
)

ARM = srsik.SRSArm.paper()


def _circle(arm, radius, u=(1.0, 0.0, 0.0), w=(0.0, 1.0, 0.0)):
    """The tangent circle of CircularWristPath as a wrist path of gamma, and its derivative."""
    circle = srsik.CircularWristPath(arm, radius=radius, center_direction=u, tangent_direction=w)
    a, r = circle.center_distance, circle.radius

    def path(gamma):
        gamma = np.atleast_1d(gamma)
        return (
            arm.shoulder
            + np.outer(a + r * np.cos(gamma), circle.u)
            + np.outer(r * np.sin(gamma), circle.w)
        )

    def derivative(gamma):
        gamma = np.atleast_1d(gamma)
        return np.outer(-r * np.sin(gamma), circle.u) + np.outer(r * np.cos(gamma), circle.w)

    return circle, path, derivative


def test_the_paper_circle_has_one_tangent_contact_and_its_factor_is_eq_25():
    circle, path, derivative = _circle(ARM, 0.4)
    contacts = find_boundary_contacts(ARM, path, -math.pi / 2, math.pi / 2)
    assert [c.kind for c in contacts] == ["tangent"] and contacts[0].boundary == "outer"
    assert abs(contacts[0].s) < 1e-7  # g is flat to round-off within ~1e-8 of the minimum
    factor = TangentFactor(ARM, path, contacts[0], s4_sign=circle.s4_sign, derivative=derivative)
    gammas = np.array([-1.2, -0.3, -1e-2, -1e-4, -1e-7, 0.0, 1e-7, 1e-4, 1e-3, 1e-2, 0.3, 1.5])
    times = (gammas - circle.gamma_start) / circle.gamma_rate
    expected = np.array([circle.radial_velocity_over_s4(t) for t in times])
    got = factor.radial_velocity_over_s4(gammas, circle.gamma_rate)
    assert got == pytest.approx(expected, rel=1e-9)
    expected_s4 = np.array([circle.elbow_index(g) for g in gammas])
    # S4 from positions is good to ~sqrt(eps) next to the boundary (g is a difference of squares).
    assert factor.elbow_index(gammas) == pytest.approx(expected_s4, abs=1e-8)


@pytest.mark.parametrize("seed", range(6))
def test_random_tangent_circles_give_the_arm_s_own_ratio(seed):
    """Random radii and planes: the factor is finite at the contact and equals r-dot / S4 of
    the arm itself (IK of the wrist path, S4 = sin q4) away from it."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    w = np.cross(u, rng.normal(size=3))
    w /= np.linalg.norm(w)
    radius = rng.uniform(0.05, 0.45)
    circle, path, derivative = _circle(ARM, radius, u, w)
    (contact,) = find_boundary_contacts(ARM, path, -1.0, 1.0)
    factor = TangentFactor(ARM, path, contact, s4_sign=-1, derivative=derivative)
    gammas = np.array([-0.8, -0.2, -1e-3, 0.0, 1e-3, 0.2, 0.8])
    ratio = factor.radial_velocity_over_s4(gammas, 1.0)
    assert np.all(np.isfinite(ratio))
    # Independent: r-dot from the path, S4 from the law of cosines r^2 = d3^2 + d5^2 + 2 d3 d5 C4.
    points, speeds = path(gammas), derivative(gammas)
    r = np.linalg.norm(points - ARM.shoulder, axis=1)
    r_dot = np.sum((points - ARM.shoulder) * speeds, axis=1) / r
    c4 = (r**2 - ARM.d_se**2 - ARM.d_ew**2) / (2.0 * ARM.d_se * ARM.d_ew)
    s4 = -np.sign(gammas) * np.sqrt(np.maximum(1.0 - c4**2, 0.0))  # round-off at the contact
    away = np.abs(gammas) > 0.1
    assert ratio[away] == pytest.approx(r_dot[away] / s4[away], rel=1e-9)
    assert factor.elbow_index(gammas[away]) == pytest.approx(s4[away], rel=1e-12, abs=1e-12)
    # The scalar form a control loop calls agrees with the vector form, in the band too.
    inside = contact.s + factor.band * np.array([-0.9, -0.3, 0.0, 0.5])
    for gamma in np.concatenate([gammas, inside]):
        scalar = factor.radial_velocity_over_s4_at(gamma, path(gamma)[0], derivative(gamma)[0], 0.7)
        vector = factor.radial_velocity_over_s4(np.array([gamma]), 0.7)[0]
        assert scalar == pytest.approx(vector, rel=1e-12, abs=1e-14)


def test_a_line_tangent_to_the_inner_boundary():
    """p(s) = p_S + R_in e + s d with d orthogonal to e touches r_s = |d3 - d5| at s = 0 and
    stays outside it: h' = |d| / sqrt(d3 d5) exactly, so r-dot / S4 has a closed form."""
    arm = srsik.SRSArm(d_se=0.45, d_ew=0.3)
    e, d = np.array([0.0, 0.0, 1.0]), np.array([0.2, 0.1, 0.0])

    def path(s):
        return arm.shoulder + arm.inner_reach * e + np.outer(np.atleast_1d(s), d)

    contacts = find_boundary_contacts(arm, path, -1.0, 1.0)
    tangent = [c for c in contacts if c.kind == "tangent"]
    assert [c.boundary for c in tangent] == ["inner"] and abs(tangent[0].s) < 1e-7
    factor = TangentFactor(arm, path, tangent[0], s4_sign=1)  # numerical derivative
    s = np.array([-0.5, -1e-3, -1e-5, 0.0, 1e-5, 1e-3, 0.5])
    points = path(s)
    r = np.linalg.norm(points - arm.shoulder, axis=1)
    c4 = (r**2 - arm.d_se**2 - arm.d_ew**2) / (2.0 * arm.d_se * arm.d_ew)
    product = arm.d_se * arm.d_ew
    expected = np.linalg.norm(d) * math.sqrt(product) / (r * np.sqrt((1.0 - c4) / 2.0))
    assert factor.radial_velocity_over_s4(s, 1.0) == pytest.approx(expected, rel=1e-7)


def test_transversal_contacts_of_a_straight_wrist_line_are_the_quadratic_s_roots():
    rng = np.random.default_rng(3)
    start = ARM.shoulder + np.array([0.3, 0.2, 0.4])
    velocity = rng.normal(size=3)

    def path(s):
        return start + np.outer(np.atleast_1d(s), velocity)

    contacts = find_boundary_contacts(ARM, path, -5.0, 5.0)
    # |start - p_S + s v|^2 = R^2 for each boundary.
    offset = start - ARM.shoulder
    expected = []
    for radius in (ARM.outer_reach, ARM.inner_reach):
        a, b, c = velocity @ velocity, 2.0 * offset @ velocity, offset @ offset - radius**2
        disc = b * b - 4.0 * a * c
        if disc > 0.0:
            expected += [(-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)]
    expected = sorted(x for x in expected if -5.0 <= x <= 5.0)
    assert all(c.kind == "transversal" for c in contacts)
    assert [c.s for c in contacts] == pytest.approx(expected, abs=1e-12)


def test_paths_that_stay_inside_or_never_reach_have_no_contact():
    _, path, _ = _circle(ARM, 0.3)
    inside = lambda s: ARM.shoulder + 0.999 * (path(s) - ARM.shoulder)  # noqa: E731
    assert find_boundary_contacts(ARM, inside, -1.0, 1.0) == []
    assert len(find_boundary_contacts(ARM, path, 0.5, 1.0)) == 0  # the contact is at 0


def test_the_boundary_function_is_zero_on_both_spheres_and_positive_between():
    directions = np.random.default_rng(1).normal(size=(20, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    for reach, boundary in ((ARM.outer_reach, "outer"), (ARM.inner_reach, "inner")):
        on = ARM.shoulder + reach * directions
        assert np.abs(boundary_function(ARM, on, boundary)).max() < 1e-14
    between = ARM.shoulder + 0.5 * (ARM.outer_reach + ARM.inner_reach) * directions
    for boundary in ("outer", "inner"):
        assert np.all(boundary_function(ARM, between, boundary) > 0.0)


def test_bad_arguments_are_refused():
    _, path, _ = _circle(ARM, 0.4)
    with pytest.raises(InvalidParameterError, match="tangent"):
        TangentFactor(ARM, path, BoundaryContact(0.0, "transversal", "outer"), s4_sign=1)
    with pytest.raises(InvalidParameterError, match="s4_sign"):
        TangentFactor(ARM, path, BoundaryContact(0.0, "tangent", "outer"), s4_sign=0)
    with pytest.raises(InvalidParameterError, match="boundary"):
        boundary_function(ARM, np.zeros((1, 3)), "middle")
    with pytest.raises(InvalidParameterError, match="samples"):
        find_boundary_contacts(ARM, path, 0.0, 1.0, samples=2)


def _curve(arm):
    """A non-planar wrist curve that touches the outer boundary at s = 0 (r = R (1 - 0.15 s^2
    + 0.02 s^3) along a twisting direction): not a circle, not in a plane."""
    reach = arm.outer_reach

    def path(s):
        s = np.atleast_1d(s)
        a, b = 0.6 * s, 1.3 * s
        direction = np.stack([np.cos(a), np.sin(a) * np.cos(b), np.sin(a) * np.sin(b)], axis=1)
        return arm.shoulder + (reach * (1.0 - 0.15 * s**2 + 0.02 * s**3))[:, None] * direction

    def derivative(s):
        step = 1e-6
        return (path(np.atleast_1d(s) + step) - path(np.atleast_1d(s) - step)) / (2.0 * step)

    return path, derivative


@pytest.mark.parametrize("case", ["circle-0", "circle-1", "circle-2", "curve"])
def test_tangent_wrist_paths_are_followed_through_the_boundary_at_full_speed(case):
    """The path-factor rule with the path's own factor: S4 changes sign, b = 1 throughout and
    the wrist stays on the time-parameterised path (any tangent path, not only the paper's
    circle)."""
    if case == "curve":
        path, derivative = _curve(ARM)
        s4_sign = 1
    else:
        rng = np.random.default_rng(int(case[-1]))
        u = rng.normal(size=3)
        w = np.cross(u, rng.normal(size=3))
        _, path, derivative = _circle(ARM, rng.uniform(0.1, 0.45), u, w)
        s4_sign = -1
    command = TangentWristPath(ARM, path, derivative, -1.0, 1.0, duration=4.0, s4_sign=s4_sign)
    solver = srsik.PositioningSolver(ARM, rule="path_factor")
    run = srsik.simulate(solver, command.start(), command, 4.0, dt=5e-3, progress=False)
    assert run.completed
    s4 = run.measures["s4"]
    assert np.sign(s4[0]) == -s4_sign and np.sign(s4[-1]) == s4_sign
    assert np.all(run.scale == 1.0)
    on_path = path(np.array([command.s(t) for t in run.time]))
    assert np.linalg.norm(run.wrist_center - on_path, axis=1).max() < 1e-8


def test_a_tangent_wrist_path_needs_exactly_one_tangent_contact():
    _, path, derivative = _circle(ARM, 0.4)
    with pytest.raises(InvalidParameterError, match="one tangent contact"):
        TangentWristPath(ARM, path, derivative, 0.5, 1.0, duration=1.0)  # no contact

    def outside(s):
        return ARM.shoulder + 1.001 * (path(s) - ARM.shoulder)  # crosses the boundary twice

    with pytest.raises(InvalidParameterError, match="one tangent contact"):
        TangentWristPath(ARM, outside, derivative, -1.0, 1.0, duration=1.0)


def test_a_corner_on_the_boundary_is_a_turning_contact():
    """A wrist polyline out to the outer sphere and back in: g has a simple zero on each side
    of the corner and stays >= 0 (turning); a smooth tangent circle stays "tangent" and a line
    through the boundary "transversal"."""
    u = np.array([0.6, 0.3, 0.74]) / np.linalg.norm([0.6, 0.3, 0.74])
    t = np.cross(u, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    corner = ARM.shoulder + ARM.outer_reach * u
    start, end = corner - 0.25 * u + 0.1 * t, corner - 0.25 * u - 0.15 * t
    length = np.linalg.norm(corner - start)

    def polyline(s):
        s = np.atleast_1d(s)[:, None]
        first = start + np.minimum(s, length) / length * (corner - start)
        second = (np.maximum(s, length) - length) / np.linalg.norm(end - corner) * (end - corner)
        return first + second

    contacts = find_boundary_contacts(ARM, polyline, 0.0, length + np.linalg.norm(end - corner))
    assert [(c.kind, c.boundary) for c in contacts] == [("turning", "outer")]
    assert contacts[0].s == pytest.approx(length, abs=1e-9)
    _, circle, _ = _circle(ARM, 0.3)
    assert [c.kind for c in find_boundary_contacts(ARM, circle, -1.0, 1.0)] == ["tangent"]

    def line(s):
        return start + np.outer(np.atleast_1d(s), u)

    assert [c.kind for c in find_boundary_contacts(ARM, line, 0.0, 0.5)] == ["transversal"]


def _flat_contact(order, k):
    """A wrist path r(s) = R - k s^order along a great circle: a contact of that order at 0."""
    reach = ARM.outer_reach
    e1 = np.array([0.6, 0.3, 0.74]) / np.linalg.norm([0.6, 0.3, 0.74])
    e2 = np.cross(e1, [0.0, 0.0, 1.0])
    e2 /= np.linalg.norm(e2)

    def path(s):
        s = np.atleast_1d(s)[:, None]
        return ARM.shoulder + (reach - k * s**order) * (
            np.cos(s / reach) * e1 + np.sin(s / reach) * e2
        )

    return path


@pytest.mark.parametrize("order, k", [(2, 0.5), (4, 5.0), (6, 50.0)])
def test_flat_tangent_contacts_are_one_tangent_contact(order, k):
    """4th- and 6th-order contacts grow faster than quadratically: tangent, one each (g is at
    round-off along +-1 mm of the 6th-order one; that run of 0s is one contact)."""
    path = _flat_contact(order, k)
    contacts = find_boundary_contacts(ARM, path, -0.3, 0.3)
    assert [c.kind for c in contacts] == ["tangent"]
    assert abs(contacts[0].s) < 2e-3
    factor = TangentFactor(ARM, path, contacts[0], s4_sign=1)
    assert np.all(np.isfinite(factor.radial_velocity_over_s4(np.linspace(-0.2, 0.2, 41), 1.0)))


@pytest.mark.parametrize("samples", [401, 40_001, 400_001])
def test_the_kind_does_not_depend_on_the_sampling(samples):
    """The growth test reads g where it is far above round-off, not at a grid step: a tangent
    circle of radius 0.949 m (almost the outer sphere) stays tangent at any sampling."""
    _, path, _ = _circle(ARM, 0.949)
    assert [c.kind for c in find_boundary_contacts(ARM, path, -0.3, 0.3, samples=samples)] == [
        "tangent"
    ]


def test_a_path_that_ends_on_the_boundary_with_a_radial_speed_is_transversal():
    """Nothing continues after the contact, so it is not a turning one."""
    u = np.array([0.5, -0.6, 0.6]) / np.linalg.norm([0.5, -0.6, 0.6])

    def line(s):
        return ARM.shoulder + np.outer(ARM.outer_reach - 0.2 + np.atleast_1d(s), u)

    contacts = find_boundary_contacts(ARM, line, 0.0, 0.2)
    assert [(c.kind, round(c.s, 12)) for c in contacts] == [("transversal", 0.2)]


def test_a_tangent_contact_next_to_an_exit_still_has_a_factor():
    """The band is found by search (g >= 1e-6, else 1e-8, 1e-10): a contact 2.5 mm from a
    transversal one no longer refuses its factor."""
    reach = ARM.outer_reach
    e1, e2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])

    def path(s):
        s = np.atleast_1d(s)[:, None]
        radius = reach - 5.0 * s**2 + 2000.0 * np.maximum(s, 0.0) ** 3
        return ARM.shoulder + radius * (np.cos(s / reach) * e1 + np.sin(s / reach) * e2)

    contacts = find_boundary_contacts(ARM, path, -0.05, 0.02)
    assert [c.kind for c in contacts] == ["tangent", "transversal"]
    factor = TangentFactor(ARM, path, contacts[0], s4_sign=1)
    assert 0.0 < factor.band < 2.5e-3


@pytest.mark.parametrize("beyond", [0.0, 0.1, 0.25, 0.5, 0.75, 1.5])
def test_a_contact_in_the_last_grid_interval_is_found(beyond):
    """A tangent circle that ends ``beyond`` grid steps past its contact: the minimum lies at
    the range's last grid point or inside the last interval, and is still a contact."""
    _, path, _ = _circle(ARM, 0.3)
    samples = 4001
    step = 1.0 / (samples - 1)  # the range is [-0.5 - x, x] with x = beyond * step below
    end = beyond * step * (1.0 + 0.5 / (samples - 1))
    contacts = find_boundary_contacts(ARM, path, end - 1.0, end, samples=samples)
    assert [c.kind for c in contacts] == ["tangent"] and abs(contacts[0].s) < 1e-6


def test_tangent_windows_refuses_bad_arguments_by_name():
    from srsik.paths.boundary import tangent_windows

    arm = srsik.SRSArm.paper()

    def line(s):
        return arm.shoulder + np.outer(s, [0.5, 0.0, 0.0])

    good = {"contacts": [], "threshold": 0.38, "s_range": (0.0, 1.0), "samples": 11}
    for name, bad in [
        ("threshold", math.nan),
        ("threshold", 0.0),
        ("samples", 1),
        ("samples", 2.5),
        ("contacts", None),
        ("contacts", [1.0]),
        ("s_range", (1.0, 0.0)),
        ("s_range", 1.0),
    ]:
        arguments = good | {name: bad}
        with pytest.raises(srsik.exceptions.InvalidParameterError, match=name):
            tangent_windows(
                arm,
                line,
                arguments["contacts"],
                arguments["threshold"],
                arguments["s_range"],
                samples=arguments["samples"],
            )
    assert tangent_windows(arm, line, **{k: v for k, v in good.items() if k != "samples"}) == ()
