"""Every Python snippet of the docs pages that show how to use srsik runs, page by page, in
order, as a reader would paste them (the same rules as ``tests/test_readme.py``: one namespace
per page, an empty working directory with the project's ``tests`` folder beside it, and only
the warnings a snippet names)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import run_snippets

DOCS = Path(__file__).parents[1] / "docs"
#: The pages whose snippets are a user's guide (derivation.md's are derivations, not usage).
PAGES = (
    "guide.md",
    "real_arms.md",
    "following.md",
    "start_configurations.md",
    "performance.md",
    "servo.md",
    "viewer.md",
)


def snippets(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(), flags=re.DOTALL)


def test_every_page_has_snippets_and_their_images_exist():
    for page in PAGES:
        assert snippets(page), page
        for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (DOCS / page).read_text()):
            assert (DOCS / image).is_file(), (page, image)


@pytest.mark.parametrize("page", PAGES)
def test_every_snippet_of_the_page_runs(page, tmp_path, monkeypatch):
    text = "".join(snippets(page))
    for module in ("pybullet_data", "yourdfpy", "mujoco"):
        if module in text or (module != "pybullet_data" and "from_urdf" in text):
            pytest.importorskip(module)
    (tmp_path / "tests").symlink_to(Path(__file__).parent)
    monkeypatch.chdir(tmp_path)
    run_snippets(snippets(page), page, {})
