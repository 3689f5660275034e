"""Bounded inverses for the places where the decomposition itself degenerates.

The paper's decomposition cancels the elbow pole 1/S4 analytically. It has other, genuine
rank losses (``docs/derivation.md`` section 9): the self-motion Gram D -> 0 at the
north pole and the internal shoulder singularity, W J-bar_v near the folded arm, and J-bar_omega
at S6 = 0 with S2, C5 or S4 = 0. There no exact bounded solution exists, so the reciprocal 1/x
is replaced, below a threshold t, by the cubic

    g(x) = x (2 t^2 - x^2) / t^4,

which matches 1/x and its slope at x = t (C1 transition), vanishes at 0 and never exceeds
(4/3) sqrt(2/3) / t = 1.089 / t. Above the threshold the inverse is exact; below it the solution
is bounded and the caller reports the resulting directional error.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Relative residual ||J qdot - v|| / ||v|| above which a least-squares solution (the
#: baselines') is reported as inexact.
EXACTNESS_TOLERANCE = 1e-9


def filtered_reciprocal(x: float, threshold: float) -> tuple[float, bool]:
    """Return (1/x or its bounded C1 replacement g(x), whether the filter acted)."""
    if abs(x) >= threshold:
        return 1.0 / x, False
    t2 = threshold * threshold
    return x * (2.0 * t2 - x * x) / (t2 * t2), True


class FilteredPinv(NamedTuple):
    """Result of :func:`filtered_pinv`.

    Attributes:
        pinv: The filtered pseudoinverse, shape of the transposed matrix.
        sigma_min: Smallest singular value of the matrix.
        active: Whether any singular value was filtered.
        right_singular_vectors: All right singular vectors as rows (full V^T); for a wide
            matrix its last row spans the kernel.
    """

    pinv: np.ndarray
    sigma_min: float
    active: bool
    right_singular_vectors: np.ndarray


def filtered_pinv(matrix: np.ndarray, threshold: float) -> FilteredPinv:
    """Pseudoinverse with the singular values below ``threshold`` filtered by g.

    Equals ``numpy.linalg.pinv(matrix)`` when all singular values are at least ``threshold``.
    """
    u, sigma, vt = np.linalg.svd(matrix, full_matrices=True)
    low = sigma < threshold
    t2 = threshold * threshold
    inverse = sigma * (2.0 * t2 - sigma * sigma) / (t2 * t2)
    np.divide(1.0, sigma, out=inverse, where=~low)
    rank = sigma.shape[0]
    pinv = (vt[:rank].T * inverse) @ u[:, :rank].T
    return FilteredPinv(pinv, float(sigma[-1]), bool(low.any()), vt)
