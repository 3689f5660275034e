"""Figures of workspace maps (matplotlib, no pyplot state): slices and projections of a grid
:class:`srsik.maps.PoseMap` (``docs/maps.md`` section 5).

Per grid position two quantities, over the map's K orientations: the *reachability*, the share
of the orientations some branch reaches inside the limits (0 .. 1), and the *arm-angle width*,
the mean over the orientations of the best branch's widest feasible interval (rad, 0 where no
branch reaches). :func:`map_slice_figure` shows them on one grid plane,
:func:`map_projection_figure` their maximum along one axis. The shoulder and the outer reach
of the wrist centre are drawn for orientation.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from srsik.exceptions import InvalidParameterError
from srsik.maps.grid import PoseGrid
from srsik.maps.posemap import PoseMap

AXES = ("x", "y", "z")


def position_values(posemap: PoseMap) -> tuple[np.ndarray, np.ndarray]:
    """(reachability, arm-angle width) per grid position, each (n_x, n_y, n_z) (module
    docstring)."""
    grid = _grid(posemap)
    best = posemap.best_branch.astype(np.int64)
    rows = np.arange(len(posemap))
    widest = np.where(best >= 0, posemap.widest[rows, np.maximum(best, 0)], 0.0)
    shape = grid.shape
    reach = posemap.reachability.reshape(shape).mean(axis=3)
    return reach, widest.reshape(shape).mean(axis=3)


def map_slice_figure(posemap: PoseMap, *, axis: str = "z", value: float | None = None) -> Figure:
    """Reachability and arm-angle width on the grid plane ``axis`` = the grid coordinate
    nearest ``value`` (metres, world frame; None: the middle plane). Write it with
    ``figure.savefig(path)``.

    Raises:
        InvalidParameterError: a map without a grid, an unknown ``axis``, or a ``value``
            outside the grid's range on that axis.
    """
    grid = _grid(posemap)
    index = _axis(axis)
    coordinates = grid.axes[index]
    if value is None:
        plane = len(coordinates) // 2
    else:
        low, high = float(coordinates[0]), float(coordinates[-1])
        if not low - 1e-9 <= float(value) <= high + 1e-9:
            raise InvalidParameterError("value", value, f"must be in [{low:g}, {high:g}] m")
        plane = int(np.argmin(np.abs(coordinates - float(value))))
    reach, width = position_values(posemap)
    taken = (np.take(reach, plane, axis=index), np.take(width, plane, axis=index))
    title = f"{posemap.arm.name}: {axis} = {coordinates[plane]:.3f} m"
    return _panels(posemap, index, taken, title)


def map_projection_figure(posemap: PoseMap, *, axis: str = "z") -> Figure:
    """The maximum along ``axis`` of the reachability and of the arm-angle width, over the
    grid's other two axes.

    Raises:
        InvalidParameterError: a map without a grid or an unknown ``axis``.
    """
    _grid(posemap)
    index = _axis(axis)
    reach, width = position_values(posemap)
    taken = (reach.max(axis=index), width.max(axis=index))
    return _panels(posemap, index, taken, f"{posemap.arm.name}: maximum along {axis}")


def _grid(posemap: PoseMap) -> PoseGrid:
    if not isinstance(posemap, PoseMap):
        raise InvalidParameterError("posemap", posemap, "must be a srsik.maps.PoseMap")
    if posemap.grid is None:
        raise InvalidParameterError("posemap", "explicit poses", "must be a map of a pose_grid")
    return posemap.grid


def _axis(axis: object) -> int:
    if axis not in AXES:
        raise InvalidParameterError("axis", axis, "must be 'x', 'y' or 'z'")
    return AXES.index(str(axis))


def _panels(
    posemap: PoseMap, index: int, values: tuple[np.ndarray, np.ndarray], title: str
) -> Figure:
    """The two quantities over the two axes other than ``index``, with the shoulder and the
    outer reach of the wrist centre (the shoulder's plane)."""
    grid = posemap.grid
    assert grid is not None
    first, second = (j for j in range(3) if j != index)
    horizontal, vertical = grid.axes[first], grid.axes[second]
    extent = (*_edges(horizontal), *_edges(vertical))
    figure = Figure(figsize=(11, 4.6), layout="constrained")
    axes = figure.subplots(1, 2, sharey=True)
    labels = ("reachability (share of orientations)", "arm-angle width (rad, best branch)")
    limits = ((0.0, 1.0), (0.0, 2.0 * np.pi))
    shoulder = posemap.arm.shoulder
    angle = np.linspace(0.0, 2.0 * np.pi, 200)
    reach = posemap.arm.outer_reach
    for ax, value, label, (low, high) in zip(axes, values, labels, limits, strict=True):
        image = ax.imshow(
            value.T,
            origin="lower",
            extent=extent,
            vmin=low,
            vmax=high,
            cmap="viridis",
            aspect="equal",
            interpolation="nearest",
        )
        figure.colorbar(image, ax=ax, label=label, shrink=0.85)
        ax.plot(shoulder[first], shoulder[second], "w+", markersize=10)
        ax.plot(
            shoulder[first] + reach * np.cos(angle),
            shoulder[second] + reach * np.sin(angle),
            "w--",
            linewidth=0.8,
        )
        ax.set_xlim(extent[:2])
        ax.set_ylim(extent[2:])
        ax.set_xlabel(f"{AXES[first]} (m)")
    axes[0].set_ylabel(f"{AXES[second]} (m)")
    figure.suptitle(title + f", {grid.shape[3]} orientations per point")
    return figure


def _edges(coordinates: np.ndarray) -> tuple[float, float]:
    """The image extent of cell centres ``coordinates`` (half a spacing beyond each end)."""
    if len(coordinates) == 1:
        return float(coordinates[0]) - 0.5, float(coordinates[0]) + 0.5
    half = 0.5 * float(coordinates[1] - coordinates[0])
    return float(coordinates[0]) - half, float(coordinates[-1]) + half
