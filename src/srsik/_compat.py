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
from types import ModuleType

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


def moved(old: str, stacklevel: int) -> ModuleType:
    """The module that ``old`` became, with a DeprecationWarning naming its new path."""
    new = MOVED[old]
    warnings.warn(
        f"{old} moved to {new}; the old path is an alias that goes in the next release",
        DeprecationWarning,
        stacklevel=stacklevel,
    )
    return importlib.import_module(new)


class _AliasFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old path and loads it as the already moved module."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return moved(spec.name, stacklevel=2)

    def exec_module(self, module: ModuleType) -> None:
        """The moved module is already executed."""


def install() -> None:
    """Put the alias finder first on ``sys.meta_path`` (once): before the path finder, which
    would load a second copy of a moved submodule under its old name."""
    if not any(isinstance(finder, _AliasFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())
