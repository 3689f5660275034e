"""``compute``: a workspace map over poses or a grid, chunk by chunk, on this machine's cores or
a Dask cluster, in memory or into a Zarr store it resumes from (``docs/maps.md`` section 3)."""

from __future__ import annotations

from collections.abc import Generator
from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import check_integer
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.maps.compiled import record_fields
from srsik.maps.grid import PoseGrid
from srsik.maps.posemap import PoseMap
from srsik.maps.store import (
    FIELDS,
    FORMAT,
    ChunkStore,
    MemoryStore,
    ZarrStore,
    arm_description,
    poses_digest,
)
from srsik.model.arm import SRSArm, check_arm
from srsik.position_ik.batch import as_poses

#: Poses per chunk by default: a chunk's working arrays (the Jacobians of its eight branches
#: and their J J^T among them) stay under 100 MB, and a 10^6-pose map has 123 chunks to spread
#: and resume.
DEFAULT_CHUNK_SIZE = 8192
#: The largest chunk :func:`compute` takes.
MAX_CHUNK_SIZE = 10**7


def compute(
    arm: SRSArm,
    poses: ArrayLike | PoseGrid,
    *,
    store: str | Path | None = None,
    client: Any = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: bool = True,
) -> PoseMap:
    """The :class:`srsik.maps.PoseMap` of ``arm`` over ``poses``.

    Args:
        poses: world TCP poses (N, 4, 4) (what ``arm.fk`` returns), or a
            :class:`srsik.maps.PoseGrid` from :func:`srsik.maps.pose_grid`.
        store: a Zarr directory: each chunk is written there as it is done, with the arm,
            the grid (or the poses) and the chunk size in its attributes. If it already holds
            this map, only the chunks not marked done are computed (a killed run resumes); if
            it holds another map, it is refused. None: in memory.
        client: a ``dask.distributed.Client``: the chunks run as its tasks (one numba thread
            each), the results come back here in any order and are written by this process.
            None: here, the batch kernels on all free cores. The same bits either way.
        chunk_size: poses per chunk (the unit of progress, of the store and of resuming).
        progress: show a tqdm bar over the chunks.

    Raises:
        InvalidInputError: no pose at all, a bad ``poses`` (its first bad row named), or a
            ``store`` path that holds something that is not a map.
        InvalidParameterError: a bad ``chunk_size``, a ``store`` of another map (another arm,
            other poses, another chunk size), a ``client`` that is not a Dask client.
    """
    check_arm(arm)
    size = check_integer(chunk_size, "chunk_size", 1, MAX_CHUNK_SIZE)
    if client is not None:
        _check_client(client)
    source = _source(poses)
    count = len(source)
    explicit = None if isinstance(source, PoseGrid) else source
    metadata = {
        "format": FORMAT,
        "arm": arm_description(arm),
        "grid": None if explicit is not None else source.metadata(),  # type: ignore[union-attr]
        "poses_digest": None if explicit is None else poses_digest(explicit),
        "count": count,
        "chunk_size": size,
        "fields": list(FIELDS),
    }
    target: ChunkStore
    if store is None:
        target = MemoryStore(count, size)
    else:
        target = ZarrStore.prepare(store, metadata, explicit)
    pending = target.pending()
    _run(client, arm, source, size, pending, target, progress)
    return PoseMap(
        arm=arm,
        grid=None if explicit is not None else source,  # type: ignore[arg-type]
        source_poses=explicit,
        chunk_size=size,
        **target.arrays(),
    )


def _source(poses: ArrayLike | PoseGrid) -> np.ndarray | PoseGrid:
    """A grid as it is, or checked poses (N >= 1, 4, 4)."""
    if isinstance(poses, PoseGrid):
        if len(poses) == 0:
            raise InvalidInputError("poses", "the grid holds no pose")
        return poses
    checked = as_poses(poses, "poses")
    if len(checked) == 0:
        raise InvalidInputError("poses", "holds no pose (shape (0, 4, 4))")
    return np.ascontiguousarray(checked)


def chunk_poses(source: np.ndarray | PoseGrid, start: int, stop: int) -> np.ndarray:
    """Poses ``start`` .. ``stop`` of a grid or an array."""
    if isinstance(source, PoseGrid):
        return source.poses(start, stop)
    return source[start:stop]


def chunk_fields(
    arm: SRSArm, poses: np.ndarray, threads: int | None = None
) -> dict[str, np.ndarray]:
    """The stored fields (:data:`srsik.maps.store.FIELDS`) of one chunk of poses."""
    found = record_fields(arm, poses, threads=threads)
    return {name: found[name] for name in FIELDS}


def _progress(total: int, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, disable=not enabled, unit="chunk", desc="srsik map")


def _run(
    client: Any,
    arm: SRSArm,
    source: np.ndarray | PoseGrid,
    size: int,
    pending: list[int],
    target: ChunkStore,
    progress: bool,
) -> None:
    """Every pending chunk, in this process (``client`` None) or as the tasks of ``client``;
    each chunk's fields written to ``target`` here as they arrive."""
    if client is None:
        results = _results_here(arm, source, size, pending)
    else:
        results = _results_dask(client, arm, source, size, pending)
    with closing(results), _progress(len(pending), progress) as bar:
        for index, fields in results:
            target.write(index, fields)
            bar.update(1)


def _results_here(
    arm: SRSArm, source: np.ndarray | PoseGrid, size: int, pending: list[int]
) -> Generator[tuple[int, dict[str, np.ndarray]], None, None]:
    """(chunk index, its fields) of every pending chunk, computed here in order."""
    for index in pending:
        yield index, chunk_fields(arm, chunk_poses(source, index * size, (index + 1) * size))


def _results_dask(
    client: Any, arm: SRSArm, source: np.ndarray | PoseGrid, size: int, pending: list[int]
) -> Generator[tuple[int, dict[str, np.ndarray]], None, None]:
    """(chunk index, its fields) of every pending chunk as a task of ``client``, in the order
    they finish; a failed task, an interrupt or a closed iterator cancels the others."""
    from dask.distributed import as_completed

    if not pending:
        return
    shared_arm = client.scatter(arm, broadcast=True, hash=False)
    grid = isinstance(source, PoseGrid)
    shared = client.scatter(source, broadcast=True, hash=False) if grid else None
    futures = {}
    for index in pending:
        start, stop = index * size, (index + 1) * size
        piece = shared if shared is not None else chunk_poses(source, start, stop)
        future = client.submit(_task, shared_arm, piece, start, stop, pure=False)
        futures[future] = index
    try:
        for future in as_completed(futures):
            yield futures[future], future.result()
    except BaseException:  # a failed task, an interrupt or the writer's error: stop the others
        client.cancel(list(futures))
        raise


def _check_client(client: object) -> None:
    """Refuse anything but a ``dask.distributed.Client`` (naming ``client``)."""
    try:
        from dask.distributed import Client
    except ImportError as error:  # pragma: no cover - the maps extra installs it
        raise InvalidParameterError(
            "client", client, "needs dask.distributed: pip install 'srsik[maps]'"
        ) from error
    if not isinstance(client, Client):
        raise InvalidParameterError("client", client, "must be a dask.distributed.Client")


def _task(arm: SRSArm, source: np.ndarray | PoseGrid, start: int, stop: int) -> dict:
    """A Dask task: one chunk on one numba thread (the poses a grid or the chunk's own)."""
    poses = source.poses(start, stop) if isinstance(source, PoseGrid) else source
    return chunk_fields(arm, poses, threads=1)
