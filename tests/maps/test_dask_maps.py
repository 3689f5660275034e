"""``srsik.maps.compute`` on a Dask LocalCluster of two worker processes: the same bits as the
run in this process, into memory and into a store, and finishing a store begun here."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import srsik
import srsik.maps
from srsik.maps.store import FIELDS

distributed = pytest.importorskip("dask.distributed")

ARM = srsik.SRSArm.kuka_iiwa14()
GRID = srsik.maps.pose_grid([-0.9, -0.9, -0.2], [0.9, 0.9, 1.3], shape=(5, 5, 5), orientations=8)


@pytest.fixture(scope="module")
def client() -> Iterator[object]:
    os.environ["PYTHONPATH"] = os.pathsep.join(sys.path)  # the workers import this srsik
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster, distributed.Client(cluster) as connected:
        yield connected


def _same(first: srsik.maps.PoseMap, second: srsik.maps.PoseMap) -> None:
    for name in FIELDS:
        a, b = getattr(first, name), getattr(second, name)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


def test_dask_equals_the_serial_run_bit_for_bit(client: object) -> None:
    serial = srsik.maps.compute(ARM, GRID, chunk_size=100, progress=False)
    spread = srsik.maps.compute(ARM, GRID, client=client, chunk_size=100, progress=False)
    _same(spread, serial)
    poses = ARM.fk_batch(np.random.default_rng(5).uniform(-2, 2, (450, 7)))
    _same(
        srsik.maps.compute(ARM, poses, client=client, chunk_size=64, progress=False),
        srsik.maps.compute(ARM, poses, chunk_size=64, progress=False),
    )
    assert serial.reachable[spread.reachable].all() and spread.reachable.any()


def test_dask_finishes_a_store_begun_in_this_process(client: object, tmp_path: Path) -> None:
    path = tmp_path / "map.zarr"
    head = srsik.maps.pose_grid([-0.9, -0.9, -0.2], [0.9, 0.9, 1.3], shape=(5, 5, 5))
    srsik.maps.compute(ARM, head, store=path, chunk_size=500, progress=False)
    # The same store, half of it computed here: mark chunks 2.. as not done.
    import zarr

    done = zarr.open_group(str(path))["done"]
    done[2:] = 0
    finished = srsik.maps.compute(ARM, head, store=path, client=client, chunk_size=500)
    _same(finished, srsik.maps.compute(ARM, head, chunk_size=500, progress=False))
    _same(srsik.maps.open(path), finished)
