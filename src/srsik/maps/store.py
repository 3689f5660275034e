"""Where a map's chunks go: ``MemoryStore`` (arrays in this process) or ``ZarrStore`` (a Zarr
directory that a killed run resumes from), one protocol (``docs/maps.md`` section 3).

A Zarr store holds one array per field of :data:`FIELDS`, chunked as the computation is, a
``done`` array with one chunk (one file) per computed chunk, and in its attributes the arm's
description, the grid or a digest of the poses, the chunk size and the format. A chunk is
marked done only after every field of it is written, so a run killed at any point loses at most
the chunks it was writing, and the next run computes exactly the chunks not marked.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.model.arm import SRSArm

#: The format name written into a store's attributes.
FORMAT = "srsik.maps/1"
#: Field -> (dtype, per-branch). Per-branch fields are (N, 8), the others (N,).
FIELDS: dict[str, tuple[str, bool]] = {
    "reachable": ("bool", True),
    "width": ("float64", True),
    "widest": ("float64", True),
    "widest_start": ("float64", True),
    "arm_angle": ("float64", True),
    "sigma_min": ("float64", True),
    "interval_count": ("int8", True),
    "status": ("int8", False),
    "elbow_margin": ("float64", False),
    "elbow_distance": ("float64", False),
    "best_branch": ("int8", False),
}


def arm_description(arm: SRSArm) -> dict[str, Any]:
    """The arm's constructor fields as JSON values (limits, tool, base, tip, name)."""
    return json.loads(json.dumps(_fields(arm)))


def _fields(arm: SRSArm) -> dict[str, Any]:
    return {f.name: getattr(arm, f.name) for f in dataclasses.fields(arm) if f.init}


def arm_from_description(description: dict[str, Any]) -> SRSArm:
    """The :class:`SRSArm` of :func:`arm_description`."""
    return SRSArm(**description)


def poses_digest(poses: np.ndarray) -> str:
    """SHA-256 of the poses' float64 bytes (what a resumed run must be given again)."""
    return hashlib.sha256(np.ascontiguousarray(poses, dtype=np.float64).tobytes()).hexdigest()


def chunk_count(count: int, chunk_size: int) -> int:
    """The number of chunks of ``count`` poses."""
    return math.ceil(count / chunk_size)


class ChunkStore(Protocol):
    """What :func:`srsik.maps.compute` writes into."""

    def pending(self) -> list[int]:
        """The chunk indices not yet written, in order."""

    def write(self, index: int, fields: dict[str, np.ndarray]) -> None:
        """Every field of chunk ``index`` (:data:`FIELDS`), then mark it done."""

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields of the whole map (after every chunk is written)."""


class MemoryStore:
    """Arrays in this process."""

    def __init__(self, count: int, chunk_size: int) -> None:
        self.chunk_size = chunk_size
        self._arrays = {name: _empty(name, count) for name in FIELDS}
        self._done = np.zeros(chunk_count(count, chunk_size), dtype=bool)

    def pending(self) -> list[int]:
        return np.flatnonzero(~self._done).tolist()

    def write(self, index: int, fields: dict[str, np.ndarray]) -> None:
        span = slice(index * self.chunk_size, (index + 1) * self.chunk_size)
        for name in FIELDS:
            self._arrays[name][span] = fields[name]
        self._done[index] = True

    def arrays(self) -> dict[str, np.ndarray]:
        return self._arrays


def _empty(name: str, count: int) -> np.ndarray:
    dtype, per_branch = FIELDS[name]
    return np.zeros((count, 8) if per_branch else (count,), dtype=dtype)


class ZarrStore:
    """A map in a Zarr directory (created, or reopened to resume)."""

    def __init__(self, group: Any) -> None:
        self._group = group
        self.chunk_size = int(group.attrs["chunk_size"])
        self.count = int(group.attrs["count"])

    # ------------------------------------------------------------ create or resume
    @classmethod
    def prepare(
        cls, path: str | Path, metadata: dict[str, Any], poses: np.ndarray | None
    ) -> ZarrStore:
        """The store at ``path``: created with ``metadata`` (and ``poses`` if not a grid), or,
        if it exists, checked to hold the same map.

        Raises:
            InvalidParameterError: ``store`` holds another map (another arm, other poses or
                grid, another chunk size) or is not a map.
        """
        zarr = _zarr()
        location = Path(path)
        if location.exists() and not location.is_dir():
            raise InvalidInputError("store", f"{path} is a file, not a map store")
        if location.exists() and any(location.iterdir()):
            store = cls.open(location)
            _check_same(store._group.attrs.asdict(), metadata, str(path))
            return store
        group = zarr.open_group(str(location), mode="w")
        count, size = metadata["count"], metadata["chunk_size"]
        for name in FIELDS:
            dtype, per_branch = FIELDS[name]
            shape, chunks = ((count, 8), (size, 8)) if per_branch else ((count,), (size,))
            group.create_array(name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0)
        marks = chunk_count(count, size)
        group.create_array("done", shape=(marks,), chunks=(1,), dtype="int8", fill_value=0)
        if poses is not None:
            array = group.create_array(
                "poses", shape=poses.shape, chunks=(size, 4, 4), dtype="float64"
            )
            array[...] = poses
        group.attrs.update(metadata)  # last: a store without attributes is not a map yet
        return cls(group)

    @classmethod
    def open(cls, path: str | Path) -> ZarrStore:
        """The map store at ``path``.

        Raises:
            InvalidInputError: ``path`` is not a map store.
        """
        zarr = _zarr()
        try:
            group = zarr.open_group(str(path), mode="r+")
            attributes = group.attrs.asdict()
        except (FileNotFoundError, ValueError, KeyError, TypeError) as error:
            raise InvalidInputError("store", f"{path} is not a map store ({error})") from None
        if attributes.get("format") != FORMAT:
            raise InvalidInputError("store", f"{path} is not a map store (no {FORMAT!r} format)")
        return cls(group)

    # ------------------------------------------------------------ the protocol
    @property
    def metadata(self) -> dict[str, Any]:
        """The store's attributes."""
        return self._group.attrs.asdict()

    def pending(self) -> list[int]:
        return np.flatnonzero(self._group["done"][:] == 0).tolist()

    def write(self, index: int, fields: dict[str, np.ndarray]) -> None:
        start = index * self.chunk_size
        stop = min(self.count, start + self.chunk_size)
        for name in FIELDS:
            self._group[name][start:stop] = fields[name]
        self._group["done"][index] = 1  # only after the whole chunk is written

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: self._group[name][...] for name in FIELDS}

    def poses(self) -> np.ndarray | None:
        """The poses a map of explicit poses was given (None for a grid)."""
        return self._group["poses"][...] if "poses" in self._group else None


