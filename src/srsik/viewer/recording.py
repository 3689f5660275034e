"""A run as a file, ``RUN.npz``, the input of ``srsik view``.

:func:`save_run` writes a NumPy ``.npz`` archive (``numpy.savez_compressed``, no pickles):

=============  ========  ===============================================================
entry          shape     content
=============  ========  ===============================================================
``format``     ()        the string ``"srsik-run/1"``
``arm``        ()        JSON of the :class:`srsik.SRSArm` fields (lengths in m, angles
                         in rad, limits with ``Infinity`` for none, base, tip and tool)
``label``      ()        the run's title
``time``       (N,)      s, increasing
``q``          (N, 7)    robot joint angles, rad
``qdot``       (N, 7)    joint rates, rad/s
``scale``      (N,)      the scale b the solver applied
``commanded``  (M, 3)    TCP positions of the commanded path, world, m (M may be 0)
``urdf``       ()        optional: JSON ``{"path", "base_link", "tip_link"}`` of the
                         :class:`~srsik.viewer.UrdfGeometry` that draws the arm; the path
                         relative to the run file's folder where it lies below it
=============  ========  ===============================================================

:func:`load_run` loads the meshes of a recorded ``urdf`` again (a relative path from the run
file's folder); where that fails (the file moved, unreadable, not the run's arm) it warns
(:class:`MissingMeshesWarning`) and the viewer draws capsules.

:func:`load_run` also reads the trajectory files of :meth:`srsik.Trajectory.save` (those of
``srsik reproduce``, ``report/trajectories/*.npz``), given the arm that made them: they keep
no arm, and the recorded wrist centres must be the arm's at the recorded joint angles.

Everything else the viewer shows (TCP trail, S4, arm angle, sigma_min, rate ratios, the other
IK branches) is computed again from these, so the file stays small and cannot disagree with
the arm.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from srsik.exceptions import InvalidParameterError, SrsikError, TrajectoryFileError
from srsik.model.arm import SRSArm, check_arm
from srsik.motion.following import FollowRun
from srsik.motion.simulation import Trajectory
from srsik.viewer.meshes import MissingMeshesWarning, UrdfGeometry
from srsik.viewer.timeline import Timeline

#: The value of the ``format`` entry this version writes and reads.
FORMAT = "srsik-run/1"
_ENTRIES = ("format", "arm", "label", "time", "q", "qdot", "scale", "commanded")


def urdf_to_json(urdf: UrdfGeometry, folder: Path) -> str:
    """The source of ``urdf`` as JSON, its path relative to ``folder`` where it lies below."""
    try:
        path = str(urdf.path.relative_to(folder.resolve()))
    except ValueError:
        path = str(urdf.path)
    return json.dumps({"path": path, "base_link": urdf.base_link, "tip_link": urdf.tip_link})


def urdf_from_json(text: str, folder: Path, arm: SRSArm) -> UrdfGeometry | None:
    """The geometry of :func:`urdf_to_json` for ``arm``, a relative path taken from
    ``folder``; None, with a :class:`MissingMeshesWarning`, where it cannot be had."""
    try:
        fields = json.loads(text)
        path = folder / str(fields["path"])
        geometry = UrdfGeometry(path, fields["base_link"], fields["tip_link"])
        geometry.check_arm(arm)
    except (SrsikError, ValueError, KeyError, TypeError) as error:
        warnings.warn(
            MissingMeshesWarning(
                f"the run's URDF meshes are not drawn (capsules instead): {error}"
            ),
            stacklevel=3,
        )
        return None
    return geometry


def arm_to_json(arm: SRSArm) -> str:
    """The fields of ``arm`` as a JSON object (``Infinity`` for unbounded limits)."""
    fields = {f.name: getattr(arm, f.name) for f in dataclasses.fields(arm) if f.init}
    return json.dumps(fields)


def arm_from_json(text: str) -> SRSArm:
    """The :class:`SRSArm` of :func:`arm_to_json`."""
    fields = json.loads(text)
    for key in ("base_pose", "tip_rotation", "tool_pose", "position_limits"):
        if fields.get(key) is not None:
            fields[key] = tuple(tuple(row) for row in fields[key])
    for key in ("joint_signs", "joint_offsets", "velocity_limits"):
        if fields.get(key) is not None:
            fields[key] = tuple(fields[key])
    return SRSArm(**fields)


def as_timeline(
    run: Timeline | Trajectory | FollowRun,
    arm: SRSArm | None = None,
    commanded: ArrayLike | None = None,
    urdf: UrdfGeometry | None = None,
) -> Timeline:
    """``run`` as a :class:`Timeline`: itself (then ``arm`` and ``commanded`` are refused: a
    Timeline has both), or a Trajectory / FollowRun of ``arm`` (needed then: neither keeps its
    arm) with the ``commanded`` path ((M, 3), m) if given; drawn with the meshes of ``urdf``
    if given (:class:`UrdfGeometry`, checked against the arm)."""
    if isinstance(run, Timeline):
        for name, value in (("arm", arm), ("commanded", commanded)):
            if value is not None:
                raise InvalidParameterError(
                    name, type(value).__name__, "must be None for a Timeline (it has its own)"
                )
        return run if urdf is None else dataclasses.replace(run, urdf=urdf)
    if arm is None:
        raise InvalidParameterError(
            "arm", None, f"is needed with a {type(run).__name__} (it does not keep its arm)"
        )
    timeline = Timeline.from_run(run, arm, commanded)
    return timeline if urdf is None else dataclasses.replace(timeline, urdf=urdf)


def save_run(
    path: str | Path,
    run: Timeline | Trajectory | FollowRun,
    arm: SRSArm | None = None,
    *,
    commanded: ArrayLike | None = None,
    urdf: UrdfGeometry | None = None,
) -> Path:
    """Write ``run`` (a :class:`Timeline`, or a Trajectory / FollowRun with its ``arm``) as
    ``RUN.npz`` (module docstring); returns the path written (``.npz`` added if missing).
    ``urdf`` (or the Timeline's own) is recorded by its path, base and tip link."""
    if not isinstance(path, (str, Path)):
        raise InvalidParameterError("path", path, "must be a str or pathlib.Path")
    timeline = as_timeline(run, arm, commanded, urdf)
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(path.suffix + ".npz")
    extra: dict[str, Any] = {}
    if timeline.urdf is not None:
        extra["urdf"] = np.array(urdf_to_json(timeline.urdf, path.parent))
    np.savez_compressed(
        path,
        **extra,
        format=np.array(FORMAT),
        arm=np.array(arm_to_json(timeline.arm)),
        label=np.array(timeline.label),
        time=timeline.time,
        q=timeline.q,
        qdot=timeline.qdot,
        scale=timeline.scale,
        commanded=timeline.commanded,
    )
    return path


def load_run(path: str | Path, arm: SRSArm | None = None) -> Timeline:
    """Read a run file written by :func:`save_run`, or, with the ``arm`` that made it, a
    trajectory file of :meth:`srsik.Trajectory.save` (``srsik reproduce`` writes them).

    Raises:
        InvalidParameterError: ``path`` is not a str or Path, or the file is not a run file
            (not an ``.npz`` archive, another format, entries missing or inconsistent); a
            trajectory file without ``arm``, or one ``arm`` did not make; an ``arm`` other
            than a run file's own.
        OSError: the file cannot be read.
    """
    if not isinstance(path, (str, Path)):
        raise InvalidParameterError("path", path, "must be a str or pathlib.Path")
    with Path(path).open("rb") as handle:
        try:
            data = np.load(handle, allow_pickle=False)
        except (ValueError, EOFError, OSError, zipfile.BadZipFile):
            raise _not_a_run(path, "not an .npz archive") from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise _not_a_run(path, "a single .npy array, not an .npz archive")
        with data:
            if "format" not in data.files and "meta" in data.files:
                is_trajectory = True
            else:
                is_trajectory = False
                missing = [name for name in _ENTRIES if name not in data.files]
                if missing:
                    raise _not_a_run(path, f"missing {missing}")
                if str(data["format"][()]) != FORMAT:
                    raise _not_a_run(path, f"format {str(data['format'][()])!r}, not {FORMAT!r}")
                entries = {name: data[name] for name in _ENTRIES}
                urdf = str(data["urdf"][()]) if "urdf" in data.files else None
    if is_trajectory:
        return _trajectory_timeline(path, arm)
    timeline = _timeline(path, entries)
    if arm is not None and arm != timeline.arm:
        raise InvalidParameterError(
            "arm", arm.name, f"is not the arm of the run file {path} ({timeline.arm.name})"
        )
    if urdf is None:
        return timeline
    geometry = urdf_from_json(urdf, Path(path).parent, timeline.arm)
    return timeline if geometry is None else dataclasses.replace(timeline, urdf=geometry)


def _trajectory_timeline(path: str | Path, arm: SRSArm | None) -> Timeline:
    """The timeline of a :meth:`Trajectory.save` file made by ``arm``."""
    if arm is None:
        raise InvalidParameterError(
            "arm",
            None,
            f"is needed for {path}: a trajectory file (Trajectory.save, as srsik reproduce "
            "writes) keeps no arm; pass the arm that made it (srsik view FILE --arm PRESET), "
            "or write a run file with srsik.viewer.save_run(path, trajectory, arm)",
        )
    check_arm(arm)
    try:
        trajectory = Trajectory.load(path)
    except TrajectoryFileError as error:
        raise _not_a_run(path, str(error)) from None
    if trajectory.q.ndim != 2 or trajectory.q.shape[1] != 7:
        raise _not_a_run(path, f"joint angles of shape {trajectory.q.shape}, not (N, 7)")
    finite = np.all(np.isfinite(trajectory.q), axis=1)
    wrist = arm.wrist_center_batch(trajectory.q[finite])
    gap = np.abs(wrist - trajectory.wrist_center[finite]).max(initial=0.0)
    if not gap <= 1e-6:
        raise InvalidParameterError(
            "arm",
            arm.name,
            f"did not make {path}: its wrist centres are up to {gap:.3g} m from the recorded ones",
        )
    try:
        return Timeline.from_run(trajectory, arm)
    except SrsikError as error:
        raise _not_a_run(path, f"unreadable ({error})") from None


def _timeline(path: str | Path, entries: dict[str, Any]) -> Timeline:
    try:
        return Timeline(
            arm=arm_from_json(str(entries["arm"][()])),
            time=entries["time"],
            q=entries["q"],
            qdot=entries["qdot"],
            scale=entries["scale"],
            commanded=entries["commanded"],
            label=str(entries["label"][()]),
        )
    except (SrsikError, ValueError, TypeError) as error:
        raise _not_a_run(path, f"unreadable ({error})") from None


def _not_a_run(path: str | Path, reason: str) -> InvalidParameterError:
    return InvalidParameterError(
        "path", str(path), f"is not a run file written by srsik.viewer.save_run: {reason}"
    )
