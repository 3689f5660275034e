"""The compiled records (``srsik.maps.compiled.record_fields``, ``srsik._kernels.map_kernels``)
against the NumPy reference (``srsik.maps.records.pose_records``): the same bits wherever the
same arithmetic runs, sigma_min to round-off; against NumPy's SVD of ``SRSArm.jacobian``; the
same bits on any number of threads; the refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.maps.compiled import RECORD_FIELDS, record_fields
from srsik.maps.records import pose_records


def _rotation(angle: float, axis: list[float]) -> np.ndarray:
    axis_array = np.array(axis, dtype=float) / np.linalg.norm(axis)
    x, y, z = axis_array
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def _pose(angle: float, axis: list[float], position: list[float]) -> list[list[float]]:
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = _rotation(angle, axis), position
    return pose.tolist()


ARMS = {
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    "paper, no limits": srsik.SRSArm.paper(),
    "lwr4": srsik.SRSArm.kuka_lwr4(),
    "iiwa14, everything mapped": srsik.SRSArm.kuka_iiwa14(
        joint_offsets=(0.0, 0.3, -1.0, 0.2, 2.0, -0.4, 0.5),
        tip_rotation=_rotation(0.7, [1, 2, 3]).tolist(),
        base_pose=_pose(0.4, [0.2, -1, 0.5], [0.3, -0.2, 0.5]),
        tool_pose=_pose(-0.3, [1, 0, 1], [0.01, 0.02, 0.1]),
    ),
}


def _poses(arm: srsik.SRSArm, count: int, seed: int) -> np.ndarray:
    """Poses of random configurations, a third moved by 15 cm (narrow or empty sets), a few
    beyond the reach."""
    rng = np.random.default_rng(seed)
    if arm.position_limits is None:
        q = rng.uniform(-3, 3, (count, 7))
    else:
        q = rng.uniform(arm.lower_limits, arm.upper_limits, (count, 7))
    poses = arm.fk_batch(q)
    poses[::3, :3, 3] += 0.15 * rng.standard_normal((len(poses[::3]), 3))
    poses[::17, :3, 3] *= 5.0
    return poses


@pytest.mark.parametrize("name", list(ARMS))
def test_the_compiled_records_are_the_reference_bits_and_sigma_to_round_off(name: str) -> None:
    arm = ARMS[name]
    poses = _poses(arm, 600, 3)
    compiled = record_fields(arm, poses, backend="compiled")
    reference = pose_records(arm, poses)
    for field in RECORD_FIELDS:
        a, b = compiled[field], getattr(reference, field)
        assert a.dtype == b.dtype and a.shape == b.shape, field
        if field != "sigma_min":
            assert a.tobytes() == b.tobytes(), field  # the same arithmetic: the same bits
    assert compiled["reachable"].any() and not compiled["reachable"].all()
    sigma, expected = compiled["sigma_min"], reference.sigma_min
    np.testing.assert_array_equal(np.isnan(sigma), np.isnan(expected))
    np.testing.assert_allclose(sigma, expected, rtol=0, atol=1e-9)
    assert np.nanmin(sigma) >= 0.0


@pytest.mark.parametrize("name", ["iiwa14", "iiwa14, everything mapped"])
def test_sigma_min_is_the_smallest_singular_value_of_the_arms_jacobian(name: str) -> None:
    arm = ARMS[name]
    poses = _poses(arm, 60, 4)
    found = record_fields(arm, poses, backend="compiled")
    rows, branches = np.nonzero(found["reachable"])
    assert len(rows) > 100
    for row, k in zip(rows, branches, strict=True):
        q = found["q"][row, k]
        np.testing.assert_allclose(arm.fk(q), poses[row], atol=1e-10)
        sigma = np.linalg.svd(arm.jacobian(q), compute_uv=False)[-1]
        assert abs(found["sigma_min"][row, k] - sigma) <= 1e-9


def test_the_same_bits_on_one_and_two_threads() -> None:
    arm = ARMS["iiwa14, everything mapped"]
    poses = _poses(arm, 1500, 5)
    one = record_fields(arm, poses, backend="compiled", threads=1)
    two = record_fields(arm, poses, backend="compiled", threads=2)
    for field in RECORD_FIELDS:
        assert one[field].tobytes() == two[field].tobytes(), field


def test_the_numpy_backend_is_the_reference() -> None:
    arm = ARMS["iiwa14"]
    poses = _poses(arm, 50, 6)
    found, reference = record_fields(arm, poses, backend="numpy"), pose_records(arm, poses)
    for field in RECORD_FIELDS:
        assert found[field].tobytes() == getattr(reference, field).tobytes(), field


def test_the_refusals() -> None:
    arm = ARMS["iiwa14"]
    poses = _poses(arm, 5, 7)
    bad = poses.copy()
    bad[3, 0, 0] = 2.0  # not a rotation: the reference names the row
    with pytest.raises(InvalidInputError, match="poses"):
        record_fields(arm, bad)
    with pytest.raises(InvalidInputError):
        record_fields(arm, np.full((2, 4, 4), np.nan))
    with pytest.raises(InvalidInputError, match="poses"):
        record_fields(arm, poses[:, :3])
    with pytest.raises(InvalidParameterError, match="threads"):
        record_fields(arm, poses, threads=0)
    with pytest.raises(InvalidParameterError, match="backend"):
        record_fields(arm, poses, backend="fortran")


def test_the_jacobi_eigenvalue_is_lapacks_on_hard_matrices() -> None:
    from srsik._kernels import load_map_kernels

    rng = np.random.default_rng(8)
    matrices = []
    for case in range(300):
        basis = np.linalg.qr(rng.standard_normal((6, 6)))[0]
        values = rng.uniform(0, 2, 6)
        if case % 3 == 0:
            values[:2] = values[0] + 1e-13 * rng.standard_normal(2)  # a cluster at the bottom
        if case % 3 == 1:
            values[0] = 0.0  # rank deficient, as a Jacobian at a singularity
        if case % 5 == 0:
            values[1:] *= 1e8  # badly scaled
        matrices.append((basis * values) @ basis.T)
    matrices.append(np.zeros((6, 6)))
    matrices.append(np.diag([3.0, 1.0, 2.0, 5.0, 4.0, 6.0]))
    stack = np.ascontiguousarray(matrices)
    found = np.empty(len(stack))
    load_map_kernels().smallest_eigenvalues(stack, found)
    expected = np.linalg.eigvalsh(stack)[:, 0]
    scale = np.abs(np.linalg.eigvalsh(stack)).max(axis=1)
    assert (np.abs(found - expected) <= 1e-14 * np.maximum(scale, 1e-300) + 1e-300).all()
    assert found[-1] == 1.0 and found[-2] == 0.0


def test_the_map_kernels_caches_are_stamped_with_the_position_ik_stages():
    """numba checks a cache against its own file only: the map kernels inline the stages of
    ik_kernels.py, so their caches carry the stamp of both files (an edit of either
    recompiles them), while ik_kernels' own functions keep their own stamp."""
    import hashlib
    from pathlib import Path

    from conftest import cache_stamps
    from srsik._kernels import ik_kernels, load_map_kernels

    module = load_map_kernels()
    both = b"".join(Path(name).read_bytes() for name in (module.__file__, ik_kernels.__file__))
    stamps = cache_stamps(module)
    assert {"map_rows", "map_rows_serial"} <= set(stamps)
    assert set(stamps.values()) == {hashlib.sha256(both).digest()}
    own = ik_kernels.candidate_ends._cache._cache_file._source_stamp
    assert own != hashlib.sha256(both).digest()
