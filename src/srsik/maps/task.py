"""A task as the arm sees it: a flange path sampled, or a set of TCP poses, as (N, 4, 4).

The poses are in the task frame (the frame the candidate base poses are given in) and are what
:meth:`srsik.SRSArm.fk` returns once the base is applied: the TCP with a tool, the flange
without. A path from :mod:`srsik.paths.flange` gives its flange poses; with a tool on the arm
they are taken as TCP poses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import check_integer
from srsik.exceptions import InvalidParameterError
from srsik.paths.flange import FlangePath, check_flange_path
from srsik.position_ik.batch import as_poses

#: Samples taken along a path when none are given.
DEFAULT_SAMPLES = 50
#: The most samples a task may have.
MAX_SAMPLES = 100_000


def task_poses(task: FlangePath | ArrayLike, samples: int = DEFAULT_SAMPLES) -> np.ndarray:
    """The task's poses (N, 4, 4), task frame, m.

    Args:
        task: a flange path (anything with ``pose(s)``, ``tangent(s)``, ``s_start`` and
            ``s_end``), sampled at ``samples`` equally spaced s from ``s_start`` to ``s_end``
            inclusive, or poses (N, 4, 4) (rigid transforms, 1 <= N <= MAX_SAMPLES), used as
            they are.
        samples: the number of path samples, 2 to MAX_SAMPLES (ignored for poses).

    Raises:
        InvalidParameterError: ``task`` neither a path nor an array, or ``samples`` out of range.
        InvalidInputError: a bad pose (the first bad row named, ``task[k]``).
    """
    if hasattr(task, "pose"):
        check_flange_path(task, "task")
        count = check_integer(samples, "samples", 2, MAX_SAMPLES)
        s = np.linspace(float(task.s_start), float(task.s_end), count)  # type: ignore[union-attr]
        return as_poses(np.array([task.pose(float(value)) for value in s]), "task")
    if isinstance(task, (str, bytes, dict)) or task is None:
        raise InvalidParameterError("task", task, "must be a flange path or poses (N, 4, 4)")
    poses = as_poses(task, "task")
    if not 1 <= len(poses) <= MAX_SAMPLES:
        raise InvalidParameterError("task", f"{len(poses)} poses", f"needs 1 to {MAX_SAMPLES}")
    return poses
