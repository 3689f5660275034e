"""``srsik.maps.compute``: chunked equals one batch, the grid's poses, the Zarr store, resuming
after an exception or a killed process without repeating a chunk, and the refusals."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import srsik
import srsik.maps
from srsik.exceptions import InvalidInputError, InvalidParameterError, ShapeError, SrsikError
from srsik.maps.compiled import record_fields
from srsik.maps.records import pose_records
from srsik.maps.store import FIELDS

compute_module = importlib.import_module("srsik.maps.computation")
ARM = srsik.SRSArm.kuka_iiwa14()
GRID = srsik.maps.pose_grid([-0.9, -0.9, -0.2], [0.9, 0.9, 1.3], shape=(5, 5, 6), orientations=6)


def _same(first: srsik.maps.PoseMap, second: srsik.maps.PoseMap) -> None:
    for name in FIELDS:
        a, b = getattr(first, name), getattr(second, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        assert a.tobytes() == b.tobytes(), name  # bit for bit, NaN included


def test_a_chunked_map_equals_the_records_of_all_poses_at_once() -> None:
    poses = ARM.fk_batch(np.random.default_rng(0).uniform(-2, 2, (333, 7)))
    whole = pose_records(ARM, poses)
    fields = record_fields(ARM, poses)  # what a chunk computes
    chunked = srsik.maps.compute(ARM, poses, chunk_size=40, progress=False)
    assert len(chunked) == 333 and chunked.grid is None
    for name in FIELDS:
        assert getattr(chunked, name).tobytes() == fields[name].tobytes(), name
        if name != "sigma_min":  # the reference's own Jacobian and eigenvalue solver
            assert getattr(chunked, name).tobytes() == getattr(whole, name).tobytes(), name
    np.testing.assert_allclose(chunked.sigma_min, whole.sigma_min, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(chunked.poses, poses)
    k = int(chunked.best_branch[0])
    np.testing.assert_allclose(ARM.fk(chunked.configuration(0)), poses[0], atol=1e-10)
    assert chunked.intervals(0, k) == whole.intervals[k].intervals(0)


def test_a_grid_map_is_the_map_of_the_grid_poses() -> None:
    assert GRID.shape == (5, 5, 6, 6) and len(GRID) == 900
    poses = GRID.poses()
    x, y, z = np.meshgrid(*GRID.axes, indexing="ij")
    np.testing.assert_array_equal(poses[::6, :3, 3], np.stack([x, y, z], axis=-1).reshape(-1, 3))
    np.testing.assert_array_equal(poses[:6, :3, :3], GRID.rotations)
    np.testing.assert_array_equal(GRID.poses(100, 250), poses[100:250])
    on_grid = srsik.maps.compute(ARM, GRID, chunk_size=128, progress=False)
    explicit = srsik.maps.compute(ARM, poses, chunk_size=128, progress=False)
    _same(on_grid, explicit)
    assert on_grid.on_grid(on_grid.width).shape == (5, 5, 6, 6, 8)
    assert 0.05 < on_grid.reachability.mean() < 0.95
    # A position beyond the outer reach (plus the flange) is unreachable in every orientation.
    far = np.linalg.norm(GRID.positions - ARM.shoulder, axis=1) > ARM.outer_reach + ARM.d_wf
    assert far.any() and not on_grid.on_grid(on_grid.reachability).reshape(-1, 6)[far].any()


def test_the_store_holds_the_map_with_its_arm_and_grid(tmp_path: Path) -> None:
    arm = ARM.with_tool([[1, 0, 0, 0.01], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]])
    path = tmp_path / "map.zarr"
    computed = srsik.maps.compute(arm, GRID, store=path, chunk_size=128, progress=False)
    opened = srsik.maps.open(path)
    _same(computed, opened)
    assert opened.arm == arm and opened.arm.tool_pose == arm.tool_pose
    assert opened.grid is not None and opened.grid.same_as(GRID)
    attributes = json.loads((path / "zarr.json").read_text())["attributes"]
    assert attributes["arm"]["position_limits"] == [list(x) for x in ARM.position_limits]
    assert attributes["chunk_size"] == 128 and attributes["count"] == 900
    poses = GRID.poses(0, 300)
    srsik.maps.compute(arm, poses, store=tmp_path / "poses.zarr", progress=False)
    np.testing.assert_array_equal(srsik.maps.PoseMap.open(tmp_path / "poses.zarr").poses, poses)


class _Interrupt(Exception):
    pass


def _counting(monkeypatch: pytest.MonkeyPatch, fail_after: int | None = None) -> list[int]:
    """Count the chunks computed (by their first pose's position), failing after some."""
    calls: list[int] = []
    original = compute_module.chunk_fields

    def counted(arm, poses, threads=None):  # type: ignore[no-untyped-def]
        if fail_after is not None and len(calls) == fail_after:
            raise _Interrupt
        calls.append(len(calls))
        return original(arm, poses, threads)

    monkeypatch.setattr(compute_module, "chunk_fields", counted)
    return calls


def test_a_run_stopped_by_an_exception_resumes_without_repeating_a_chunk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    reference = srsik.maps.compute(ARM, GRID, chunk_size=64, progress=False)  # 15 chunks
    path = tmp_path / "map.zarr"
    with monkeypatch.context() as patch:
        first = _counting(patch, fail_after=6)
        with pytest.raises(_Interrupt):
            srsik.maps.compute(ARM, GRID, store=path, chunk_size=64, progress=False)
    assert len(first) == 6
    with pytest.raises(InvalidInputError, match="unfinished map"):
        srsik.maps.open(path)
    # A chunk half written when the run stopped (not marked done) is recomputed, not trusted.
    import zarr

    zarr.open_group(str(path))["width"][6 * 64 : 7 * 64] = -1.0
    second = _counting(monkeypatch)
    resumed = srsik.maps.compute(ARM, GRID, store=path, chunk_size=64, progress=False)
    assert len(second) == 15 - 6
    _same(resumed, reference)
    _same(srsik.maps.open(path), reference)
    third = _counting(monkeypatch)
    srsik.maps.compute(ARM, GRID, store=path, chunk_size=64, progress=False)
    assert third == []  # a finished store is read, nothing computed


CHILD = textwrap.dedent(
    """
    import importlib, sys, time
    import srsik, srsik.maps
    module = importlib.import_module("srsik.maps.computation")
    original, done = module.chunk_fields, []
    def slow(arm, poses, threads=None):
        if len(done) == 4:
            print("written", flush=True)
            time.sleep(120)  # killed here, in the middle of chunk 4
        done.append(1)
        return original(arm, poses, threads)
    module.chunk_fields = slow
    grid = srsik.maps.pose_grid(
        [-0.9, -0.9, -0.2], [0.9, 0.9, 1.3], shape=(5, 5, 6), orientations=6
    )
    srsik.maps.compute(srsik.SRSArm.kuka_iiwa14(), grid, store=sys.argv[1], chunk_size=64,
                       progress=False)
    """
)


def test_a_killed_process_resumes_from_its_store(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "killed.zarr"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True, env=env
    )
    with child:
        try:
            assert child.stdout is not None and child.stdout.readline().strip() == "written"
        finally:
            child.send_signal(signal.SIGKILL)
            child.wait()
    assert child.returncode == -signal.SIGKILL
    calls = _counting(monkeypatch)
    resumed = srsik.maps.compute(ARM, GRID, store=path, chunk_size=64, progress=False)
    assert len(calls) == 15 - 4
    _same(resumed, srsik.maps.compute(ARM, GRID, chunk_size=64, progress=False))


def test_a_store_of_another_map_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "map.zarr"
    srsik.maps.compute(ARM, GRID, store=path, chunk_size=300, progress=False)
    renamed = srsik.SRSArm.kuka_iiwa14(name="the same arm")
    srsik.maps.compute(renamed, GRID, store=path, chunk_size=300, progress=False)
    other_limits = srsik.SRSArm.kuka_iiwa14(position_limits=None)
    cases = [
        (srsik.SRSArm.kuka_iiwa7(), GRID, 300, "another arm"),
        (other_limits, GRID, 300, "another arm"),
        (ARM.with_tool(np.eye(4)), GRID, 300, "another arm"),
        (ARM, srsik.maps.pose_grid([0, 0, 0], [1, 1, 1], shape=(3, 3, 3)), 300, "another grid"),
        (ARM, GRID, 200, "another chunk size"),
        (ARM, GRID.poses(), 300, "another grid"),
    ]
    for arm, poses, size, what in cases:
        with pytest.raises(InvalidParameterError, match=what) as caught:
            srsik.maps.compute(arm, poses, store=path, chunk_size=size, progress=False)
        assert caught.value.args and "store" in str(caught.value)
    explicit = tmp_path / "poses.zarr"
    srsik.maps.compute(ARM, GRID.poses(0, 50), store=explicit, progress=False)
    with pytest.raises(InvalidParameterError, match="other poses"):
        srsik.maps.compute(ARM, GRID.poses(1, 51), store=explicit, progress=False)
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "notes.txt").write_text("not a map")
    with pytest.raises(InvalidInputError, match="not a map store"):
        srsik.maps.compute(ARM, GRID, store=stray, progress=False)
    with pytest.raises(InvalidInputError, match="not a map store"):
        srsik.maps.open(tmp_path / "missing.zarr")
    (tmp_path / "file.zarr").write_text("")
    with pytest.raises(InvalidInputError, match="is a file"):
        srsik.maps.compute(ARM, GRID, store=tmp_path / "file.zarr", progress=False)
    with pytest.raises(InvalidParameterError, match="client"):
        srsik.maps.compute(ARM, GRID, store=tmp_path / "new.zarr", client=3, progress=False)
    assert not (tmp_path / "new.zarr").exists()  # refused before anything is written


