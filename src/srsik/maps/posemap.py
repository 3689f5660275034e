"""``PoseMap``: a computed workspace map, plain NumPy arrays per pose and branch, with the arm
and the poses (a grid or explicit) it was computed for (``docs/maps.md`` section 2)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.maps.grid import PoseGrid
from srsik.maps.store import FIELDS, ZarrStore, arm_from_description
from srsik.model.arm import SRSArm
from srsik.position_ik import BRANCHES, feasible_arm_angles, ik


@dataclass(frozen=True, eq=False)
class PoseMap:
    """A workspace map of N poses.

    Per pose and branch, (N, 8), the branches in the order of
    :data:`srsik.position_ik.BRANCHES` (the fields of :class:`srsik.maps.PoseRecords`):
    ``reachable`` (bool), ``width``, ``widest``, ``widest_start``, ``arm_angle`` (the best
    arm angle, the middle of the widest interval; rad), ``sigma_min`` (of the (6, 7) world
    Jacobian at it), ``interval_count`` (int8). Per pose, (N,): ``status`` (int8),
    ``elbow_margin`` (|S4|), ``elbow_distance`` (metres, signed), ``best_branch`` (int8, -1:
    none). NaN where a branch does not reach the pose.

    Attributes:
        arm: the arm the map is of (limits and tool included).
        grid: the :class:`srsik.maps.PoseGrid` of the poses, or None for explicit poses.
        source_poses: the explicit poses (N, 4, 4), or None for a grid.
        chunk_size: the poses per chunk it was computed in.
    """

    arm: SRSArm
    grid: PoseGrid | None
    source_poses: np.ndarray | None
    chunk_size: int
    reachable: np.ndarray
    width: np.ndarray
    widest: np.ndarray
    widest_start: np.ndarray
    arm_angle: np.ndarray
    sigma_min: np.ndarray
    interval_count: np.ndarray
    status: np.ndarray
    elbow_margin: np.ndarray
    elbow_distance: np.ndarray
    best_branch: np.ndarray

    def __len__(self) -> int:
        return len(self.status)

    @property
    def poses(self) -> np.ndarray:
        """(N, 4, 4) the world TCP poses of the map."""
        if self.grid is not None:
            return self.grid.poses()
        assert self.source_poses is not None
        return self.source_poses

    @property
    def reachability(self) -> np.ndarray:
        """(N,) bool: some branch reaches the pose inside the limits."""
        return np.asarray(self.reachable.any(axis=1))

    def fields(self) -> dict[str, np.ndarray]:
        """The per-pose arrays by name (:data:`srsik.maps.store.FIELDS`)."""
        return {name: getattr(self, name) for name in FIELDS}

    def on_grid(self, values: np.ndarray) -> np.ndarray:
        """Per-pose values (N, ...) reshaped to the grid, (n_x, n_y, n_z, K, ...).

        Raises:
            InvalidParameterError: the map is not of a grid.
            InvalidInputError: ``values`` has not N rows.
        """
        if self.grid is None:
            raise InvalidParameterError("posemap", "explicit poses", "has no grid to reshape to")
        array = np.asarray(values)
        if array.shape[:1] != (len(self),):
            raise InvalidInputError("values", f"must have {len(self)} rows, got {array.shape}")
        return array.reshape(self.grid.shape + array.shape[1:])

    def configuration(self, index: int, branch: int | None = None) -> np.ndarray:
        """Robot joint angles (7,), rad, of pose ``index`` on branch number ``branch``
        (default: its best branch) at the map's best arm angle (:func:`srsik.ik`).

        Raises:
            InvalidParameterError: the branch does not reach the pose.
        """
        k = int(self.best_branch[index]) if branch is None else int(branch)
        if k < 0 or not self.reachable[index, k]:
            raise InvalidParameterError("branch", branch, f"does not reach pose {index}")
        pose = self.poses[index] if self.grid is None else self.grid.poses(index, index + 1)[0]
        return ik(self.arm, pose, float(self.arm_angle[index, k]), BRANCHES[k])

    def intervals(self, index: int, branch: int) -> list[tuple[float, float]]:
        """The feasible arm-angle set of pose ``index`` on branch number ``branch``
        (:func:`srsik.feasible_arm_angles`; the map keeps its summary only)."""
        pose = self.poses[index] if self.grid is None else self.grid.poses(index, index + 1)[0]
        return feasible_arm_angles(self.arm, pose, BRANCHES[int(branch)])

    @classmethod
    def open(cls, path: str | Path) -> PoseMap:
        """The map in the Zarr store ``path`` (written by :func:`srsik.maps.compute`).

        Raises:
            InvalidInputError: ``path`` is not a map store, or its run has not finished (run
                :func:`srsik.maps.compute` with the same arguments and ``store=path`` again).
        """
        store = ZarrStore.open(path)
        missing = len(store.pending())
        if missing:
            raise InvalidInputError(
                "store", f"{path} holds an unfinished map ({missing} chunks missing)"
            )
        return from_store(store)


def from_store(store: ZarrStore) -> PoseMap:
    """The :class:`PoseMap` of a finished store."""
    metadata = store.metadata
    grid = None if metadata["grid"] is None else PoseGrid.from_metadata(metadata["grid"])
    return PoseMap(
        arm=arm_from_description(metadata["arm"]),
        grid=grid,
        source_poses=store.poses(),
        chunk_size=store.chunk_size,
        **store.arrays(),
    )


def open_map(path: str | Path) -> PoseMap:
    """:meth:`PoseMap.open` (``srsik.maps.open``)."""
    return PoseMap.open(path)
