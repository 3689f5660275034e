"""Every Python snippet of the README runs, in order, as a new user would paste them.

The snippets share one namespace (a later one may use the names an earlier one set), run in an
empty working directory with the project's ``tests`` folder beside them (the MJCF snippet reads
the Menagerie file from there), and the warnings they are documented to raise are expected.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import run_snippets

README = Path(__file__).parents[1] / "README.md"
SNIPPETS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_the_readme_has_snippets():
    assert len(SNIPPETS) >= 1


def test_the_readme_is_short_and_points_at_pages_that_exist():
    text = README.read_text()
    assert len(text.split()) < 2000  # what a user needs in the first ten minutes
    for page in set(re.findall(r"docs/[\w/]+\.md", text)):
        assert (README.parent / page).is_file(), page
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (README.parent / image).is_file(), image
    for heading in (
        "## Teleoperation and servoing",
        "## Workspace maps and placement",
        "## See it in the browser",
    ):
        assert heading in text


def test_the_first_use_snippet_passes_the_elbow_boundary_on_the_line(tmp_path, monkeypatch):
    """The README's own-robot snippet: the run crosses S4 = 0 and its flange stays on the
    commanded line (forward kinematics of the integrated joints), as the comments say."""
    import numpy as np

    import srsik

    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(SNIPPETS[0], "README snippet 1", "exec"), namespace)
    run, twist = namespace["run"], namespace["twist"]
    assert run.completed and srsik.motion.metrics.crossing_times(run)
    position, _ = srsik.motion.metrics.twist_path_deviation(run, srsik.ConstantTwist(twist))
    assert position.max() < 1e-8
    s4 = np.array([np.sin(namespace["arm"].to_model(q)[3]) for q in run.q])
    assert s4.min() * s4.max() < 0.0 or np.abs(s4).min() < 1e-6


@pytest.fixture(scope="module")
def readme(tmp_path_factory) -> dict:
    """The namespace after every snippet ran, in order, in an empty folder (the warnings a
    snippet names and no others)."""
    pytest.importorskip("pybullet_data")
    pytest.importorskip("yourdfpy")
    pytest.importorskip("mujoco")
    folder = tmp_path_factory.mktemp("readme")
    (folder / "tests").symlink_to(Path(__file__).parent)
    namespace: dict = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)
        run_snippets(SNIPPETS, "README", namespace)
    namespace["folder"] = folder
    return namespace


def test_every_snippet_runs(readme):
    assert "placed" in readme  # the last snippet ran


def test_the_map_snippet_reaches_what_it_says_and_resumes_from_its_store(readme):
    """The map's poses from in-limit configurations would be reached; here: its shapes, some
    but not all poses reached, the best branch reached where there is one, and the store
    reopened gives the same map."""
    import numpy as np

    import srsik.maps

    posemap = readme["posemap"]
    assert posemap.reachable.shape == (len(posemap), 8) == posemap.widest.shape
    assert 0.0 < posemap.reachable.any(axis=1).mean() < 1.0
    best = posemap.best_branch
    rows = np.flatnonzero(best >= 0)
    assert (
        posemap.reachable[rows, best[rows]].all() and (best[~posemap.reachable.any(1)] == -1).all()
    )
    again = srsik.maps.open(readme["folder"] / "iiwa14-map.zarr")
    assert np.array_equal(again.widest, posemap.widest, equal_nan=True)


def test_the_placement_snippet_runs_the_whole_line_from_the_chosen_base(readme):
    """Forward kinematics of the placement's joints, through its base, is the task line, and
    every joint is inside its limits."""
    import numpy as np

    arm, placed = readme["arm"], readme["placed"]
    line = readme["StraightPath"](readme["start"], readme["end"])
    s = np.linspace(line.s_start, line.s_end, len(placed.margins.q))
    reached = placed.base @ arm.fk_batch(placed.margins.q)
    assert np.allclose(reached, [line.pose(value) for value in s], atol=1e-9)
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    assert np.all((lower <= placed.margins.q) & (placed.margins.q <= upper))
