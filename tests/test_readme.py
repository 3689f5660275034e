"""Every Python snippet of the README runs, in order, as a new user would paste them.

The snippets share one namespace (a later one may use the names an earlier one set), run in an
empty working directory with the project's ``tests`` folder beside them (the MJCF snippet reads
the Menagerie file from there), and the warnings they are documented to raise are expected.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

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


def test_every_snippet_runs(tmp_path, monkeypatch):
    pytest.importorskip("pybullet_data")
    pytest.importorskip("yourdfpy")
    pytest.importorskip("mujoco")
    (tmp_path / "tests").symlink_to(Path(__file__).parent)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for index, snippet in enumerate(SNIPPETS):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                exec(compile(snippet, f"README snippet {index + 1}", "exec"), namespace)
            except Exception as error:  # name the snippet in the failure
                raise AssertionError(f"README snippet {index + 1} fails:\n{snippet}") from error
        kinds = {type(w.message).__name__ for w in caught}
        expected = {"ReversalWarning"} if "ReversalWarning" in snippet else set()
        assert kinds == expected, (index + 1, [str(w.message) for w in caught])
