"""What the report's figures show: plain speed axes that include zero, zero joint rates masked
rather than drawn at a floor, each run's own crossings, srsik's path visible on top of a
baseline's, wrapped labels; the HTML path's inline markup; the viewer pages."""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from PIL import Image

import srsik
import srsik.viewer
from srsik.motion.simulation import simulate
from srsik.reproduce import plots
from srsik.reproduce.cases import report_cases
from srsik.reproduce.experiments import experiment_a, experiment_b
from srsik.reproduce.report import write_viewer_pages
from srsik.reproduce.report.document import inline_html
from srsik.viewer.figures import COLORS


@pytest.fixture(scope="module")
def runs():
    """Experiments A and B, 1 s of three runs each (A's SC run crosses S4 = 0 at 0.34 s)."""
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", srsik.exceptions.ReversalWarning)
        for experiment in (experiment_a(), experiment_b()):
            out[experiment.key] = (
                experiment,
                {
                    s.name: simulate(
                        s, experiment.q0, experiment.command, 1.0, 0.01, progress=False
                    )
                    for s in experiment.solvers[:3]
                },
            )
    return out


def test_the_speed_axis_is_plain_and_includes_zero(runs):
    experiment, trajectories = runs["B"]
    trajectory = next(iter(trajectories.values()))
    figure = plots.time_series_figure(trajectory, title="B", n=experiment.n)
    FigureCanvasAgg(figure).draw()
    speed = figure.axes[2]
    low, high = speed.get_ylim()
    commanded = float(np.linalg.norm(trajectory.command[0, :3]))
    assert low < 0.0 < commanded < high
    assert speed.yaxis.get_major_formatter().get_offset() == ""  # no "+1.2566e-1" offset
    along = np.einsum("ij,ij->i", trajectory.achieved[:, :3], trajectory.command[:, :3])
    ripple = np.ptp(along / commanded)
    assert 0.0 < ripple < 1e-3 * (high - low)  # the measured ripple stays a flat line


def test_each_run_has_its_own_crossing_lines_and_zero_rates_are_not_drawn(runs):
    experiment, trajectories = runs["A"]
    figure = plots.comparison_figure(trajectories, experiment.command, title="A", n=experiment.n)
    s4_panel = figure.axes[3]
    for (name, trajectory), color in zip(trajectories.items(), COLORS, strict=False):
        verticals = [
            line
            for line in s4_panel.get_lines()
            if np.ptp(line.get_xdata()) == 0 and to_rgba(line.get_color()) == to_rgba(color)
        ]
        crossings = np.flatnonzero(np.diff(np.sign(trajectory.measures["s4"])))
        assert len(verticals) == len(crossings), name
    for line in figure.axes[0].get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        assert np.all(y[np.isfinite(y)] > plots.RATE_FLOOR)


def test_srsik_wrist_path_is_drawn_on_top_of_the_baselines(runs):
    experiment, trajectories = runs["B"]
    figure = plots.wrist_paths_figure(trajectories, experiment.command, title="B")
    overview = figure.axes[0]
    lines = {line.get_label(): line for line in overview.get_lines()}
    first, *others = trajectories
    assert all(lines[first].get_zorder() > lines[name].get_zorder() for name in others)
    assert lines[first].get_marker() == "o" and lines[first].get_markerfacecolor() == "none"


def test_following_figure_masks_zero_rates_and_wraps_its_labels():
    case = next(c for c in report_cases("corner") if c.at_boundary == "hold")
    run = case.follower().run(case.q0, case.duration, 4e-3)
    figure = plots.report_following_figure({"hold": run}, case.arm, title="hold")
    rates = np.asarray(figure.axes[4].get_lines()[0].get_ydata(), dtype=float)
    held = np.abs(run.qdot).max(axis=1) == 0.0
    assert held.any() and np.array_equal(np.isnan(rates), held)
    assert figure.axes[4].get_ylim()[0] > plots.FOLLOWING_RATE_FLOOR
    labels = [ax.get_ylabel() for ax in figure.axes]
    assert all(len(part) <= 24 for label in labels for part in label.split("\n"))
    assert sum("\n" in label for label in labels) >= 4  # the long ones are on two lines


def test_the_animation_is_large_enough_to_read(tmp_path, runs):
    experiment, trajectories = runs["A"]
    path = plots.animate(
        experiment.arm, trajectories, experiment.command, tmp_path / "a.gif", title="A", frames=3
    )
    with Image.open(path) as image:
        assert min(image.size) >= 560 and image.n_frames == 3


@pytest.mark.parametrize(
    ("text", "html"),
    [
        ("the commanded *line* (min)", "the commanded <em>line</em> (min)"),
        ("**Bold.** a *tangent* b", "<b>Bold.</b> a <em>tangent</em> b"),
        ("scale * command, x*y*z", "scale * command, x*y*z"),
        ("`a*b*` and `**`", "<code>a*b*</code> and <code>**</code>"),
        ("[the details page](details.md)", '<a href="details.html">the details page</a>'),
        ("[view](viewer/A_x.html) <b>", '<a href="viewer/A_x.html">view</a> &lt;b&gt;'),
    ],
)
def test_inline_markup_becomes_html(text, html):
    assert inline_html(text) == html


def test_the_viewer_hook_writes_a_page_per_experiment_that_plays_offline(tmp_path, runs):
    pytest.importorskip("viser", reason="the viewer pages need the view extra (viser)")
    experiment, trajectories = runs["A"]
    by_step = {(experiment.key, 0.01): trajectories}
    links = write_viewer_pages([experiment], by_step, 0.01, tmp_path)
    assert [page.parent.name for _, page in links] == ["viewer"]
    html = (tmp_path / links[0][1]).read_text()
    assert "<script" in html and 'src="http' not in html and 'href="http' not in html
    assert len(html) > 100_000  # the client and the recording are inside the one file


def test_the_viewer_hook_writes_nothing_without_the_viewer_extra(tmp_path, monkeypatch, runs):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "viser" else real(name, *a)
    )
    experiment, trajectories = runs["A"]
    by_step = {(experiment.key, 0.01): trajectories}
    assert write_viewer_pages([experiment], by_step, 0.01, tmp_path) == []
    assert not list(tmp_path.rglob("*.html"))
