"""Figures of the reproduction (matplotlib, no display needed).

* :func:`time_series_figure`: the analogue of the paper's Figs. 5-7 for one run (joint angles and
  rates, speeds, directional error, S4 and r_s, the scale b), crossings of S4 = 0 marked and the
  singular region |S4| <= eps shaded;
* :func:`comparison_figure`: srsik against the baselines (joint rates, directional error, path
  deviation, S4);
* :func:`snapshots_figure`: the analogue of Fig. 8, the arm in 3D along the path with the outer
  workspace boundary;
* :func:`wrist_paths_figure`: top view of every method's wrist path for the circle of Fig. 4;
* :func:`animate`: an animated GIF of every run of an experiment together;
* :func:`following_figure` (from :mod:`srsik.viewer.figures`): runs of
  :class:`srsik.PathFollower` on one path; :func:`report_following_figure` the same as the
  report shows it.

All functions build a :class:`matplotlib.figure.Figure` directly (no pyplot state) and write it
with :func:`save_figure`.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.image
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from PIL import Image

from srsik.exceptions import InvalidParameterError
from srsik.method.scaling import region_threshold
from srsik.model.arm import SRSArm
from srsik.motion import metrics
from srsik.motion.following import FollowRun
from srsik.motion.simulation import Trajectory
from srsik.paths.commands import CircularWristPath, Command, ConstantTwist
from srsik.viewer.figures import COLORS, LINESTYLES, following_figure

__all__ = [
    "animate",
    "comparison_figure",
    "following_figure",
    "report_following_figure",
    "save_figure",
    "snapshots_figure",
    "time_series_figure",
    "wrist_paths_figure",
]

#: Directional errors are plotted on a log axis; exact zeros are shown at this floor.
ERROR_FLOOR = 1e-17


def save_figure(figure: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``figure`` as PNG (or the format of the suffix); returns the path.

    A PNG of a figure with a layout engine (all of srsik's use constrained layout, which fits
    their content into the canvas) is drawn once and its pixels written as they are
    (``savefig`` would add a layout-only draw before the real one); any other figure is saved
    with ``bbox_inches="tight"``.
    """
    path = Path(path)
    if path.suffix.lower() != ".png" or figure.get_layout_engine() is None:
        # Another format, or a figure without a layout engine (one of the user's): as savefig
        # with a tight bounding box, so that nothing is clipped.
        figure.savefig(path, dpi=dpi, bbox_inches="tight")
        return path
    canvas = figure.canvas
    if not isinstance(canvas, FigureCanvasAgg):
        canvas = FigureCanvasAgg(figure)
    previous = figure.get_dpi()
    figure.set_dpi(dpi)
    try:
        canvas.draw()
        matplotlib.image.imsave(path, canvas.buffer_rgba(), format="png", dpi=dpi)
    finally:
        figure.set_dpi(previous)
    return path


def _singular_intervals(trajectory: Trajectory, n: int) -> list[tuple[float, float]]:
    """Time intervals [first, last sample] with |S4| <= eps(n)."""
    inside = np.abs(trajectory.measures["s4"]) <= region_threshold(n)
    edges = np.flatnonzero(np.diff(np.r_[False, inside, False].astype(int)))
    starts, ends = edges[::2], edges[1::2] - 1
    return [
        (float(trajectory.time[a]), float(trajectory.time[b]))
        for a, b in zip(starts, ends, strict=True)
    ]


def _mark_singularity(axes: Axes, trajectory: Trajectory, n: int, legend: bool = False) -> None:
    """Shade the singular region and draw the S4 = 0 crossings on ``axes``."""
    for i, (a, b) in enumerate(_singular_intervals(trajectory, n)):
        label = f"singular region |S4| <= {region_threshold(n):.3f}" if legend and i == 0 else None
        axes.axvspan(a, b, color="0.85", zorder=0, label=label)
    for i, t in enumerate(metrics.crossing_times(trajectory)):
        label = "S4 = 0 crossing" if legend and i == 0 else None
        axes.axvline(t, color="k", linestyle="--", linewidth=0.8, label=label)


def _legend(axes: Axes, **options) -> None:
    """A legend, only when something on ``axes`` is labelled."""
    if axes.get_legend_handles_labels()[0]:
        axes.legend(**options)


