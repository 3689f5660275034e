"""Looking at arms and runs: figures of runs (matplotlib) and the browser viewer (viser).

``import srsik`` loads neither this package, matplotlib nor viser; ``from srsik.viewer import
following_figure`` loads matplotlib, and viser is imported only when a viewer server starts
(:func:`export_html`, :class:`LiveViewer`). ``save_run`` / ``load_run`` need neither.
"""

from srsik.viewer.drive import Drive, SolverStep, StepFunction, pose_twist, servo_step
from srsik.viewer.export import export_html
from srsik.viewer.figures import following_figure
from srsik.viewer.live import ExposedServerWarning, LiveViewer
from srsik.viewer.recording import FORMAT, load_run, save_run
from srsik.viewer.scene import Capsule, arm_capsules, arm_points, capsule_mesh
from srsik.viewer.timeline import Timeline

__all__ = [
    "FORMAT",
    "Capsule",
    "Drive",
    "ExposedServerWarning",
    "LiveViewer",
    "SolverStep",
    "StepFunction",
    "Timeline",
    "arm_capsules",
    "arm_points",
    "capsule_mesh",
    "export_html",
    "following_figure",
    "load_run",
    "pose_twist",
    "save_run",
    "servo_step",
]
