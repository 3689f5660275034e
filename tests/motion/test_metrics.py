"""Metrics on synthetic trajectories whose answers are known by construction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from srsik.method.scaling import region_threshold
from srsik.motion import metrics
from srsik.motion.simulation import Trajectory
from srsik.paths.commands import CircularWristPath


def synthetic(s4, *, command=None, achieved=None, scale=None, dt=0.1) -> Trajectory:
    s4 = np.asarray(s4, dtype=float)
    n = s4.shape[0]
    command = np.tile([0.0, 1.0, 0.0], (n, 1)) if command is None else np.asarray(command, float)
    achieved = command.copy() if achieved is None else np.asarray(achieved, float)
    return Trajectory(
        time=np.arange(n) * dt,
        q=np.zeros((n, 4)),
        qdot=np.zeros((n, 4)),
        command=command,
        achieved=achieved,
        scale=np.ones(n) if scale is None else np.asarray(scale, float),
        limit_scale=np.ones(n),
        limit_active=np.zeros(n, dtype=bool),
        exact=np.ones(n, dtype=bool),
        measures={"s4": s4, "boundary_distance": np.zeros(n)},
        wrist_center=np.zeros((n, 3)),
        flange_pose=None,
        solver_name="synthetic",
        method="rk4",
        dt=dt,
    )


@pytest.mark.parametrize(
    "s4, expected",
    [
        ([0.3, 0.1, -0.1, -0.3], [0.15]),  # linear interpolation between 0.1 and 0.2 s
        ([0.2, -0.2, 0.2], [0.05, 0.15]),
        ([1.0, 0.0, 1.0], []),  # touching zero is not a crossing
        ([1.0, 0.0, 0.0, -1.0], [0.15]),  # a run of zeros between opposite signs: its middle
        ([0.0, 0.5, 1.0], []),  # starting on zero is not a crossing
        ([0.5, 1.0, 0.0], []),  # nor is ending on it
        ([1.0, -1e-300, 1.0], [0.1, 0.1]),  # a tiny dip below zero crosses twice
    ],
)
def test_crossing_times(s4, expected):
    assert metrics.crossing_times(synthetic(s4)) == pytest.approx(expected)


def test_changes_elbow_branch():
    assert metrics.changes_elbow_branch(synthetic([0.5, -0.1, -0.5]))
    assert not metrics.changes_elbow_branch(synthetic([0.5, -0.1, 0.5]))


def test_time_in_singular_region():
    eps = region_threshold(2)
    s4 = [1.0, eps - 1e-9, 0.0, -eps + 1e-9, -1.0, -1.0]
    # Left-point rule: samples 1, 2, 3 are inside, each for one step of 0.1 s.
    assert metrics.time_in_singular_region(synthetic(s4), 2) == pytest.approx(0.3)


def test_directional_error_conventions():
    """Forwards, reflected (b < 0), sideways and stray motion, each with its known angle."""
    command = np.tile([0.0, 1.0, 0.0, 0.0, 0.0, 0.0], (4, 1))
    command[3] = [0.0, 0.0, 0.0, 0.3, 0.0, 0.0]  # a pure rotation: no linear command
    achieved = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],  # as commanded
            [0.0, -0.5, 0.0, 0.0, 0.0, 0.0],  # reflected: b = -0.5
            [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],  # 45 deg off
            [0.01, 0.0, 0.0, 0.3, 0.0, 0.0],  # stray 1 cm/s while only rotating
        ]
    )
    run = synthetic(
        [1.0, 1.0, 1.0, 1.0], command=command, achieved=achieved, scale=[1.0, -0.5, 1.0, 1.0]
    )
    errors = metrics.directional_errors(run)
    linear = errors["linear"]
    assert list(linear.valid) == [True, True, True, False]
    assert linear.against_scaled[:3] == pytest.approx([0.0, 0.0, math.pi / 4])
    # Like for like (angle to the line): the reflection is on the line, 45 deg is 45 deg.
    assert linear.to_line[:3] == pytest.approx([0.0, 0.0, math.pi / 4])
    assert linear.backwards_fraction == pytest.approx(1 / 3)
    assert linear.max_against_scaled == pytest.approx(math.pi / 4)
    assert linear.stray == pytest.approx(0.01)
    # The angular part is commanded only in the last sample, and followed there.
    angular = errors["angular"]
    assert list(angular.valid) == [False, False, False, True]
    assert angular.max_to_line == 0.0 and angular.stray == 0.0


def test_a_stalled_run_has_the_largest_angle_to_the_line():
    command = np.tile([0.0, 1.0, 0.0], (2, 1))
    achieved = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0]])
    linear = metrics.directional_errors(synthetic([1.0, 1.0], command=command, achieved=achieved))[
        "linear"
    ]
    # Standing still and moving sideways both lose the line entirely.
    assert linear.to_line == pytest.approx([math.pi / 2, math.pi / 2])
    assert linear.against_scaled[0] == math.pi


@pytest.mark.parametrize("tilted", [False, True])
def test_wrist_path_deviation_is_the_distance_to_the_circle(paper_arm, tilted):
    """Points built at known distances: c(gamma) moved by a along the circle's radius and b
    along its normal are sqrt(a^2 + b^2) from the circle (|a| < radius)."""
    directions = {}
    if tilted:
        centre = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
        directions = {"center_direction": centre, "tangent_direction": [0.0, 1.0, 0.0]}
    path = CircularWristPath(paper_arm, radius=0.3, **directions)
    rng = np.random.default_rng(4)
    gammas = np.linspace(-math.pi, math.pi, 40, endpoint=False)
    on_circle = np.array([path.position(g) for g in gammas])
    centre = on_circle.mean(axis=0)  # of points spread evenly over the whole circle
    radial = (on_circle - centre) / np.linalg.norm(on_circle - centre, axis=1)[:, None]
    normal = np.cross(radial[0], radial[10])
    normal /= np.linalg.norm(normal)
    a, b = rng.uniform(-0.2, 0.2, 40), rng.uniform(-0.2, 0.2, 40)
    points = np.vstack([on_circle, on_circle + a[:, None] * radial + b[:, None] * normal])
    run = dataclasses.replace(synthetic(np.ones(len(points))), wrist_center=points)
    deviation = metrics.wrist_path_deviation(run, path)
    assert deviation[:40].max() < 1e-15
    assert deviation[40:] == pytest.approx(np.hypot(a, b), abs=1e-14)
    assert [path.deviation(point) for point in points] == pytest.approx(deviation, abs=1e-16)
