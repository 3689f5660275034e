"""The live viewer: a viser server that plays a run and, on request, drives the arm.

:class:`LiveViewer` serves the scene of :class:`srsik.viewer.stage.RunStage` with a GUI:
play / pause, a time slider (scrub), the playback speed, the other IK branches' fins on or
off, the readouts, uPlot plots of S4, the scale b, the arm angle (gaps where it is undefined)
and sigma_min over the run, and one bar per joint of its rate against its limit. With
``drive`` it adds a draggable TCP gizmo and an arm-angle slider that move the arm live
through a :class:`srsik.viewer.drive.Drive` (off unless asked for; it only draws): each tick
runs as many of the drive's control periods as the wall time passed (at most
:data:`MAX_DRIVE_LAG` seconds of them), so a 1 ms servo moves in real time.

It serves on 127.0.0.1; another ``host`` is refused unless ``allow_remote`` is set, and then
warns (:class:`ExposedServerWarning`): the viewer is meant to run next to a robot.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
import warnings
from typing import Any

import numpy as np

from srsik.exceptions import InvalidParameterError
from srsik.model.arm import SRSArm
from srsik.viewer.drive import Drive
from srsik.viewer.export import start_server, stop_server
from srsik.viewer.meshes import UrdfGeometry
from srsik.viewer.scene import matrix_from_wxyz, wxyz_from_matrix
from srsik.viewer.stage import RunStage, rate_text
from srsik.viewer.timeline import Timeline, arm_angle_or_nan

LOOPBACK = ("127.0.0.1", "localhost", "::1")
#: The plot colours of joints 1..7.
JOINT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
#: The most drive time one tick catches up on, s (a slower tick drops the rest).
MAX_DRIVE_LAG = 0.1


class ExposedServerWarning(UserWarning):
    """The viewer serves on an interface other than the loopback one."""


def check_host(host: str, allow_remote: bool) -> str:
    """``host`` if it is a loopback address, or if ``allow_remote`` (then with a warning)."""
    if not isinstance(host, str) or not host:
        raise InvalidParameterError("host", host, "must be a non-empty str")
    if host not in LOOPBACK:
        if not allow_remote:
            raise InvalidParameterError(
                "host",
                host,
                "is not a loopback address; pass allow_remote=True (--host) to serve it",
            )
        warnings.warn(
            f"the viewer serves on {host}: anyone who reaches this machine can watch it"
            " (and, with --drive, move the drawn arm)",
            ExposedServerWarning,
            stacklevel=2,
        )
    return host


def _plot_data(timeline: Timeline) -> dict[str, np.ndarray]:
    """The plotted readouts; NaN (a gap in uPlot) where the arm angle is undefined."""
    return {
        "S4": timeline.s4,
        "scale b": timeline.scale,
        "arm angle (deg)": np.degrees(timeline.arm_angle),
        "sigma_min": timeline.sigma_min,
    }


def _y_range(values: np.ndarray) -> dict[str, Any]:
    """A uPlot y scale over the finite ``values`` with 10 % margins (a flat line gets +-1)."""
    finite = values[np.isfinite(values)]
    low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    margin = 0.1 * (high - low) if high > low else 1.0
    return {"auto": False, "range": [low - margin, high + margin]}


class LiveViewer:
    """A run (``timeline``) in a live viser server; :meth:`tick` advances it once,
    :meth:`run` ticks until interrupted, :meth:`close` stops the server. ``urdf``: draw the
    arm with the meshes of this :class:`srsik.viewer.UrdfGeometry` (default: the timeline's)."""

    def __init__(
        self,
        timeline: Timeline,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        drive: Drive | None = None,
        allow_remote: bool = False,
        urdf: UrdfGeometry | None = None,
    ) -> None:
        check_host(host, allow_remote)
        if not isinstance(timeline, Timeline):
            raise InvalidParameterError("timeline", type(timeline).__name__, "must be a Timeline")
        if urdf is not None:  # checked against the arm by the Timeline
            timeline = dataclasses.replace(timeline, urdf=urdf)
        self.timeline, self.drive = timeline, drive
        self.server = start_server(host, port)
        self.lock = threading.RLock()
        self.stage = RunStage(self.server, timeline)
        self.index, self.clock = 0, float(timeline.time[0])
        self.q = timeline.q[0].copy()
        self._owed = 0.0  # drive time not yet stepped, s
        self._add_playback()
        self._add_readouts()
        self.gizmo: Any = None
        if drive is not None:
            self._add_drive(drive)
        self._show(0)

    @property
    def port(self) -> int:
        """The port the server is bound to."""
        return int(self.server.get_port())

    def _add_playback(self) -> None:
        gui, time_ = self.server.gui, self.timeline.time
        with gui.add_folder("Timeline"):
            self.playing = gui.add_checkbox("play", initial_value=False)
            step = float(np.min(np.diff(time_))) if len(time_) > 1 else 1.0
            self.slider = gui.add_slider(
                "time (s)",
                float(time_[0]),
                float(max(time_[-1], time_[0] + step)),
                step,
                float(time_[0]),
            )
            self.speed = gui.add_slider("speed", 0.1, 4.0, 0.1, 1.0)
            self.show_ghosts = gui.add_checkbox("fins of the other IK branches", True)

        @self.slider.on_update
        def _(_: Any) -> None:
            if not self.playing.value:
                with self.lock:
                    self.clock = float(self.slider.value)

    def _add_readouts(self) -> None:
        gui, timeline = self.server.gui, self.timeline
        with gui.add_folder("Readouts"):
            self.text = gui.add_markdown("")
            self.plots: dict[str, Any] = {}
            for name, values in _plot_data(timeline).items():
                self.plots[name] = gui.add_uplot(
                    (timeline.time, values),
                    ({"label": "t (s)"}, {"label": name, "stroke": "#e0701f", "width": 2}),
                    title=name,
                    scales={"x": {"time": False}, "y": _y_range(values)},
                    axes=({}, {"size": 56}),
                    aspect=1.6,
                )
        with gui.add_folder("Joint rate / limit"):
            self.bars = [gui.add_progress_bar(0.0, color="orange") for _ in range(7)]
            ratio = timeline.rate_ratio
            gui.add_uplot(
                (timeline.time, *ratio.T),
                (
                    {"label": "t (s)"},
                    *(
                        {"label": f"joint {k + 1}", "stroke": color, "width": 1.5}
                        for k, color in enumerate(JOINT_COLORS)
                    ),
                ),
                title="|qdot| / limit (none: no limit)",
                scales={"x": {"time": False}, "y": _y_range(ratio)},
                axes=({}, {"size": 56}),
                aspect=1.4,
            )

    def _add_drive(self, drive: Drive) -> None:
        gui = self.server.gui
        pose = self.timeline.arm.fk(self.q)
        self.gizmo = self.server.scene.add_transform_controls(
            "/srsik/drive/target",
            scale=0.2 * self.timeline.arm.outer_reach,
            position=pose[:3, 3],
            wxyz=wxyz_from_matrix(pose[:3, :3]),
        )
        with gui.add_folder("Drive (model only)"):
            self.driving = gui.add_checkbox("drive the arm with the gizmo", False)
            self.psi = gui.add_slider(
                "arm angle (deg)",
                -180.0,
                180.0,
                1.0,
                _psi_degrees(self.timeline.arm, self.q),
                disabled=not drive.steers_arm_angle,
            )
            self.hold_psi = gui.add_checkbox("hold the arm angle", False)

        @self.driving.on_update
        def _(_: Any) -> None:
            if self.driving.value:  # start from the arm as shown: gizmo and slider at it
                with self.lock:
                    tcp = self.timeline.arm.fk(self.q)
                    assert self.gizmo is not None
                    self.gizmo.position = tcp[:3, 3]
                    self.gizmo.wxyz = wxyz_from_matrix(tcp[:3, :3])
                    self.psi.value = _psi_degrees(self.timeline.arm, self.q)
                    self._owed = 0.0

    def _drive_tick(self) -> np.ndarray:
        """One control period of the drive towards the gizmo; returns the joint rates (7,),
        rad/s, of that period."""
        drive = self.drive
        assert drive is not None and self.gizmo is not None
        target = np.eye(4)
        target[:3, :3] = matrix_from_wxyz(np.asarray(self.gizmo.wxyz))
        target[:3, 3] = self.gizmo.position
        drive.set_target(target)
        elbow = self.timeline.arm.elbow_branch(self.q) or 1
        drive.set_arm_angle(math.radians(self.psi.value) if self.hold_psi.value else None, elbow)
        q = self.q
        self.q = drive.update(q)
        return (self.q - q) / drive.dt

    def _drive(self, elapsed: float) -> None:
        """The drive's control periods for ``elapsed`` s of wall time (at most
        :data:`MAX_DRIVE_LAG`), then the arm, the readout and the bars at the new angles."""
        drive = self.drive
        assert drive is not None
        self._owed = min(self._owed + max(elapsed, 0.0), MAX_DRIVE_LAG)
        cycles = int(math.floor(self._owed / drive.dt + 1e-9))
        self._owed -= cycles * drive.dt
        qdot = np.zeros(7)
        for _ in range(cycles):
            qdot = self._drive_tick()
        self.stage.ghosts = bool(self.show_ghosts.value)
        ratio = _rate_ratio(self.timeline.arm, qdot)
        self.stage.show_configuration(self.q, _drive_text(self.timeline.arm, self.q, ratio))
        self.stage.index = -1  # the run's sample is drawn again once the drive is off
        self._panel(self.stage.label.text, ratio)

    def _show(self, index: int) -> None:
        """Sample ``index`` of the run: the slider, the scene, the readout and the bars."""
        timeline = self.timeline
        self.stage.ghosts = bool(self.show_ghosts.value)
        if self.playing.value or abs(self.slider.value - self.clock) > 1e-9:
            self.slider.value = float(timeline.time[index])
        self.stage.show(index)
        self.q = timeline.q[index].copy()
        self._panel(self.stage.label.text, timeline.rate_ratio[index])

    def _panel(self, text: str, ratio: np.ndarray) -> None:
        """The side panel's readout ``text`` and the bars of the rate ratios ``ratio`` (7,)."""
        self.text.content = "```\n" + text + "\n```"
        for bar, value in zip(self.bars, np.nan_to_num(ratio, nan=0.0), strict=True):
            bar.value = float(np.clip(100.0 * value, 0.0, 100.0))

    def tick(self, elapsed: float) -> None:
        """Advance by ``elapsed`` seconds of wall time and redraw."""
        timeline = self.timeline
        with self.lock:
            if self.drive is not None and self.driving.value:
                self._drive(elapsed)
                return
            if self.playing.value:
                self.clock += elapsed * float(self.speed.value)
                if self.clock > timeline.time[-1]:
                    self.clock = float(timeline.time[0])
            index = int(np.clip(np.searchsorted(timeline.time, self.clock), 0, len(timeline) - 1))
            if index != self.stage.index or self.stage.ghosts != bool(self.show_ghosts.value):
                self._show(index)

    def run(self, period: float = 1 / 30) -> None:
        """Tick every ``period`` seconds until Ctrl-C, then stop the server."""
        last = time.perf_counter()
        try:
            while True:
                time.sleep(period)
                now = time.perf_counter()
                self.tick(now - last)
                last = now
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Stop the server."""
        stop_server(self.server)


def _psi_degrees(arm: SRSArm, q: np.ndarray) -> float:
    """The arm angle at ``q`` in degrees, 0 where it is undefined."""
    psi = arm_angle_or_nan(arm, q)
    return 0.0 if math.isnan(psi) else round(math.degrees(psi), 6)


def _rate_ratio(arm: SRSArm, qdot: np.ndarray) -> np.ndarray:
    """|qdot| over the rate limits (7,), NaN for a joint without a limit."""
    limits = arm.max_joint_rates
    if limits is None:
        return np.full(7, np.nan)
    return np.abs(qdot) / np.where(np.isfinite(limits), limits, np.nan)


def _drive_text(arm: SRSArm, q: np.ndarray, ratio: np.ndarray) -> str:
    s4 = math.sin(arm.joint_signs[3] * q[3] + arm.joint_offsets[3])
    sigma = np.linalg.svd(arm.jacobian(q), compute_uv=False)[-1]
    psi = arm_angle_or_nan(arm, q)
    psi_text = "undefined" if math.isnan(psi) else f"{math.degrees(psi):+.1f} deg"
    return (
        f"driving (model only)\nS4 = {s4:+.4f}   sigma_min = {sigma:.4f}\n"
        f"arm angle = {psi_text}\n{rate_text(ratio)}"
    )
