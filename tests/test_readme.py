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
    assert len(SNIPPETS) >= 7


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
