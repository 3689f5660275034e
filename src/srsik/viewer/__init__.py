"""Looking at arms and runs: the browser viewer (viser) and figures of runs, maps and
placements (matplotlib).

``import srsik`` loads neither this package, matplotlib nor viser; ``from srsik.viewer import
following_figure`` loads matplotlib, and viser is imported only when a viewer server starts
(:func:`export_html`, :class:`LiveViewer`). ``save_run`` / ``load_run`` need neither. The map
and placement figures and the map in the browser viewer (``map_scene``, ``export_map_html``)
are loaded when first named (``srsik.viewer.map_slice_figure``), with their modules.
"""

from __future__ import annotations

import importlib

from srsik.viewer.drive import (
    Drive,
    SolverStep,
    StepFunction,
    pose_twist,
    servo_drive,
    servo_step,
)
from srsik.viewer.export import export_html
from srsik.viewer.figures import following_figure
from srsik.viewer.live import ExposedServerWarning, LiveViewer
from srsik.viewer.meshes import MAX_TRIANGLES, MissingMeshesWarning, UrdfGeometry
from srsik.viewer.recording import FORMAT, load_run, save_run
from srsik.viewer.scene import Capsule, arm_capsules, arm_points, capsule_mesh
from srsik.viewer.timeline import Timeline

#: Public figure names loaded on first use, and the module of each.
_LAZY = {
    "export_map_html": "srsik.viewer.map_view",
    "map_projection_figure": "srsik.viewer.map_figures",
    "map_scene": "srsik.viewer.map_view",
    "map_slice_figure": "srsik.viewer.map_figures",
    "placement_margins_figure": "srsik.viewer.placement_figures",
    "placement_score_figure": "srsik.viewer.placement_figures",
}

__all__ = [
    "Capsule",
    "Drive",
    "ExposedServerWarning",
    "FORMAT",
    "LiveViewer",
    "SolverStep",
    "StepFunction",
    "Timeline",
    "arm_capsules",
    "arm_points",
    "capsule_mesh",
    "export_html",
    "export_map_html",
    "following_figure",
    "load_run",
    "map_projection_figure",
    "map_scene",
    "map_slice_figure",
    "placement_margins_figure",
    "placement_score_figure",
    "pose_twist",
    "save_run",
    "servo_drive",
    "servo_step",
    "MAX_TRIANGLES",
    "MissingMeshesWarning",
    "UrdfGeometry",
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