def _signed_speed(achieved: np.ndarray, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(achieved component along the commanded direction, |command|) per sample.

    Negative values show the reflection: the motion running back along the path.
    """
    norm = np.linalg.norm(command, axis=1)
    unit = np.divide(command, norm[:, None], out=np.zeros_like(command), where=norm[:, None] > 0)
    return np.einsum("ij,ij->i", achieved, unit), norm


def _log_errors(values: np.ndarray) -> np.ndarray:
    return np.maximum(values, ERROR_FLOOR)


def _honest_limits(axes: Axes, *series: np.ndarray) -> None:
    """Plain tick labels (no offset) and y limits that include 0: a ripple of 1e-7 on a
    constant speed stays a flat line instead of filling the panel."""
    values = np.concatenate([np.ravel(v) for v in series])
    values = values[np.isfinite(values)]
    low, high = min(0.0, float(values.min(initial=0.0))), max(0.0, float(values.max(initial=0.0)))
    margin = 0.08 * (high - low) or 1.0
    axes.set_ylim(low - margin, high + margin)
    axes.ticklabel_format(axis="y", useOffset=False, style="plain")


#: Joint rates at or below this (rad/s) are not drawn on the log axes: exact zeros (a held
#: arm) have no logarithm; the legend says so.
RATE_FLOOR = 1e-9


def _positive(values: np.ndarray, floor: float) -> np.ndarray:
    """``values`` with those at or below ``floor`` masked (NaN): not drawn on a log axis."""
    return np.where(values > floor, values, np.nan)


def _own_crossings(axes: Axes, trajectory: Trajectory, color: str) -> None:
    """This run's S4 = 0 crossings as thin vertical lines in its colour."""
    for t in metrics.crossing_times(trajectory):
        axes.axvline(t, color=color, linestyle=(0, (4, 3)), linewidth=0.8, alpha=0.8)


def time_series_figure(trajectory: Trajectory, *, title: str, n: int = 2) -> Figure:
    """Figs. 5-7 analogue for one run: six panels against time."""
    figure = Figure(figsize=(12, 10), layout="constrained")
    axes = figure.subplots(3, 2, sharex=True).ravel()
    t = trajectory.time
    full = trajectory.command.shape[1] == 6

    for j in range(trajectory.q.shape[1]):
        axes[0].plot(t, np.degrees(trajectory.q[:, j]), label=f"q{j + 1}")
        axes[1].plot(t, trajectory.qdot[:, j], label=f"q{j + 1}")
    axes[0].set_ylabel("joint angle (deg)")
    axes[1].set_ylabel("joint rate (rad/s)")
    axes[0].legend(ncol=4, fontsize=8)

    what = "flange" if full else "wrist-centre"
    along, commanded = _signed_speed(trajectory.achieved[:, :3], trajectory.command[:, :3])
    axes[2].plot(t, along, color="tab:blue", label=f"{what} velocity along the command")
    axes[2].plot(t, commanded, color="k", linestyle=":", linewidth=1.0, label="commanded speed")
    axes[2].set_ylabel("speed along the command (m/s)")
    _honest_limits(axes[2], along, commanded)
    if full:
        twin = axes[2].twinx()
        along, commanded = _signed_speed(trajectory.achieved[:, 3:], trajectory.command[:, 3:])
        twin.plot(t, along, color="tab:red", linestyle="--", label="angular velocity along it")
        twin.set_ylabel("angular speed along the command (rad/s)", color="tab:red")
        _honest_limits(twin, along, commanded)
        twin.legend(loc="lower right", fontsize=8)
    axes[2].legend(loc="lower left", fontsize=8)

    for name, error in metrics.directional_errors(trajectory).items():
        values = np.where(error.valid, _log_errors(error.against_scaled), np.nan)
        axes[3].semilogy(t, values, label=f"{name} velocity")
    axes[3].set_ylabel("angle to scale * command (rad)")
    axes[3].set_ylim(ERROR_FLOOR / 2, 10.0)
    axes[3].legend(fontsize=8)

    axes[4].plot(t, trajectory.measures["s4"], color="tab:purple", label="S4 = sin q4")
    axes[4].axhline(0.0, color="k", linewidth=0.5)
    axes[4].set_ylabel("elbow index S4")
    twin = axes[4].twinx()
    twin.plot(t, trajectory.measures["r_s"], color="tab:green", label="r_s")
    twin.set_ylabel("shoulder-wrist distance r_s (m)", color="tab:green")
    axes[4].legend(loc="lower left", fontsize=8)

    axes[5].plot(t, trajectory.scale, color="tab:brown")
    axes[5].set_ylabel("applied scale b")
    axes[5].set_ylim(-1.1, 1.1)

    for k, ax in enumerate(axes):
        _mark_singularity(ax, trajectory, n, legend=(k == 5))
        ax.grid(True, alpha=0.3)
    _legend(axes[5], loc="lower left", fontsize=8)
    axes[4].set_xlabel("time (s)")
    axes[5].set_xlabel("time (s)")
    figure.suptitle(title)
    return figure


#: The floor :func:`following_figure` draws zero joint rates at (rad/s).
FOLLOWING_RATE_FLOOR = 1e-6


def report_following_figure(
    runs: dict[str, FollowRun],
    arm: SRSArm,
    contacts: dict[str, Any] | None = None,
    *,
    title: str = "",
) -> Figure:
    """:func:`following_figure` as the report shows it: each y label wrapped to two lines
    (a long one ran into the tick labels of the panel above) and the zero joint rates of a
    held or finished run masked instead of drawn at the log axis' floor (the panel says so)."""
    figure = following_figure(runs, arm, contacts, title=title)
    for ax in figure.axes:
        ax.set_ylabel(textwrap.fill(ax.get_ylabel(), 24), fontsize=9)
    rates = figure.axes[4]
    for line in rates.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        line.set_ydata(np.where(y > FOLLOWING_RATE_FLOOR * (1 + 1e-9), y, np.nan))
    rates.relim()
    rates.autoscale_view()
    rates.set_title("zero rates (held, or at the path's end) are not drawn", fontsize=8)
    return figure


def _path_deviation(trajectory: Trajectory, command: Command) -> tuple[np.ndarray, str]:
    if isinstance(command, ConstantTwist) and trajectory.flange_pose is not None:
        deviation = metrics.twist_path_deviation(trajectory, command)[0]
        return deviation, "flange distance from the line (m)"
    if isinstance(command, CircularWristPath):
        deviation = metrics.wrist_path_deviation(trajectory, command)
        return deviation, "wrist distance from the circle (m)"
    raise InvalidParameterError(
        "command", type(command).__name__, "has no path deviation (a line needs flange poses)"
    )


def _run_label(name: str, trajectory: Trajectory) -> str:
    if trajectory.completed:
        return name
    return f"{name} ({trajectory.status} at {trajectory.time[-1]:.2f} s)"


def comparison_figure(
    trajectories: dict[str, Trajectory], command: Command, *, title: str, n: int = 2
) -> Figure:
    """srsik against the baselines: joint rates, angle to the commanded line (the same measure
    for every method), path deviation and S4 with each run's S4 = 0 crossings in its colour.
    Grey: the first run's singular region. Zero joint rates are not drawn (log axis)."""
    figure = Figure(figsize=(12, 8), layout="constrained")
    axes = figure.subplots(2, 2, sharex=True).ravel()
    for (name, trajectory), color, style in zip(
        trajectories.items(), COLORS, LINESTYLES, strict=False
    ):
        t = trajectory.time
        rates = _positive(np.abs(trajectory.qdot).max(axis=1), RATE_FLOOR)
        axes[0].semilogy(t, rates, color=color, linestyle=style, label=_run_label(name, trajectory))
        _own_crossings(axes[3], trajectory, color)
        linear = metrics.directional_errors(trajectory)["linear"]
        to_line = np.where(linear.valid, _log_errors(linear.to_line), np.nan)
        axes[1].semilogy(t, to_line, color=color, linestyle=style)
        deviation, ylabel = _path_deviation(trajectory, command)
        axes[2].semilogy(t, np.maximum(deviation, 1e-13), color=color, linestyle=style)
        axes[3].plot(t, trajectory.measures["s4"], color=color, linestyle=style)
    axes[0].set_ylabel("largest joint rate |qdot| (rad/s)")
    axes[1].set_ylabel("linear velocity: angle to the commanded line (rad)")
    axes[1].set_ylim(ERROR_FLOOR / 2, 3.0)
    axes[2].set_ylabel(ylabel)
    axes[3].set_ylabel("elbow index S4")
    axes[3].axhline(0.0, color="k", linewidth=0.5)
    axes[0].legend(fontsize=8)
    first_name, first = next(iter(trajectories.items()))
    for ax in axes:
        for a, b in _singular_intervals(first, n):
            ax.axvspan(a, b, color="0.88", zorder=0)
        ax.grid(True, alpha=0.3)
    axes[3].set_title(
        f"grey: {first_name}'s singular region; dashed verticals: each run's S4 = 0 "
        "crossings, in its colour",
        fontsize=8,
    )
    axes[0].set_title("zero rates (a stopped arm) are not drawn", fontsize=8)
    axes[2].set_xlabel("time (s)")
    axes[3].set_xlabel("time (s)")
    figure.suptitle(title)
    return figure


def _arm_points(arm: SRSArm, trajectory: Trajectory, k: int) -> np.ndarray:
    """Shoulder, elbow, wrist centre (and flange for 7 joints) at sample ``k``, rows of m.

    The wrist centre and flange are the trajectory's own records; only the elbow is computed.
    """
    points = [arm.shoulder, arm.elbow(trajectory.q[k]), trajectory.wrist_center[k]]
    if trajectory.flange_pose is not None:
        points.append(trajectory.flange_pose[k, :3, 3])
    return np.array(points)


def _draw_boundary(ax, arm: SRSArm, command: Command) -> None:
    """Outer workspace boundary: a circle in the path's plane for B, a wireframe sphere else."""
    reach, centre = arm.outer_reach, arm.shoulder
    if isinstance(command, CircularWristPath):
        angle = np.linspace(0.0, 2 * np.pi, 200)
        ring = centre + reach * (
            np.outer(np.cos(angle), command.u) + np.outer(np.sin(angle), command.w)
        )
        ax.plot(*ring.T, color="0.6", linewidth=1.0, label="outer boundary r_s = d3 + d5")
        gammas = np.linspace(command.gamma_start, command.gamma_end, 200)
        circle = np.array([command.position(g) for g in gammas])
        ax.plot(*circle.T, color="k", linestyle="--", linewidth=1.0, label="desired wrist path")
        return
    u, v = np.mgrid[0 : 2 * np.pi : 25j, 0 : np.pi : 13j]
    ax.plot_wireframe(
        centre[0] + reach * np.cos(u) * np.sin(v),
        centre[1] + reach * np.sin(u) * np.sin(v),
        centre[2] + reach * np.cos(v),
        color="0.8",
        linewidth=0.4,
        label="outer boundary r_s = d3 + d5",
    )


def snapshots_figure(
    arm: SRSArm, trajectory: Trajectory, command: Command, *, title: str, count: int = 7
) -> Figure:
    """Fig. 8 analogue: the arm at ``count`` instants along the run, in 3D, coloured by time."""
    figure = Figure(figsize=(8, 7), layout="constrained")
    ax = figure.add_subplot(projection="3d")
    _draw_boundary(ax, arm, command)
    tip = _tip(trajectory)
    if isinstance(command, ConstantTwist) and trajectory.flange_pose is not None:
        start = trajectory.flange_pose[0]
        reached = [command.path_parameter(start, point) for point in tip]
        ends = np.array(
            [command.reference_pose(start, s)[:3, 3] for s in (min(reached), max(reached))]
        )
        ax.plot(*ends.T, color="k", linestyle="--", linewidth=1.0, label="commanded flange line")
    ax.plot(*tip.T, color="tab:red", linewidth=1.2, label="achieved path")
    indices = np.linspace(0, len(trajectory) - 1, count).round().astype(int)
    colormap = matplotlib.colormaps["viridis"]
    end = float(trajectory.time[-1]) or 1.0
    for k in indices:
        points = _arm_points(arm, trajectory, k)
        color = colormap(trajectory.time[k] / end)
        ax.plot(*points.T, color=color, marker="o", markersize=3, linewidth=2)
    mappable = ScalarMappable(norm=Normalize(0.0, end), cmap=colormap)
    figure.colorbar(mappable, ax=ax, shrink=0.6, label="time (s)")
    _equal_axes(ax, arm)
    if isinstance(command, CircularWristPath):
        ax.view_init(elev=60, azim=-70)  # the path is planar: look from above
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title)
    return figure


