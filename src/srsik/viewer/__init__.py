"""Looking at arms and runs: figures of runs, maps and placements (matplotlib), loaded on first
use.

``import srsik`` loads neither this package nor matplotlib; ``from srsik.viewer import
following_figure`` does. The map and placement figures are loaded when first named
(``srsik.viewer.map_slice_figure``), with their modules.
"""

from __future__ import annotations

import importlib

from srsik.viewer.figures import following_figure

#: Public figure names loaded on first use, and the module of each.
_LAZY = {
    "map_projection_figure": "srsik.viewer.map_figures",
    "map_slice_figure": "srsik.viewer.map_figures",
    "placement_margins_figure": "srsik.viewer.placement_figures",
    "placement_score_figure": "srsik.viewer.placement_figures",
}

__all__ = [
    "following_figure",
    "map_projection_figure",
    "map_slice_figure",
    "placement_margins_figure",
    "placement_score_figure",
]


def __getattr__(name: str) -> object:
    """The figure ``name`` of :data:`_LAZY`, its module imported on first use."""
    if name not in _LAZY:
        raise AttributeError(f"module 'srsik.viewer' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
