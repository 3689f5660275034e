"""Figures are written headless and are valid images with the expected content."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

import srsik
from srsik.motion.simulation import simulate
from srsik.reproduce import plots
from srsik.reproduce.experiments import experiment_a, experiment_b


@pytest.fixture(scope="module")
def short_runs():
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", srsik.exceptions.ReversalWarning)  # A's reflected run
        for experiment in (experiment_a(), experiment_b()):
            runs[experiment.key] = (
                experiment,
                {
                    s.name: simulate(
                        s, experiment.q0, experiment.command, 0.6, 0.02, progress=False
                    )
                    for s in experiment.solvers[:3]
                },
            )
    return runs


def assert_image(path, frames: int = 1):
    with Image.open(path) as image:
        assert image.size[0] > 200 and image.size[1] > 200
        assert getattr(image, "n_frames", 1) >= frames


@pytest.mark.parametrize("key", ["A", "B"])
def test_figures_are_written(tmp_path, short_runs, key):
    experiment, runs = short_runs[key]
    main = next(iter(runs.values()))
    figures = [
        plots.time_series_figure(main, title="series"),
        plots.comparison_figure(runs, experiment.command, title="comparison"),
        plots.snapshots_figure(experiment.arm, main, experiment.command, title="snapshots"),
    ]
    if key == "B":
        figures.append(plots.wrist_paths_figure(runs, experiment.command, title="paths"))
    for i, figure in enumerate(figures):
        assert_image(plots.save_figure(figure, tmp_path / f"{key}_{i}.png"))
    gif = plots.animate(
        experiment.arm,
        runs,
        experiment.command,
        tmp_path / f"{key}.gif",
        title="animation",
        frames=5,
    )
    assert_image(gif, frames=5)


def test_time_series_axes_are_labelled(short_runs):
    experiment, runs = short_runs["A"]
    figure = plots.time_series_figure(next(iter(runs.values())), title="series")
    labels = [ax.get_ylabel() for ax in figure.axes]
    for expected in (
        "joint angle (deg)",
        "joint rate (rad/s)",
        "speed along the command (m/s)",
        "angle to scale * command (rad)",
        "elbow index S4",
        "applied scale b",
    ):
        assert expected in labels
    assert all(ax.get_xlabel() == "time (s)" for ax in figure.axes[4:6])


def test_singular_region_shading_follows_s4(paper_arm):
    q0 = np.radians([70, 20, 20, 50, 50, 20, 0])
    run = simulate(
        srsik.SingularityConsistentSolver(paper_arm),
        q0,
        srsik.paths.ConstantTwist([0, 0.4, 0, 0.2, 0, 0]),
        0.6,
        0.01,
        progress=False,
    )
    intervals = plots._singular_intervals(run, 2)
    assert len(intervals) == 1
    start, end = intervals[0]
    inside = np.abs(run.measures["s4"]) <= srsik.method.scaling.region_threshold(2)
    assert (start, end) == (run.time[inside][0], run.time[inside][-1])


def test_animation_frames_show_the_title_and_the_motion(tmp_path, short_runs):
    """Every frame carries its title (drawn over the blitted background) and the arms move."""
    experiment, runs = short_runs["A"]
    gif = plots.animate(
        experiment.arm, runs, experiment.command, tmp_path / "a.gif", title="animation", frames=4
    )
    frames = []
    with Image.open(gif) as image:
        for i in range(image.n_frames):
            image.seek(i)
            frames.append(np.asarray(image.convert("RGB"), dtype=int))
    assert len(frames) == 4
    for frame in frames:
        title_strip = frame[:30].min(axis=2)
        assert (title_strip < 100).sum() > 50  # dark text pixels where the title is
    assert np.abs(frames[0] - frames[-1]).max(axis=2).astype(bool).sum() > 50


def test_a_figure_without_layout_engine_is_saved_uncropped(tmp_path):
    """A user's figure without constrained layout keeps text that sticks out of the axes."""
    figure = Figure(figsize=(3, 2))
    ax = figure.add_subplot()
    ax.set_ylabel("a long label " * 3)
    tight = plots.save_figure(figure, tmp_path / "tight.png", dpi=50)
    with Image.open(tight) as image:
        width = image.size[0]
    figure.savefig(tmp_path / "plain.png", dpi=50)  # cuts the label at the canvas edge
    with Image.open(tmp_path / "plain.png") as image:
        assert image.size[0] == 150 and width != 150