def _tip(trajectory: Trajectory) -> np.ndarray:
    """Flange positions (7 joints) or wrist centres (positioning), (N, 3) m."""
    if trajectory.flange_pose is not None:
        return trajectory.flange_pose[:, :3, 3]
    return trajectory.wrist_center


def wrist_paths_figure(
    trajectories: dict[str, Trajectory], path: CircularWristPath, *, title: str
) -> Figure:
    """Top view of every method's wrist path, and its signed distance from the circle."""
    figure = Figure(figsize=(13, 5.5), layout="constrained")
    overview, offset = figure.subplots(1, 2, width_ratios=(1, 1.4))
    arm = path.arm
    angle = np.linspace(-np.pi, np.pi, 400)
    overview.plot(
        *(arm.outer_reach * np.c_[np.cos(angle), np.sin(angle)]).T,
        color="0.6",
        label="outer boundary r_s = d3 + d5",
    )
    gammas = np.linspace(path.gamma_start, path.gamma_end, 400)
    desired = np.array([path.position(g) for g in gammas]) - arm.shoulder
    to_plane = np.c_[path.u, path.w]  # base -> (u, w) coordinates of the path's plane
    overview.plot(
        *(desired @ to_plane).T, "k--", linewidth=0.8, zorder=10, label="desired wrist path"
    )
    centre = np.array([path.center_distance, 0.0])
    count = len(trajectories)
    for k, ((name, trajectory), color, style) in enumerate(
        zip(trajectories.items(), COLORS, LINESTYLES, strict=False)
    ):
        # The first run (srsik's) on top as a thin line with open circles: a baseline on the
        # same curve shows through it and cannot hide it.
        first = k == 0
        look: dict[str, Any] = {
            "color": color,
            "linestyle": style,
            "linewidth": 1.0 if first else 1.4,
            "zorder": 3 + count - k,
            "label": name,
        }
        if first:
            look.update(
                marker="o",
                markersize=6,
                markerfacecolor="none",
                markeredgewidth=1.3,
                markevery=max(1, len(trajectory) // 25),
            )
        plane = (trajectory.wrist_center - arm.shoulder) @ to_plane
        overview.plot(*plane.T, **look)
        relative = plane - centre
        along = np.degrees(np.arctan2(relative[:, 1], relative[:, 0]))
        signed = (np.linalg.norm(relative, axis=1) - path.radius) * 1e3
        offset.plot(along, signed, **look)
    overview.set_aspect("equal")
    overview.set_xlabel("along the centre direction u (m)")
    overview.set_ylabel("along the tangent direction w (m)")
    overview.legend(fontsize=8, loc="lower left")
    offset.axhline(0.0, color="k", linewidth=0.6)
    offset.axvline(0.0, color="0.5", linestyle=":", label="tangency point (gamma = 0)")
    offset.set_xlabel("angle of the wrist about the circle's centre (deg)")
    offset.set_ylabel("signed distance from the circle (mm, < 0: inside)")
    offset.legend(fontsize=8)
    for ax in (overview, offset):
        ax.grid(True, alpha=0.3)
    figure.suptitle(title)
    return figure


def _equal_axes(ax, arm: SRSArm) -> None:
    reach = arm.outer_reach + arm.d_wf
    centre = arm.shoulder
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - reach, c + reach)
    ax.set_box_aspect((1, 1, 1))


