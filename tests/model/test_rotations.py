"""srsik.model.rotations: the rotation-vector log is the inverse of Rodrigues' exp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from srsik.model.rotations import exp_so3, left_jacobian_so3, log_so3, rotation_angle


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-7, 0.3, 2.0, math.pi - 1e-4, math.pi - 1e-9])
def test_log_inverts_exp(angle):
    rng = np.random.default_rng(int(angle * 1e3) % 97)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        vector = angle * axis
        rotation = exp_so3(vector)
        recovered = log_so3(rotation)
        # Near pi the axis is known to ~sqrt(eps) (the skew part vanishes there).
        tolerance = 1e-12 if angle < 3.0 else 1e-7
        assert recovered == pytest.approx(vector, abs=tolerance)
        assert np.allclose(exp_so3(recovered), rotation, atol=1e-12)
        assert rotation_angle(rotation) == pytest.approx(angle, abs=1e-12)


def test_log_of_a_rotation_by_pi_is_a_valid_half_turn():
    rotation = np.diag([1.0, -1.0, -1.0])  # pi about x
    vector = log_so3(rotation)
    assert abs(np.linalg.norm(vector) - math.pi) < 1e-12
    assert np.allclose(exp_so3(vector), rotation, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-4, 0.3, 1.5, 3.0])
def test_the_left_jacobian_gives_the_world_angular_velocity(angle):
    """d/dt exp(phi(t)) exp(phi(t))^T = [J_l(phi) phi-dot]x, by central differences."""
    rng = np.random.default_rng(int(angle * 1e3))
    axis = rng.normal(size=3)
    phi = angle * axis / np.linalg.norm(axis)
    rate = rng.normal(size=3)
    step = 1e-6
    ahead, behind = exp_so3(phi + step * rate), exp_so3(phi - step * rate)
    omega = log_so3(ahead @ behind.T) / (2 * step)
    assert left_jacobian_so3(phi) @ rate == pytest.approx(omega, abs=1e-9)
