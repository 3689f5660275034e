"""Workspace maps of S-R-S arms: reachability and capability over many poses, on the exact
feasible arm-angle sets of the position IK (``docs/maps.md``).

:func:`compute` runs the compiled per-pose records (``srsik.maps.compiled.record_fields``;
:func:`pose_records` is their numpy reference) chunk by chunk over (N, 4, 4) poses or a
:func:`pose_grid`, in memory or into a Zarr store it can resume from, on this
machine's cores or a ``dask.distributed.Client``; the result is a :class:`PoseMap`
(:func:`open` reads one back from its store). Dask and Zarr are imported only when a store or
a client is used. :func:`place` chooses a base pose (x, y, yaw) for a task on a table of
:func:`base_grid` candidates (``docs/placement.md``).
"""

from srsik.maps.computation import DEFAULT_CHUNK_SIZE, compute
from srsik.maps.grid import PoseGrid, pose_grid
from srsik.maps.orientations import super_fibonacci_rotations
from srsik.maps.placement import CRITERIA, Candidates, Margins, Placement, base_grid, place
from srsik.maps.posemap import PoseMap
from srsik.maps.posemap import open_map as open  # noqa: A001 - the name the API fixes
from srsik.maps.records import PoseRecords, pose_records

__all__ = [
    "CRITERIA",
    "Candidates",
    "DEFAULT_CHUNK_SIZE",
    "Margins",
    "Placement",
    "PoseGrid",
    "PoseMap",
    "PoseRecords",
    "base_grid",
    "compute",
    "open",
    "place",
    "pose_grid",
    "pose_records",
    "super_fibonacci_rotations",
]
