"""A near-uniform set of K rotations: the super-Fibonacci spiral of M. Alexa, "Super-Fibonacci
Spirals: Fast, Low-Discrepancy Sampling of SO(3)", CVPR 2022.

Sample i of K (s = i + 1/2) is the unit quaternion (r sin a, r cos a, R sin b, R cos b) with
r = sqrt(s / K), R = sqrt(1 - s / K), a = 2 pi s / phi, b = 2 pi s / psi, phi = sqrt(2) and psi
the real root of psi^4 = psi + 4 (1.5337511687552...). The set is deterministic, its
quaternions cover the unit 3-sphere with low discrepancy (so the rotations cover SO(3) nearly
uniformly for every K, not only for special counts), and K = 1 gives one arbitrary rotation.
"""

from __future__ import annotations

import math

import numpy as np

from srsik._validation import check_integer

#: The real root of psi^4 = psi + 4 (Alexa 2022, eq. 7).
PSI = 1.533751168755204288118041
#: The most rotations :func:`super_fibonacci_rotations` makes.
MAX_ROTATIONS = 10**7


def super_fibonacci_rotations(count: int) -> np.ndarray:
    """``count`` rotation matrices (count, 3, 3) of the super-Fibonacci spiral (module
    docstring), each proper and orthonormal to round-off.

    Raises:
        InvalidParameterError: ``count`` not an integer in [1, MAX_ROTATIONS].
    """
    count = check_integer(count, "orientations", 1, MAX_ROTATIONS)
    s = np.arange(count) + 0.5
    t = s / count
    r, big = np.sqrt(t), np.sqrt(1.0 - t)
    alpha = 2.0 * math.pi * s / math.sqrt(2.0)
    beta = 2.0 * math.pi * s / PSI
    x, y = r * np.sin(alpha), r * np.cos(alpha)
    z, w = big * np.sin(beta), big * np.cos(beta)
    return quaternion_matrices(np.stack([w, x, y, z], axis=1))


def quaternion_matrices(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices (K, 3, 3) of unit quaternions (K, 4) given as (w, x, y, z)."""
    w, x, y, z = quaternions.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )
