"""Old module paths of the flat layout, kept as aliases of their new homes for one release.

``import srsik.arm`` (or ``srsik.boundary`` as an attribute) still works and returns the moved
module itself, with a :class:`DeprecationWarning` naming the new path. Nothing in srsik uses an
old path.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from types import FrameType, ModuleType

#: old module path -> new module path
MOVED = {
    "srsik.arm": "srsik.model.arm",
    "srsik.state": "srsik.model.state",
    "srsik.rotations": "srsik.model.rotations",
    "srsik.urdf": "srsik.model.urdf",
    "srsik.mjcf": "srsik.model.mjcf",
    "srsik.linalg": "srsik.method.linalg",
    "srsik.decomposition": "srsik.method.decomposition",
    "srsik.scaling": "srsik.method.scaling",
    "srsik.limits": "srsik.method.limits",
    "srsik.singularity": "srsik.method.singularity",
    "srsik.compiled": "srsik._kernels",
    "srsik.compiled.kernels": "srsik._kernels.kernels",
    "srsik.compiled.layout": "srsik._kernels.layout",
    "srsik.compiled.results": "srsik._kernels.results",
    "srsik.flange_paths": "srsik.paths.flange",
    "srsik.boundary": "srsik.paths.boundary",
    "srsik.simulation": "srsik.motion.simulation",
    "srsik.following": "srsik.motion.following",
    "srsik.metrics": "srsik.motion.metrics",
    "srsik.selfcheck": "srsik.solvers.selfcheck",
    "srsik.experiments": "srsik.reproduce.experiments",
    "srsik.following_cases": "srsik.reproduce.cases",
    "srsik.plots": "srsik.reproduce.plots",
    "srsik.report": "srsik.reproduce.report",
}


def new_path(old: str) -> str | None:
    """Where the old module path ``old`` lives now: its own entry of :data:`MOVED`, or, for a
    submodule of a moved package (``srsik.report.document``), the same submodule of the new
    package; None if ``old`` is not an old path."""
    if old in MOVED:
        return MOVED[old]
    for prefix in sorted(MOVED, key=len, reverse=True):
        if old.startswith(prefix + "."):
            return MOVED[prefix] + old[len(prefix) :]
    return None


def _caller_level() -> int:
    """The ``stacklevel`` of the first frame outside this module, srsik's ``__getattr__`` and
    the import machinery: the user's line that named the old path."""
    frame: FrameType | None = sys._getframe(1)
    level = 1
    while frame is not None:
        name = frame.f_code.co_filename
        if name not in _INTERNAL and not name.startswith("<frozen"):
            return level
        frame = frame.f_back
        # warnings.warn itself skips the import machinery's frames when it counts the level.
        if frame is not None and not _import_machinery(frame.f_code.co_filename):
            level += 1
    return level


def _import_machinery(filename: str) -> bool:
    """The frames ``warnings.warn`` skips (CPython's warnings._is_internal_frame)."""
    return "importlib" in filename and "_bootstrap" in filename


def moved(old: str) -> ModuleType:
    """The module that ``old`` became, with a DeprecationWarning at the user's line naming its
    new path."""
    new = new_path(old)
    if new is None:
        raise ModuleNotFoundError(f"No module named {old!r}", name=old)
    warnings.warn(
        f"{old} moved to {new}; the old path is an alias that goes in the next release",
        DeprecationWarning,
        stacklevel=_caller_level(),
    )
    return importlib.import_module(new)


class _AliasFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old path and loads it as the already moved module."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        new = new_path(fullname)
        if new is None or importlib.util.find_spec(new) is None:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return moved(spec.name)

    def exec_module(self, module: ModuleType) -> None:
        """The moved module is already executed."""


#: Files whose frames the warning skips: this module and the package's ``__init__``.
_INTERNAL = {__file__, __file__.replace("_compat.py", "__init__.py")}


def install() -> None:
    """Put the alias finder first on ``sys.meta_path`` (once): before the path finder, which
    would load a second copy of a moved submodule under its old name."""
    if not any(isinstance(finder, _AliasFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())
