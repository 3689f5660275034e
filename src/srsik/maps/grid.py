"""``pose_grid`` and ``PoseGrid``: poses on a regular grid of positions in a box times a set of
orientations, without holding the (N, 4, 4) array (``docs/maps.md`` section 1)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_array, as_vector, check_entries
from srsik.exceptions import InvalidInputError, InvalidParameterError, ShapeError
from srsik.maps.orientations import super_fibonacci_rotations

#: The most poses a grid may describe.
MAX_POSES = 10**10


@dataclass(frozen=True, eq=False)
class PoseGrid:
    """Poses (N, 4, 4), world frame: every position of a regular grid in a box, with every
    rotation of a set. Pose i has position ``i // K`` (x slowest, z fastest, as
    ``np.meshgrid(..., indexing="ij")``) and rotation ``i % K``.

    Attributes:
        axes: the grid's x, y and z coordinates, metres, each a sorted (n_j,) array.
        rotations: (K, 3, 3) the orientations.
    """

    axes: tuple[np.ndarray, np.ndarray, np.ndarray]
    rotations: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(n_x, n_y, n_z, K): the shape a per-pose array takes on the grid."""
        return (*(len(axis) for axis in self.axes), len(self.rotations))  # type: ignore[return-value]

    def __len__(self) -> int:
        return math.prod(self.shape)

    @property
    def positions(self) -> np.ndarray:
        """(n_x n_y n_z, 3) the grid's positions, metres, in pose order."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def poses(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Poses ``start`` to ``stop`` (default: the end), (stop - start, 4, 4), float64."""
        stop = len(self) if stop is None else min(stop, len(self))
        index = np.arange(start, stop)
        count = len(self.rotations)
        cell, rotation = np.divmod(index, count)
        _, n_y, n_z, _ = self.shape
        i, rest = np.divmod(cell, n_y * n_z)
        j, k = np.divmod(rest, n_z)
        poses = np.zeros((len(index), 4, 4))
        poses[:, :3, :3] = self.rotations[rotation]
        poses[:, 0, 3], poses[:, 1, 3] = self.axes[0][i], self.axes[1][j]
        poses[:, 2, 3], poses[:, 3, 3] = self.axes[2][k], 1.0
        return poses

    def metadata(self) -> dict:
        """The grid as plain lists (JSON), :meth:`from_metadata` reads it back bit for bit."""
        return {
            "axes": [axis.tolist() for axis in self.axes],
            "rotations": self.rotations.tolist(),
        }

    @classmethod
    def from_metadata(cls, data: dict) -> PoseGrid:
        """The grid :meth:`metadata` wrote."""
        axes = tuple(np.array(axis, dtype=float) for axis in data["axes"])
        return cls(axes, np.array(data["rotations"], dtype=float))  # type: ignore[arg-type]

    def same_as(self, other: object) -> bool:
        """Whether ``other`` is a grid of the same poses, bit for bit."""
        return (
            isinstance(other, PoseGrid)
            and all(np.array_equal(a, b) for a, b in zip(self.axes, other.axes, strict=True))
            and np.array_equal(self.rotations, other.rotations)
        )


def pose_grid(
    lower: ArrayLike,
    upper: ArrayLike,
    *,
    step: ArrayLike | None = None,
    shape: ArrayLike | None = None,
    orientations: int | ArrayLike = 32,
) -> PoseGrid:
    """Poses on a grid in the box ``lower`` .. ``upper`` ((3,) each, world frame, metres).

    Args:
        step: grid spacing, metres (a scalar or (3,)): positions lower + step k up to upper
            (within 1e-9 of a step). Give ``step`` or ``shape``, not both.
        shape: points per axis (3 ints >= 1), spread evenly from lower to upper inclusive (one
            point: the box's lower corner).
        orientations: an int K, the K rotations of
            :func:`srsik.maps.orientations.super_fibonacci_rotations` (near-uniform over
            SO(3)); or given rotations, (3, 3) or (K, 3, 3), world frame.

    Raises:
        InvalidInputError: a bad ``lower``, ``upper`` (upper < lower on an axis) or
            ``orientations`` array (not rotations).
        InvalidParameterError: neither or both of ``step`` and ``shape``, a step <= 0, a shape
            entry < 1, an empty set of rotations, or more than MAX_POSES poses.
    """
    low, high = as_vector(lower, "lower", (3,)), as_vector(upper, "upper", (3,))
    if not (low <= high).all():
        raise InvalidInputError("upper", f"must be >= lower on every axis, got {high.tolist()}")
    if (step is None) == (shape is None):
        raise InvalidParameterError("step", step, "give exactly one of step and shape")
    if shape is None:
        axes = _axes_of_step(low, high, step)  # type: ignore[arg-type]
    else:
        axes = _axes_of_shape(low, high, shape)
    grid = PoseGrid((axes[0], axes[1], axes[2]), _rotations(orientations))
    if len(grid) > MAX_POSES:
        raise InvalidParameterError("shape", grid.shape, f"makes more than {MAX_POSES:g} poses")
    return grid


def _axes_of_step(low: np.ndarray, high: np.ndarray, step: ArrayLike) -> tuple[np.ndarray, ...]:
    spacing = np.broadcast_to(as_array(step, "step"), (3,)).astype(float)
    if not (np.isfinite(spacing) & (spacing > 0)).all():
        raise InvalidParameterError("step", step, "must be > 0 and finite, metres")
    counts = np.floor((high - low) / spacing + 1e-9).astype(np.int64) + 1
    if (counts > MAX_POSES).any():
        raise InvalidParameterError("step", step, f"makes more than {MAX_POSES:g} poses")
    return tuple(low[j] + spacing[j] * np.arange(counts[j]) for j in range(3))


def _axes_of_shape(low: np.ndarray, high: np.ndarray, shape: ArrayLike) -> tuple[np.ndarray, ...]:
    counts = np.asarray(shape)
    if counts.shape != (3,) or counts.dtype.kind not in "iu" or not (counts >= 1).all():
        raise InvalidParameterError("shape", shape, "must be 3 integers >= 1")
    if (counts > MAX_POSES).any():
        raise InvalidParameterError("shape", shape, f"makes more than {MAX_POSES:g} poses")
    return tuple(
        np.array([low[j]]) if counts[j] == 1 else np.linspace(low[j], high[j], int(counts[j]))
        for j in range(3)
    )


def _rotations(orientations: int | ArrayLike) -> np.ndarray:
    """The (K, 3, 3) rotations of an ``orientations`` argument of :func:`pose_grid`."""
    if isinstance(orientations, (int, np.integer)) and not isinstance(orientations, bool):
        return super_fibonacci_rotations(int(orientations))
    array = as_array(orientations, "orientations", "(K, 3, 3) or (3, 3)")
    if array.shape == (3, 3):
        array = array[None]
    if array.ndim != 3 or array.shape[1:] != (3, 3):
        raise ShapeError("orientations", "(K, 3, 3) or (3, 3)", array.shape)
    if len(array) == 0:
        raise InvalidParameterError("orientations", "[]", "must hold at least one rotation")
    array = array.astype(float)
    check_entries(array, "orientations")
    error = np.abs(array @ array.transpose(0, 2, 1) - np.eye(3)).max(axis=(1, 2))
    bad = np.flatnonzero(~(error <= 1e-6) | ~(np.linalg.det(array) > 0))
    if len(bad):
        raise InvalidInputError(f"orientations[{int(bad[0])}]", "is not a rotation matrix")
    return array
