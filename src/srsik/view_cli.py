"""``srsik view``: open a recorded run (``RUN.npz``) live in the browser viewer, export it as
one self-contained HTML file, or drive a model arm with the mouse.

``srsik view RUN.npz`` serves the run on http://127.0.0.1:8080 (``--port``); a trajectory
file of ``srsik reproduce`` (``report/trajectories/*.npz``) opens with the ``--arm`` preset
that made it. ``--export FILE.html`` writes the file and exits; ``--drive`` adds the TCP gizmo
and the arm-angle slider, through ``srsik.Servo`` at 1 ms (:func:`srsik.viewer.servo_drive`;
without a run file: the ``--arm`` preset, default kuka_iiwa14, at a bent start). ``--host``
serves another interface, with a warning. ``--urdf ROBOT.urdf`` (``--base-link``,
``--tip-link``) draws the arm with that URDF's meshes (a run file that records its URDF finds
them by itself). The viewer only draws: nothing is sent to a robot.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

#: Presets ``--arm`` accepts (classmethods of SRSArm).
PRESETS = ("kuka_iiwa14", "kuka_iiwa7", "kuka_med7", "kuka_med14", "kuka_lwr4", "paper")


def register(sub: Any) -> None:
    """Add the ``view`` subcommand to the subparsers ``sub`` of the ``srsik`` parser."""
    view = sub.add_parser(
        "view", help="open a run (RUN.npz) in the browser viewer, or export it as HTML"
    )
    view.add_argument(
        "run",
        nargs="?",
        type=Path,
        help="a run file written by save_run, a trajectory file of srsik reproduce (with --arm),"
        " or a workspace map's store (MAP.zarr, srsik.maps)",
    )
    view.add_argument("--export", type=Path, metavar="FILE.html", help="write one HTML file")
    view.add_argument("--drive", action="store_true", help="drive the model arm with the mouse")
    view.add_argument(
        "--arm",
        choices=PRESETS,
        default=None,
        help="the arm of a trajectory file, or of --drive without a run (default kuka_iiwa14)",
    )
    view.add_argument(
        "--host",
        default=None,
        help="serve on this interface instead of 127.0.0.1 (warns: others can reach it)",
    )
    view.add_argument(
        "--urdf",
        type=Path,
        metavar="ROBOT.urdf",
        help="draw the arm with this URDF's meshes (and, with --drive and no run, drive its arm)",
    )
    view.add_argument(
        "--base-link", default=None, help="the URDF chain's base link (default: its root)"
    )
    view.add_argument(
        "--tip-link", default=None, help="the URDF chain's tip link (default: after joint 7)"
    )
    view.add_argument("--port", type=int, default=8080, help="port (the next free one is used)")
    view.add_argument("--fps", type=float, default=20.0, help="frames per second of an export")
    view.add_argument(
        "--value",
        choices=("reachability", "width", "sigma_min"),
        default="reachability",
        help="a map's colour: share of orientations reached, widest arm-angle width, sigma_min",
    )
    view.set_defaults(func=run)


def check_paths(args: argparse.Namespace) -> None:
    """Refuse, by name, a run that does not exist (a directory is a map's store, which
    ``srsik.maps.open`` checks) and an export path that is a directory or lies in a missing
    one."""
    from srsik.exceptions import InvalidParameterError

    if args.run is not None and not (args.run.is_file() or args.run.is_dir()):
        raise InvalidParameterError(
            "run", str(args.run), "does not exist: give a RUN.npz file or a MAP.zarr store"
        )
    if args.export is not None:
        if args.export.is_dir():
            raise InvalidParameterError(
                "--export", str(args.export), "is a directory: give a FILE.html to write"
            )
        if not args.export.parent.is_dir():
            raise InvalidParameterError(
                "--export", str(args.export), f"lies in a missing directory {args.export.parent}"
            )


def timeline_of(args: argparse.Namespace) -> Any:
    """The run file's timeline, or (no run) the ``--arm`` preset (or the ``--urdf`` arm) at a
    bent start; drawn with the ``--urdf`` meshes if given."""
    import dataclasses

    import numpy as np

    from srsik.model.arm import SRSArm
    from srsik.viewer import Timeline, UrdfGeometry, load_run

    urdf = getattr(args, "urdf", None)
    geometry = None
    if urdf is not None:
        geometry = UrdfGeometry(urdf, args.base_link, args.tip_link)
    arm = None if args.arm is None else getattr(SRSArm, args.arm)()
    if args.run is not None:
        timeline = load_run(args.run, arm)
        return timeline if geometry is None else dataclasses.replace(timeline, urdf=geometry)
    if arm is None and geometry is not None:
        from srsik.model.urdf import from_urdf

        arm = from_urdf(geometry.path, geometry.base_link, geometry.tip_link)
    arm = SRSArm.kuka_iiwa14() if arm is None else arm
    q = np.radians([0.0, 30.0, 0.0, 60.0, 0.0, -60.0, 0.0])
    zeros = np.zeros((1, 7))
    return Timeline(
        arm, np.zeros(1), q[None], zeros, np.ones(1), np.zeros((0, 3)), arm.name, urdf=geometry
    )


def run(args: argparse.Namespace) -> int:
    """Carry out ``srsik view``; returns the exit status."""
    from srsik.exceptions import InvalidParameterError
    from srsik.viewer import LiveViewer, export_html, servo_drive

    if args.run is None and not args.drive:
        raise InvalidParameterError("run", None, "is needed (a RUN.npz file) unless --drive")
    check_paths(args)
    if args.run is not None and args.run.is_dir():
        return show_map(args)
    timeline = timeline_of(args)
    if args.export is not None:
        path = export_html(timeline, args.export, fps=args.fps)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    drive = servo_drive(timeline.arm) if args.drive else None
    host = "127.0.0.1" if args.host is None else args.host
    viewer = LiveViewer(
        timeline, host=host, port=args.port, drive=drive, allow_remote=args.host is not None
    )
    shown = f"[{host}]" if ":" in host else host
    print(f"srsik view: http://{shown}:{viewer.port} (Ctrl-C to stop)")
    if drive is not None:
        print("drive: tick 'drive the arm with the gizmo', then drag the gizmo (model only)")
    viewer.run()
    return 0


def show_map(args: argparse.Namespace) -> int:
    """``srsik view MAP.zarr``: the workspace map as a coloured point cloud, exported with
    ``--export`` or served (127.0.0.1 unless ``--host``, which warns) until Ctrl-C."""
    import time

    import srsik.maps
    from srsik.viewer.export import start_server
    from srsik.viewer.live import check_host
    from srsik.viewer.map_view import export_map_html, map_scene

    posemap = srsik.maps.open(args.run)
    if args.export is not None:
        path = export_map_html(posemap, args.export, value=args.value)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    host = check_host("127.0.0.1" if args.host is None else args.host, args.host is not None)
    server = start_server(host, args.port)
    map_scene(server, posemap, value=args.value)
    shown = f"[{host}]" if ":" in host else host
    print(f"srsik view: http://{shown}:{server.get_port()} (Ctrl-C to stop)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0
