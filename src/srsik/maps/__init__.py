"""Workspace maps of S-R-S arms: reachability and capability over many poses, on the exact
feasible arm-angle sets of the position IK (``docs/maps.md``).

:func:`compute` runs :func:`srsik.maps.records.pose_records` chunk by chunk over (N, 4, 4)
poses or a :func:`pose_grid`, in memory or into a Zarr store it can resume from, on this
machine's cores or a ``dask.distributed.Client``; the result is a :class:`PoseMap`. Dask and
Zarr are imported only when a store or a client is used.
"""

from srsik.maps.records import PoseRecords, pose_records

__all__ = ["PoseRecords", "pose_records"]