def _canvas_image(canvas: FigureCanvasAgg) -> Image.Image:
    """The canvas's current pixels as an RGB image (a copy: the canvas reuses its buffer)."""
    return Image.fromarray(np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3]))


def _write_gif(images: list[Image.Image], path: Path, fps: int) -> None:
    """Write ``images`` as a looping GIF with one palette shared by every frame.

    The palette is made from the first, middle and last frame together; a shared palette keeps
    the static background identical between frames, so each frame stores only what moved.
    """
    width, height = images[0].size
    picks = (images[0], images[len(images) // 2], images[-1])
    sample = Image.new("RGB", (width, height * len(picks)))
    for i, image in enumerate(picks):
        sample.paste(image, (0, i * height))
    palette = sample.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    frames = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)


def animate(
    arm: SRSArm,
    trajectories: dict[str, Trajectory],
    command: Command,
    path: str | Path,
    *,
    title: str,
    frames: int = 50,
    fps: int = 10,
    dpi: int = 90,
) -> Path:
    """Write an animated GIF of every run of ``trajectories`` together; returns the path.

    Each method's arm and its tip trace get their own colour; a run that stopped early (a
    diverged baseline) stays at its last sample. The first run sets the title's S4 and b.

    The figure is laid out once and its static part (axes, boundary, legend) drawn once; each
    frame redraws only the arms, traces and title over a copy of it (blitting).
    """
    figure = Figure(figsize=(6.4, 6.4), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(figure)
    ax = figure.add_subplot(projection="3d")
    _draw_boundary(ax, arm, command)
    _equal_axes(ax, arm)
    if isinstance(command, CircularWristPath):
        ax.view_init(elev=60, azim=-70)
    for axis, name in ((ax.xaxis, "x (m)"), (ax.yaxis, "y (m)"), (ax.zaxis, "z (m)")):
        axis.set_major_locator(MaxNLocator(4))  # few ticks: their labels do not overlap
        axis.set_label_text(name, fontsize=10)
    ax.tick_params(labelsize=9, pad=1)
    artists = _run_artists(ax, trajectories)
    legend = ax.legend(fontsize=9, loc="upper left")
    label = ax.set_title(title, fontsize=11)
    first = next(iter(trajectories.values()))
    times = np.linspace(0.0, float(first.time[-1]), frames)

    def update(frame: int) -> None:
        t = times[frame]
        for trajectory, tip, links, trace in artists:
            k = min(int(np.searchsorted(trajectory.time, t)), len(trajectory) - 1)
            links.set_data_3d(*_arm_points(arm, trajectory, k).T)
            trace.set_data_3d(*tip[: k + 1].T)
        k = min(int(np.searchsorted(first.time, t)), len(first) - 1)
        label.set_text(
            f"{title}\nt = {t:.2f} s, {first.solver_name}: S4 = {first.measures['s4'][k]:+.3f}, "
            f"b = {first.scale[k]:+.2f}"
        )

    lines = [artist for *_, links, trace in artists for artist in (links, trace)]
    images = _blitted_frames(canvas, ax, label, legend, lines, update, frames)
    path = Path(path)
    _write_gif(images, path, fps)
    return path


def _run_artists(ax: Any, trajectories: dict[str, Trajectory]) -> list[tuple[Any, ...]]:
    """Per run (trajectory, tip trace (N, 3), arm line, trace line), in its colour and style."""
    artists = []
    for (name, trajectory), color, style in zip(
        trajectories.items(), COLORS, LINESTYLES, strict=False
    ):
        (links,) = ax.plot(
            [],
            [],
            [],
            color=color,
            marker="o",
            linewidth=2.0,
            linestyle=style,
            label=_run_label(name, trajectory),
        )
        (trace,) = ax.plot([], [], [], color=color, linewidth=0.8)
        artists.append((trajectory, _tip(trajectory), links, trace))
    return artists


def _blitted_frames(
    canvas: FigureCanvasAgg,
    ax: Any,
    label: Any,
    legend: Any,
    lines: list[Any],
    update: Callable[[int], None],
    frames: int,
) -> list[Image.Image]:
    """The frames: the static part drawn once, then per frame the lines and the title."""
    figure = canvas.figure
    update(0)
    # Lay the figure out with the title's two lines in place. Twice: the 3D axes' extent (and
    # so the layout) depends on a previous draw, and the second layout is the settled one.
    canvas.draw()
    canvas.draw()
    figure.set_layout_engine("none")  # keep that layout for every frame
    # The background: everything but the lines and the title's text (emptied, not hidden: a
    # hidden title would be moved by the axes' title placement).
    label.set_text("")
    for line in lines:
        line.set_visible(False)
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    # The legend stays above the lines, as in a full draw: its box is pasted back each frame.
    legend_box = canvas.copy_from_bbox(legend.get_window_extent())
    for line in lines:
        line.set_visible(True)
    images = []
    for frame in range(frames):
        update(frame)
        canvas.restore_region(background)
        for line in lines:
            ax.draw_artist(line)
        ax.draw_artist(label)
        canvas.restore_region(legend_box)
        images.append(_canvas_image(canvas))
    return images
