"""Figures of a base placement (matplotlib, no pyplot state): the margins along the task at the
chosen base, and the score over the candidate bases (``docs/placement.md``)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from srsik.exceptions import InvalidParameterError
from srsik.maps.placement import Placement


def _checked(placement: object) -> Placement:
    if not isinstance(placement, Placement):
        raise InvalidParameterError("placement", placement, "must be a srsik.maps Placement")
    return placement


def placement_margins_figure(placement: Placement, *, title: str = "") -> Figure:
    """The margins along the task (x: task sample) at the chosen base: the held arm angle
    (rad) with its feasible arc shaded, the arc width (rad), the elbow margin |S4| and the
    joint-limit margin, each with its worst sample marked. A placement that is not executable
    gives a figure that says so."""
    result = _checked(placement)
    figure = Figure(figsize=(10, 8), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True)
    label = f"base x {result.base[0, 3]:.3f} m, y {result.base[1, 3]:.3f} m, " + (
        f"yaw {math.atan2(result.base[1, 0], result.base[0, 0]):.3f} rad, branch {result.branch}"
    )
    figure.suptitle((title + "\n" if title else "") + label)
    if result.margins is None:
        axes[0].text(
            0.5, 0.5, "no branch runs the whole task", ha="center", transform=axes[0].transAxes
        )
        return figure
    m = result.margins
    k = np.arange(len(m.width))
    axes[0].fill_between(
        k, m.arc_start, m.arc_start + m.width, color="tab:blue", alpha=0.15, linewidth=0
    )
    axes[0].plot(k, m.arm_angle, color="tab:blue", marker=".")
    axes[0].set_ylabel("arm angle held (rad)")
    for index, (name, values) in enumerate(
        (("arc width (rad)", m.width), ("elbow |S4|", m.elbow), ("limit margin", m.limits)), 1
    ):
        axes[index].plot(k, values, color="tab:blue", marker=".")
        worst = int(np.argmin(values))
        axes[index].plot([worst], [values[worst]], "v", color="tab:red")
        axes[index].set_ylabel(name)
        axes[index].set_ylim(bottom=0.0)
    axes[-1].set_xlabel("task sample")
    return figure


def placement_score_figure(placement: Placement, *, title: str = "") -> Figure:
    """The score over the candidate bases (``placement.table``): per base position (x, y) the
    best score over its yaws (colour; bases that do not run the task grey), the yaw of that
    best as an arrow, and the chosen base starred."""
    result = _checked(placement)
    table = result.table
    x, y = table.bases[:, 0, 3], table.bases[:, 1, 3]
    yaw = np.arctan2(table.bases[:, 1, 0], table.bases[:, 0, 0])
    keys = np.round(np.stack([x, y], axis=1), 9)
    places, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    best = np.full(len(places), -np.inf)
    best_yaw = np.zeros(len(places))
    for i, score in enumerate(table.scores):
        if score > best[inverse[i]]:
            best[inverse[i]], best_yaw[inverse[i]] = score, yaw[i]
    figure = Figure(figsize=(7, 6), layout="constrained")
    axis = figure.subplots()
    runs = best >= 0.0
    axis.scatter(
        places[~runs, 0], places[~runs, 1], color="0.8", marker="s", label="not executable"
    )
    if runs.any():
        dots = axis.scatter(
            places[runs, 0], places[runs, 1], c=best[runs], cmap="viridis", marker="s"
        )
        figure.colorbar(dots, ax=axis, label=f"score ({result.criterion})")
        axis.quiver(
            places[runs, 0],
            places[runs, 1],
            np.cos(best_yaw[runs]),
            np.sin(best_yaw[runs]),
            angles="xy",
            color="k",
            width=0.003,
        )
    axis.plot(
        result.base[0, 3], result.base[1, 3], "*", color="tab:red", markersize=15, label="chosen"
    )
    axis.set_xlabel("base x (m)")
    axis.set_ylabel("base y (m)")
    axis.set_aspect("equal", adjustable="datalim")
    axis.legend(loc="best")
    axis.set_title(title or f"best score over yaw per base position; chosen {result.score:.3f}")
    return figure