def _check_same(stored: dict[str, Any], wanted: dict[str, Any], path: str) -> None:
    """Refuse to resume a store whose map differs from the one asked for."""
    for key, what in (
        ("fields", "other fields (another srsik.maps format)"),
        ("arm", "another arm"),
        ("grid", "another grid"),
        ("poses_digest", "other poses"),
        ("count", "another number of poses"),
        ("chunk_size", "another chunk size"),
    ):
        if _without_name(stored.get(key), key) != _without_name(wanted.get(key), key):
            raise InvalidParameterError(
                "store",
                path,
                f"holds a map of {what}; refusing to resume into it (use a new path)",
            )


def _without_name(value: Any, key: str) -> Any:
    """The arm's description without its label (an arm renamed is the same arm)."""
    if key == "arm" and isinstance(value, dict):
        return {k: v for k, v in value.items() if k != "name"}
    return value


#: The oldest Python zarr 3 (the store format) installs on.
ZARR_PYTHON = (3, 11)


def check_zarr_support(python: tuple[int, ...], zarr_version: str | None) -> None:
    """Refuse a store where it cannot work: Python older than :data:`ZARR_PYTHON`, zarr missing
    (None) or older than 3 (``zarr_version`` its ``__version__``).

    Raises:
        InvalidParameterError: naming ``store``; a map without a store works everywhere.
    """
    if tuple(python[:2]) < ZARR_PYTHON:
        found = ".".join(str(part) for part in python[:2])
        raise InvalidParameterError(
            "store",
            f"a Zarr store on Python {found}",
            "needs zarr >= 3, which needs Python >= 3.11; compute without store= here",
        )
    if zarr_version is None:
        raise InvalidParameterError(
            "store", "zarr", "needs the zarr package: pip install 'srsik[maps]'"
        )
    if int(zarr_version.split(".")[0]) < 3:
        raise InvalidParameterError(
            "store", f"zarr {zarr_version}", "needs zarr >= 3: pip install 'srsik[maps]'"
        )


def _zarr() -> Any:
    """The zarr package (imported on use only), checked by :func:`check_zarr_support`."""
    python = tuple(sys.version_info[:2])
    try:
        import zarr
    except ImportError:  # pragma: no cover - the maps extra installs it
        check_zarr_support(python, None)
        raise
    check_zarr_support(python, str(zarr.__version__))
    return zarr
