"""`srsik view`: export from a run file, the refusals, the loopback default, and the lazy
imports (``import srsik`` and ``import srsik.viewer`` load no viser)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import srsik
from srsik.cli import main
from srsik.exceptions import InvalidParameterError
from srsik.viewer import ExposedServerWarning, LiveViewer, SolverStep, Timeline, save_run
from srsik.viewer.live import check_host

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([10, 40, -20, 70, 10, -50, 30])
    twist = np.array([0.05, 0.0, 0.05, 0.0, 0.0, 0.2])
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    trajectory = srsik.simulate(solver, q, srsik.ConstantTwist(twist), 0.5, 0.01, progress=False)
    return save_run(tmp_path_factory.mktemp("run") / "run.npz", trajectory, arm)


def test_view_export_writes_one_html_file_with_the_recording(tmp_path, run_file, capsys) -> None:
    out = tmp_path / "run.html"
    assert main(["view", str(run_file), "--export", str(out), "--fps", "10"]) == 0
    html = out.read_text()
    assert html.startswith("<!doctype html>") and "window.__VISER_EMBED_DATA__=" in html
    assert f"wrote {out}" in capsys.readouterr().out


def test_view_refuses_a_missing_run_and_a_bad_file(tmp_path, capsys) -> None:
    assert main(["view"]) == 2
    assert "run" in capsys.readouterr().err
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"nothing")
    assert main(["view", str(bad), "--export", str(tmp_path / "x.html")]) == 2
    assert "not a run file" in capsys.readouterr().err


def test_the_viewer_serves_loopback_only_unless_asked_and_then_warns(run_file) -> None:
    assert check_host("127.0.0.1", False) == "127.0.0.1"
    with pytest.raises(InvalidParameterError, match="host"):
        check_host("0.0.0.0", False)
    with pytest.warns(ExposedServerWarning, match="0.0.0.0"):
        check_host("0.0.0.0", True)
    from srsik.viewer import load_run

    timeline = load_run(run_file)
    with pytest.raises(InvalidParameterError, match="host"):
        LiveViewer(timeline, host="0.0.0.0", port=0)
    viewer = LiveViewer(timeline, port=0)
    try:
        assert viewer.server.get_host() == "127.0.0.1"
        assert viewer.drive is None and viewer.gizmo is None  # no drive unless asked for
        viewer.playing.value = True
        viewer.tick(0.25)
        assert viewer.stage.index > 0  # playing advances the arm along the run
        assert np.array_equal(viewer.q, timeline.q[viewer.stage.index])
    finally:
        viewer.close()


def test_the_drive_moves_the_drawn_arm_to_the_gizmo(run_file) -> None:
    from srsik.viewer import Drive, load_run

    timeline = load_run(run_file)
    viewer = LiveViewer(timeline, port=0, drive=Drive(timeline.arm))
    try:
        viewer.clock = float(timeline.time[20])
        viewer.tick(0.0)  # the run shown at its 21st sample
        viewer.driving.value = True  # the gizmo jumps to the shown TCP
        assert np.allclose(viewer.gizmo.position, timeline.arm.fk(timeline.q[20])[:3, 3])
        target = timeline.arm.fk(timeline.q[20])[:3, 3] + np.array([0.0, 0.03, -0.02])
        viewer.gizmo.position = target
        for _ in range(300):
            viewer.tick(0.01)
        assert np.linalg.norm(timeline.arm.fk(viewer.q)[:3, 3] - target) < 1e-5
        viewer.driving.value = False
        viewer.tick(0.0)  # drive off: the run's sample again
        assert np.array_equal(viewer.q, timeline.q[20])
    finally:
        viewer.close()


@pytest.mark.parametrize("module", ["srsik", "srsik.viewer"])
def test_importing_loads_no_viser(module: str) -> None:
    code = f"import sys, {module}; print('viser' in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "False"


def test_a_drive_only_view_needs_no_run_file() -> None:
    from srsik.cli import build_parser
    from srsik.view_cli import timeline_of

    timeline = timeline_of(build_parser().parse_args(["view", "--drive", "--arm", "paper"]))
    assert isinstance(timeline, Timeline) and len(timeline) == 1
    assert timeline.arm == srsik.SRSArm.paper()


def test_view_refuses_missing_files_and_directories_with_a_message(
    tmp_path, run_file, capsys
) -> None:
    assert main(["view", str(tmp_path / "nope.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["view", str(tmp_path)]) == 2
    assert "is not a map store" in capsys.readouterr().err  # a directory is read as a map
    assert main(["view", str(run_file), "--export", str(tmp_path)]) == 2
    assert "--export" in capsys.readouterr().err
    assert main(["view", str(run_file), "--export", str(tmp_path / "no" / "x.html")]) == 2
    assert "missing directory" in capsys.readouterr().err
    page = tmp_path / "page.html"
    page.write_text("<!doctype html>")
    assert main(["view", str(page)]) == 2
    err = capsys.readouterr().err
    assert "not an .npz archive" in err and "allow_pickle" not in err


def test_view_opens_a_trajectory_file_of_srsik_reproduce_with_its_arm(tmp_path, capsys) -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([10, 40, -20, 70, 10, -50, 30])
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    twist = srsik.ConstantTwist(np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.1]))
    path = srsik.simulate(solver, q, twist, 0.2, 0.01, progress=False).save(tmp_path / "t.npz")
    out = tmp_path / "t.html"
    assert main(["view", str(path), "--export", str(out)]) == 2
    assert "--arm" in capsys.readouterr().err
    assert main(["view", str(path), "--export", str(out), "--arm", "kuka_iiwa14"]) == 0
    assert out.stat().st_size > 0.5e6
    assert main(["view", str(path), "--export", str(out), "--arm", "paper"]) == 2
    assert "did not make" in capsys.readouterr().err


def test_view_drive_runs_the_real_servo_at_1_ms(monkeypatch, capsys) -> None:
    seen = []

    def run_once(viewer: LiveViewer, period: float = 1 / 30) -> None:
        seen.append(viewer.drive)
        viewer.close()

    monkeypatch.setattr(LiveViewer, "run", run_once)
    assert main(["view", "--drive", "--arm", "kuka_med7", "--port", "0"]) == 0
    assert main(["view", "--drive", "--arm", "paper", "--port", "0"]) == 0
    servo = seen[0].step.servo
    assert isinstance(servo, srsik.Servo) and servo.dt == seen[0].dt == 0.001
    assert servo.arm == srsik.SRSArm.kuka_med7()
    # The paper's arm has no rate limits for the servo to scale against: the solver's step.
    assert isinstance(seen[1].step, SolverStep) and seen[1].dt == 0.01
    assert "http://127.0.0.1:" in capsys.readouterr().out


def test_view_exports_a_workspace_map_store_as_one_page(tmp_path, capsys):
    """`srsik view MAP.zarr --export` writes the map's page (srsik.viewer.export_map_html)."""
    pytest.importorskip("zarr")
    pytest.importorskip("viser")
    import srsik.maps
    from srsik.model.arm import SRSArm

    grid = srsik.maps.pose_grid([-1, -1, -0.4], [1, 1, 1.4], shape=(4, 4, 4), orientations=2)
    srsik.maps.compute(SRSArm.kuka_iiwa14(), grid, store=tmp_path / "map.zarr", progress=False)
    page = tmp_path / "map.html"
    arguments = ["view", str(tmp_path / "map.zarr"), "--export", str(page), "--value", "width"]
    assert main(arguments) == 0
    assert "wrote" in capsys.readouterr().out
    assert page.stat().st_size > 100_000 and "<script" in page.read_text()
