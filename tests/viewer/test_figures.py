"""Figures of runs: what they show is the run's own data, with or without the contacts."""

from __future__ import annotations

import numpy as np
import pytest

import srsik
from srsik.viewer import following_figure


@pytest.fixture(scope="module")
def follower_and_run():
    arm = srsik.SRSArm.paper()
    q0 = np.array([0.3, 0.8, 0.1, 1.2, 0.2, 0.6, 0.1])
    start = arm.fk(q0)
    end = start.copy()
    end[:3, 3] += [0.05, 0.0, 0.02]
    follower = srsik.PathFollower(
        srsik.SingularityConsistentSolver(arm, backend="numpy"), srsik.StraightPath(start, end), 0.2
    )
    return arm, follower, follower.run(q0, 0.2, dt=0.01, progress=False)


def test_the_following_figure_plots_the_run(follower_and_run):
    arm, follower, run = follower_and_run
    figure = following_figure({"run": run}, arm, {"run": follower.contacts}, title="a line")
    axes = figure.axes
    assert len(axes) == 6 and figure.get_suptitle() == "a line"
    s_line = axes[0].get_lines()[0]
    assert np.array_equal(s_line.get_xdata(), run.time)
    assert np.array_equal(s_line.get_ydata(), run.s)
    distance = axes[5].get_lines()[0].get_ydata()
    expected = np.linalg.norm(arm.wrist_center_batch(run.q) - arm.shoulder, axis=1)
    assert np.allclose(distance, expected, rtol=0, atol=1e-15)
    # Both boundaries dashed on the distance axes.
    levels = {float(line.get_ydata()[0]) for line in axes[5].get_lines()[1:]}
    assert levels == {arm.outer_reach, arm.inner_reach}


def test_the_contacts_are_optional_and_checked(follower_and_run, tmp_path):
    arm, follower, run = follower_and_run
    path = tmp_path / "run.png"
    following_figure({"run": run}, arm).savefig(path)
    assert path.stat().st_size > 1000
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="contacts"):
        following_figure({"run": run}, arm, follower.contacts)


BAD = {
    "a list of runs": (lambda arm, run: ([run], arm, None), "runs"),
    "no runs": (lambda arm, run: ({}, arm, None), "runs"),
    "a run that is a string": (lambda arm, run: ({"a": "x"}, arm, None), "runs"),
    "a name that is a number": (lambda arm, run: ({1: run}, arm, None), "runs"),
    "no arm": (lambda arm, run: ({"a": run}, None, None), "arm"),
    "an arm by name": (lambda arm, run: ({"a": run}, "paper", None), "arm"),
    "contacts of numbers": (lambda arm, run: ({"a": run}, arm, {"a": [1.0]}), "contacts"),
    "contacts of None": (lambda arm, run: ({"a": run}, arm, {"a": None}), "contacts"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_arguments_are_refused_by_name(follower_and_run, case):
    arm, _, run = follower_and_run
    build, name = BAD[case]
    with pytest.raises(srsik.exceptions.InvalidParameterError, match=name):
        following_figure(*build(arm, run))


def test_more_runs_than_colours_are_all_drawn(follower_and_run):
    arm, _, run = follower_and_run
    figure = following_figure({f"run {k}": run for k in range(9)}, arm)
    assert len(figure.axes[0].get_lines()) == 9