@pytest.mark.parametrize("size", [0, -3, 1.5, True, "64", 10**8])
def test_a_bad_chunk_size_is_named(size: object) -> None:
    with pytest.raises(InvalidParameterError, match="chunk_size"):
        srsik.maps.compute(ARM, GRID, chunk_size=size, progress=False)  # type: ignore[arg-type]


def test_bad_poses_grids_and_clients_are_named() -> None:
    with pytest.raises(InvalidInputError, match="no pose"):
        srsik.maps.compute(ARM, np.zeros((0, 4, 4)), progress=False)
    with pytest.raises(ShapeError, match="poses"):
        srsik.maps.compute(ARM, np.eye(4), progress=False)
    bad = GRID.poses(0, 5)
    bad[3, :3, :3] *= 2.0
    with pytest.raises(InvalidInputError, match=r"poses\[3\]"):
        srsik.maps.compute(ARM, bad, progress=False)
    with pytest.raises(InvalidParameterError, match="client"):
        srsik.maps.compute(ARM, GRID, client="localhost:8786", progress=False)
    with pytest.raises(SrsikError, match="arm"):
        srsik.maps.compute("iiwa", GRID, progress=False)  # type: ignore[arg-type]
    for kwargs, name in [
        ({"shape": (0, 3, 3)}, "shape"),
        ({"shape": (2, 2)}, "shape"),
        ({"step": 0.0}, "step"),
        ({"step": -0.1}, "step"),
        ({}, "step"),
        ({"step": 0.1, "shape": (2, 2, 2)}, "step"),
        ({"shape": (2, 2, 2), "orientations": 0}, "orientations"),
        ({"shape": (2, 2, 2), "orientations": np.zeros((0, 3, 3))}, "orientations"),
        ({"shape": (2, 2, 2), "orientations": 2.0 * np.eye(3)}, "orientations"),
        ({"shape": (2, 2, 2), "orientations": np.ones((2, 3))}, "orientations"),
        ({"shape": (10**5, 10**5, 10**5)}, "shape"),
    ]:
        with pytest.raises(SrsikError, match=name):
            srsik.maps.pose_grid([0, 0, 0], [1, 1, 1], **kwargs)
    with pytest.raises(InvalidInputError, match="upper"):
        srsik.maps.pose_grid([0, 0, 0], [1, -1, 1], shape=(2, 2, 2))
    with pytest.raises(InvalidInputError, match="lower"):
        srsik.maps.pose_grid([0, np.nan, 0], [1, 1, 1], shape=(2, 2, 2))


def test_the_function_and_its_module_are_both_reachable() -> None:
    import srsik.maps.computation

    assert callable(srsik.maps.compute) and srsik.maps.compute is compute_module.compute
    assert srsik.maps.computation is compute_module
    assert srsik.maps.computation.DEFAULT_CHUNK_SIZE == srsik.maps.DEFAULT_CHUNK_SIZE


def test_a_store_is_refused_clearly_where_zarr_3_cannot_run() -> None:
    from srsik.maps.store import check_zarr_support

    check_zarr_support((3, 11, 0), "3.1.6")
    with pytest.raises(InvalidParameterError, match="store.*Python >= 3.11"):
        check_zarr_support((3, 10, 14), "2.18.3")
    with pytest.raises(InvalidParameterError, match="store.*zarr >= 3"):
        check_zarr_support((3, 12, 1), "2.18.3")
    with pytest.raises(InvalidParameterError, match="store.*pip install"):
        check_zarr_support((3, 12, 1), None)
