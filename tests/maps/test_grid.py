"""Grids and the super-Fibonacci orientations: positions as specified, rotations proper and
near-uniform over SO(3) (compared with uniformly random rotations)."""

from __future__ import annotations

import numpy as np
import pytest

import srsik.maps
from srsik.maps.orientations import quaternion_matrices, super_fibonacci_rotations


def _random_rotations(count: int, seed: int) -> np.ndarray:
    """Uniform rotations: normalised Gaussian quaternions (independent of the module)."""
    q = np.random.default_rng(seed).normal(size=(count, 4))
    return quaternion_matrices(q / np.linalg.norm(q, axis=1)[:, None])


def _angles_to_nearest(samples: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """Per probe, the rotation angle to the nearest sample, rad."""
    traces = np.einsum("pij,sij->ps", probes, samples)  # trace(P^T S)
    return np.arccos(np.clip((traces.max(axis=1) - 1.0) / 2.0, -1.0, 1.0))


@pytest.mark.parametrize("count", [1, 2, 7, 100, 1000])
def test_the_rotations_are_proper_and_orthonormal(count: int) -> None:
    rotations = super_fibonacci_rotations(count)
    assert rotations.shape == (count, 3, 3)
    gram = rotations @ rotations.transpose(0, 2, 1)
    assert np.abs(gram - np.eye(3)).max() < 1e-14
    assert np.allclose(np.linalg.det(rotations), 1.0)


def test_the_rotations_cover_so3_better_than_random_ones() -> None:
    count = 600
    spiral = super_fibonacci_rotations(count)
    probes = _random_rotations(4000, 1)
    covered = _angles_to_nearest(spiral, probes)
    random = [_angles_to_nearest(_random_rotations(count, s), probes) for s in range(2, 6)]
    assert covered.max() < min(r.max() for r in random)  # the largest hole is smaller
    assert covered.mean() < min(r.mean() for r in random)
    # A uniform distribution on SO(3) has mean rotation matrix 0.
    assert np.abs(spiral.mean(axis=0)).max() < 0.02
    pairwise = np.einsum("aij,bij->ab", spiral, spiral)
    np.fill_diagonal(pairwise, -1.0)
    assert np.arccos(np.clip((pairwise.max() - 1) / 2, -1, 1)) > 0.05  # no two near-equal


def test_grid_positions_follow_the_step_or_the_shape() -> None:
    grid = srsik.maps.pose_grid([0, -0.5, 1], [1, 0.5, 1], step=0.25, orientations=np.eye(3))
    assert grid.shape == (5, 5, 1, 1)
    np.testing.assert_allclose(grid.axes[0], [0, 0.25, 0.5, 0.75, 1.0])
    uneven = srsik.maps.pose_grid([0, 0, 0], [1, 1, 1], step=(0.3, 0.5, 2.0))
    assert uneven.shape[:3] == (4, 3, 1) and uneven.axes[0][-1] == pytest.approx(0.9)
    spread = srsik.maps.pose_grid([0, 0, 0], [1, 2, 3], shape=(2, 3, 1), orientations=4)
    np.testing.assert_allclose(spread.axes[1], [0, 1, 2])
    assert spread.axes[2].tolist() == [0.0] and len(spread) == 24
    poses = spread.poses()
    assert np.all(poses[:, 3] == [0, 0, 0, 1])
    np.testing.assert_array_equal(poses[4:8, :3, :3], super_fibonacci_rotations(4))
    np.testing.assert_array_equal(poses[4:8, :3, 3], [[0, 1, 0]] * 4)
    again = srsik.maps.PoseGrid.from_metadata(spread.metadata())
    assert again.same_as(spread) and not again.same_as(grid)


def test_importing_the_maps_loads_neither_zarr_dask_nor_matplotlib() -> None:
    import subprocess
    import sys

    code = (
        "import sys, srsik; m = srsik.maps; m.pose_grid([0, 0, 0], [1, 1, 1], shape=(2, 2, 2));"
        "heavy = ('zarr', 'dask', 'distributed', 'matplotlib');"
        "print(sorted(k for k in heavy if k in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]"
