"""The old flat module paths still work for one release, as deprecated aliases of the moved
modules (the same module object, so state and isinstance checks agree)."""

from __future__ import annotations

import importlib
import subprocess
import sys
import warnings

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


def test_the_warning_is_shown_by_default_at_the_users_line(tmp_path) -> None:
    # Python shows a DeprecationWarning by default only when it is attributed to __main__:
    # the warning must name the user's file and line, not the alias machinery.
    script = tmp_path / "user.py"
    script.write_text(
        "import srsik.arm\n"
        "from srsik.boundary import find_boundary_contacts\n"
        "import srsik\n"
        "srsik.metrics\n"
    )
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    for line, old in ((1, "srsik.arm"), (2, "srsik.boundary"), (4, "srsik.metrics")):
        assert f"{script}:{line}: DeprecationWarning: {old} moved to" in result.stderr


def test_a_submodule_of_a_moved_package_is_the_moved_submodule() -> None:
    code = (
        "import warnings\n"
        "warnings.simplefilter('ignore')\n"
        "import srsik.report.document as old\n"
        "import srsik.reproduce.report.document as new\n"
        "import srsik.reproduce.report as package\n"
        "print(old is new, package.document is new)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "True"]


def test_the_old_urdf_module_still_offers_not_srs_error() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module("srsik.urdf")
    assert old.NotSRSError is srsik.exceptions.NotSRSError
