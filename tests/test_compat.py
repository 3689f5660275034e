"""The old flat module paths still work for one release, as deprecated aliases of the moved
modules (the same module object, so state and isinstance checks agree)."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import srsik
from srsik import _compat


@pytest.mark.parametrize("old", sorted(_compat.MOVED))
def test_an_old_module_path_imports_the_moved_module_with_a_warning(old: str) -> None:
    code = (
        "import importlib, warnings\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        f"    old = importlib.import_module({old!r})\n"
        f"new = importlib.import_module({_compat.MOVED[old]!r})\n"
        "print(old is new, [str(w.message) for w in caught if w.category is DeprecationWarning])\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    same, _, messages = result.stdout.partition(" ")
    assert same == "True"
    assert f"{old} moved to {_compat.MOVED[old]}" in messages


def test_an_old_module_attribute_warns_and_is_the_moved_module() -> None:
    with pytest.warns(DeprecationWarning, match="srsik.metrics moved to srsik.motion.metrics"):
        module = srsik.metrics
    assert module is importlib.import_module("srsik.motion.metrics")


def test_an_unknown_attribute_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        srsik.nonexistent  # noqa: B018


def test_every_new_path_exists() -> None:
    for new in _compat.MOVED.values():
        assert importlib.util.find_spec(new) is not None, new
