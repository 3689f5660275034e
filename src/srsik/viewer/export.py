"""One self-contained HTML file that plays a run in a browser, with no Python and no network.

:func:`export_html` builds the run's scene (:class:`srsik.viewer.stage.RunStage`) in a viser
server bound to 127.0.0.1 on a free port, records every shown frame with viser's scene
serializer (``ViserServer.get_scene_serializer``: the messages and the time between them) and
writes ``StateSerializer.as_html()``: viser's own single-file client build with the recording
inlined as base64. The page plays, pauses and scrubs the recording with the client's timeline
bar; it loads nothing from anywhere. The server is stopped before the function returns.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from srsik._validation import check_integer, check_real
from srsik.exceptions import InvalidParameterError
from srsik.model.arm import SRSArm
from srsik.motion.following import FollowRun
from srsik.motion.simulation import Trajectory
from srsik.viewer.meshes import UrdfGeometry
from srsik.viewer.recording import as_timeline
from srsik.viewer.timeline import Timeline


def load_viser() -> Any:
    """The viser module, or an :class:`InvalidParameterError` saying how to install it."""
    try:
        import viser
    except ImportError:  # pragma: no cover - viser is in the dev extra
        raise InvalidParameterError(
            "viewer", "viser", "needs the optional dependency: pip install 'srsik[view]'"
        ) from None
    return viser


def start_server(host: str = "127.0.0.1", port: int = 0) -> Any:
    """A viser server on ``host``:``port`` (0: a free port), its banner kept off stdout."""
    viser = load_viser()
    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(host=host, port=port, verbose=False)


def stop_server(server: Any) -> None:
    """Stop a server of :func:`start_server` quietly."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()


def export_html(
    run: Timeline | Trajectory | FollowRun,
    path: str | Path,
    arm: SRSArm | None = None,
    *,
    commanded: ArrayLike | None = None,
    fps: float = 20.0,
    max_frames: int = 300,
    ghosts: bool = True,
    urdf: UrdfGeometry | None = None,
) -> Path:
    """Write ``run`` as one HTML file at ``path`` that plays it in real time; returns the path.

    Args:
        run: a :class:`Timeline` (e.g. :func:`srsik.viewer.load_run`), or a Trajectory or
            FollowRun with its ``arm`` and, optionally, its ``commanded`` TCP path ((M, 3), m,
            or the flange path a FollowRun followed: :meth:`Timeline.from_run`).
        fps: frames per second of run time (more frames, larger file).
        max_frames: at most this many frames (spread evenly over the run).
        ghosts: draw the fins of the other IK branches (a bool).
        urdf: draw the arm with the meshes of this :class:`srsik.viewer.UrdfGeometry` (checked
            against the arm; default: the Timeline's own, else capsules). The meshes are
            stored once, each link's pose once per frame.

    The file is viser's client (about 0.8 MB) plus the recording (a few hundred kB for a few
    hundred frames).
    """
    timeline = as_timeline(run, arm, commanded, urdf)
    path = page_path(path)
    if not isinstance(ghosts, bool):
        raise InvalidParameterError("ghosts", ghosts, "must be a bool")
    fps = check_real(fps, "fps", minimum=0.0, maximum=1000.0, unit=" 1/s")
    max_frames = check_integer(max_frames, "max_frames", 2, 100_000)
    duration = float(timeline.time[-1] - timeline.time[0])
    frames = timeline.frames(max(2, min(max_frames, int(duration * fps) + 1)))
    from srsik.viewer.stage import RunStage

    def record(server: Any) -> Any:
        stage = RunStage(server, timeline, ghosts=ghosts)
        stage.show(int(frames[0]))
        serializer = server.get_scene_serializer()
        for previous, index in zip(frames[:-1], frames[1:], strict=True):
            serializer.insert_sleep(float(timeline.time[index] - timeline.time[previous]))
            stage.show(int(index))
        return serializer

    return write_page(path, record)


def page_path(path: object) -> Path:
    """``path`` as the :class:`Path` of an HTML page to write, refused by name when it is not a
    str or Path, is a directory, or lies in a missing one."""
    if not isinstance(path, (str, Path)):
        raise InvalidParameterError("path", path, "must be a str or pathlib.Path")
    if Path(path).is_dir():
        raise InvalidParameterError("path", str(path), "is a directory, not a file to write")
    if not Path(path).parent.is_dir():
        raise InvalidParameterError("path", str(path), "lies in a missing directory")
    return Path(path)


def write_page(path: Path, record: Callable[[Any], Any]) -> Path:
    """Write one self-contained page at ``path``: ``record(server)`` draws into a loopback
    server of :func:`start_server` and returns its scene serializer, whose ``as_html()`` (viser's
    client with the recording inlined) is written; the server is stopped in any case."""
    server = start_server()
    try:
        html = record(server).as_html()
    finally:
        stop_server(server)
    path.write_text(html, encoding="utf-8")
    return path
