"""Figures of runs (matplotlib, no display needed): what a user looks at after a run.

:func:`following_figure` shows runs of :class:`srsik.PathFollower`. The figures are built on a
:class:`matplotlib.figure.Figure` directly (no pyplot state). ``import srsik`` does not import
this module; ``srsik.viewer`` loads it on first use.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from srsik.exceptions import InvalidParameterError
from srsik.model.arm import SRSArm, check_arm
from srsik.motion.following import FollowRun
from srsik.paths.boundary import BoundaryContact

#: Line colours and styles of the runs, in order.
COLORS = ("tab:blue", "tab:red", "tab:orange", "tab:green", "tab:purple", "tab:brown")
LINESTYLES = ("-", "--", "-", "-.", ":", "--")


def following_figure(
    runs: dict[str, FollowRun],
    arm: SRSArm,
    contacts: Mapping[str, Sequence[BoundaryContact]] | None = None,
    *,
    title: str = "",
) -> Figure:
    """Runs of :class:`srsik.PathFollower` (on one path or several) over time (s): the path
    parameter s (each run's boundary contacts, ``contacts[name]`` if given, e.g.
    ``{name: follower.contacts}``, dashed in its colour), the applied scale b (shaded: where
    the path's own factor acted), S4, the pose errors (m, rad), the largest joint rate (rad/s)
    and the shoulder-wrist distance (m) against both boundaries. Write it with
    ``figure.savefig(path)``."""
    contacts = _checked(runs, arm, contacts, title)
    figure = Figure(figsize=(12, 9), layout="constrained")
    axes = figure.subplots(3, 2, sharex=True).ravel()
    styles = zip(itertools.cycle(COLORS), itertools.cycle(LINESTYLES), strict=False)
    for (name, run), (color, style) in zip(runs.items(), styles, strict=False):
        t = run.time
        label = name + (f" (held at {run.held_at:.2f} s)" if run.held_at is not None else "")
        axes[0].plot(t, run.s, color=color, linestyle=style, label=label)
        axes[1].plot(t, run.scale, color=color, linestyle=style)
        if np.any(run.path_factor):
            axes[1].fill_between(
                t, -1.05, 1.05, where=run.path_factor, color=color, alpha=0.08, linewidth=0
            )
        axes[2].plot(t, run.elbow_index, color=color, linestyle=style)
        axes[3].semilogy(t, np.maximum(run.position_error, 1e-16), color=color, linestyle=style)
        axes[3].semilogy(
            t, np.maximum(run.orientation_error, 1e-16), color=color, linestyle=":", alpha=0.7
        )
        axes[4].semilogy(
            t, np.maximum(np.abs(run.qdot).max(axis=1), 1e-6), color=color, linestyle=style
        )
        distance = np.linalg.norm(arm.wrist_center_batch(run.q) - arm.shoulder, axis=1)
        axes[5].plot(t, distance, color=color, linestyle=style)
        for contact in contacts.get(name, ()):
            axes[0].axhline(contact.s, color=color, linestyle="--", linewidth=0.6)
    for reach in (arm.outer_reach, arm.inner_reach):
        axes[5].axhline(reach, color="k", linestyle="--", linewidth=0.6)
    axes[0].set_ylabel("path parameter s (m)")
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("applied scale b (shaded: path factor)")
    axes[1].set_ylim(-1.1, 1.1)
    axes[2].set_ylabel("elbow index S4")
    axes[2].axhline(0.0, color="k", linewidth=0.5)
    axes[3].set_ylabel("path error: m (solid), rad (dotted)")
    axes[4].set_ylabel("largest joint rate |qdot| (rad/s)")
    axes[5].set_ylabel("shoulder-wrist distance (m); boundaries dashed")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[4].set_xlabel("time (s)")
    axes[5].set_xlabel("time (s)")
    figure.suptitle(title)
    return figure


def _checked(
    runs: object, arm: object, contacts: object, title: object
) -> Mapping[str, Sequence[BoundaryContact]]:
    """The arguments of :func:`following_figure` checked; the contacts ({} for None)."""
    if not isinstance(runs, Mapping) or not runs:
        message = "must map run names to FollowRun, e.g. {name: run}"
        raise InvalidParameterError("runs", runs, message)
    for name, run in runs.items():
        if not isinstance(name, str) or not isinstance(run, FollowRun):
            raise InvalidParameterError(
                "runs", {name: run}, "must map run names (str) to srsik.FollowRun"
            )
    check_arm(arm)
    if not isinstance(title, str):
        raise InvalidParameterError("title", title, "must be a string")
    contacts = {} if contacts is None else contacts
    if not isinstance(contacts, Mapping):
        raise InvalidParameterError(
            "contacts", contacts, "must map run names to contacts, e.g. {name: follower.contacts}"
        )
    for name, found in contacts.items():
        if not isinstance(found, Sequence) or not all(
            isinstance(c, BoundaryContact) for c in found
        ):
            raise InvalidParameterError(
                f"contacts[{name!r}]", found, "must be a sequence of BoundaryContact"
            )
    return contacts
