"""The viewer draws a URDF's own meshes: placed by the URDF's forward kinematics (checked
against a fresh yourdfpy model, Pinocchio and srsik's own FK and joint centres), decimated
above the cap, recorded in run files, shown in the browser, and capsules where there are none.

The robot is pybullet_data's kuka_iiwa/model.urdf (it has OBJ visual meshes)."""

from __future__ import annotations

import dataclasses
import io
import math
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import srsik
from conftest import open_page
from srsik.cli import main
from srsik.exceptions import InvalidParameterError, RobotDescriptionError
from srsik.viewer import (
    MAX_TRIANGLES,
    MissingMeshesWarning,
    Timeline,
    UrdfGeometry,
    export_html,
    load_run,
    save_run,
)
from srsik.viewer.export import start_server, stop_server
from srsik.viewer.meshes import decimate
from srsik.viewer.scene import matrix_from_wxyz
from srsik.viewer.stage import RunStage

pybullet_data = pytest.importorskip("pybullet_data")
yourdfpy = pytest.importorskip("yourdfpy")
trimesh = pytest.importorskip("trimesh")
pytest.importorskip("viser", reason="viser (srsik[view]) is missing")

KUKA = Path(pybullet_data.getDataPath()) / "kuka_iiwa"
URDF = KUKA / "model.urdf"
BASE, TIP = "lbr_iiwa_link_0", "lbr_iiwa_link_7"
RATES = srsik.SRSArm.kuka_iiwa14().velocity_limits  # the file's own are placeholders
LINKS = tuple(f"lbr_iiwa_link_{k}" for k in range(8))


@pytest.fixture(scope="module")
def geometry() -> UrdfGeometry:
    return UrdfGeometry(URDF, BASE, TIP)


@pytest.fixture(scope="module")
def arm() -> srsik.SRSArm:
    return srsik.from_urdf(URDF, BASE, TIP, velocity_limits=RATES)


@pytest.fixture(scope="module")
def run(arm):
    """The iiwa moving for 1 s under a constant twist."""
    q = np.radians([10, 40, -20, 70, 10, -50, 30])
    twist = np.array([0.05, 0.0, 0.05, 0.0, 0.0, 0.3])
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    return srsik.simulate(solver, q, srsik.ConstantTwist(twist), 1.0, 0.01, progress=False)


@pytest.fixture
def server():
    server = start_server()
    yield server
    stop_server(server)


def _configurations(arm: srsik.SRSArm, count: int) -> np.ndarray:
    rng = np.random.default_rng(11)
    return rng.uniform(0.9 * arm.lower_limits, 0.9 * arm.upper_limits, size=(count, 7))


def _placed(stage: RunStage) -> dict[str, np.ndarray]:
    """The world pose (4, 4) of each mesh node as the stage set it."""
    poses = {}
    for name, handle in stage.meshes.items():
        pose = np.eye(4)
        pose[:3, :3] = matrix_from_wxyz(handle.wxyz)
        pose[:3, 3] = handle.position
        poses[name] = pose
    return poses


def _off_line(point: np.ndarray, pose: np.ndarray) -> float:
    """Distance (m) of ``point`` from the z axis of the frame ``pose``."""
    offset = point - pose[:3, 3]
    axis = pose[:3, 2]
    return float(np.linalg.norm(offset - axis * (offset @ axis)))


def test_each_link_mesh_sits_where_yourdfpy_pinocchio_and_srsik_put_the_link(
    geometry, arm, run, server
) -> None:
    pin = pytest.importorskip("pinocchio")
    assert geometry.joint_names == tuple(f"lbr_iiwa_joint_{k}" for k in range(1, 8))
    assert tuple(mesh.name for mesh in geometry.links) == LINKS
    stage = RunStage(server, dataclasses.replace(Timeline.from_run(run, arm), urdf=geometry))
    assert set(stage.meshes) == set(LINKS) and stage.links == {} and stage.joints == {}
    fresh = yourdfpy.URDF.load(str(URDF), build_scene_graph=True, load_meshes=False)
    model = pin.buildModelFromUrdf(str(URDF))
    data = model.createData()
    for q in _configurations(arm, 12):
        stage.show_configuration(q, "")
        placed = _placed(stage)
        fresh.update_cfg(q)
        pin.framesForwardKinematics(model, data, q)
        for link in LINKS:
            expected = fresh.get_transform(frame_to=link, frame_from=BASE)
            assert np.abs(placed[link] - expected).max() < 1e-9, (link, q)
            frame = data.oMf[model.getFrameId(link)].homogeneous
            assert np.abs(placed[link] - frame).max() < 1e-9, (link, q)
        # srsik's own FK: the last link is the flange; the centres lie on the joint axes.
        assert np.abs(placed[TIP] - arm.flange_pose(q)).max() < 1e-9
        centres = [arm.shoulder] * 3 + [arm.elbow(q)] + [arm.wrist_center(q)] * 3
        for k, centre in enumerate(centres, start=1):
            assert _off_line(centre, placed[f"lbr_iiwa_link_{k}"]) < 1e-9, (k, q)


def test_the_meshes_are_the_urdf_files_own_vertices_in_the_link_frame(geometry) -> None:
    for mesh in geometry.links:  # every visual origin of this URDF is the identity
        number = mesh.name.rsplit("_", 1)[1]
        loaded = trimesh.load(KUKA / "meshes" / f"link_{number}.obj", force="mesh")
        assert mesh.faces.shape == loaded.faces.shape
        assert np.abs(mesh.vertices - loaded.vertices).max() < 1e-6
        assert mesh.faces.max() < mesh.vertices.shape[0]
    colors = {mesh.name: mesh.color for mesh in geometry.links}
    assert colors[BASE] == (51, 51, 51)  # <material name="Grey"> 0.2 0.2 0.2
    assert colors["lbr_iiwa_link_3"] == (255, 108, 10)  # "Orange"


def test_a_tool_stays_a_capsule_beyond_the_flange(geometry, arm, run, server) -> None:
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.03, 0.12]
    tooled = arm.with_tool(tool)
    stage = RunStage(server, dataclasses.replace(Timeline.from_run(run, tooled), urdf=geometry))
    assert set(stage.links) == {"tool"}
    q = run.q[-1]
    stage.show_configuration(q, "")
    handle = stage.links["tool"]
    assert np.abs(handle.position - _placed(stage)[TIP][:3, 3]).max() < 1e-9
    direction = matrix_from_wxyz(handle.wxyz)[:, 2]
    to_tcp = tooled.fk(q)[:3, 3] - arm.flange_pose(q)[:3, 3]
    assert np.abs(direction - to_tcp / np.linalg.norm(to_tcp)).max() < 1e-9


def test_the_live_viewer_draws_the_meshes_and_moves_them(geometry, arm, run) -> None:
    from srsik.viewer import LiveViewer

    viewer = LiveViewer(Timeline.from_run(run, arm), port=0, urdf=geometry)
    try:
        assert set(viewer.stage.meshes) == set(LINKS)
        viewer.playing.value = True
        viewer.tick(0.5)
        assert viewer.stage.index > 0
        q = viewer.timeline.q[viewer.stage.index]
        expected = geometry.link_poses(q)[TIP]
        assert np.abs(_placed(viewer.stage)[TIP] - expected).max() < 1e-9
        assert np.abs(expected - arm.flange_pose(q)).max() < 1e-9
    finally:
        viewer.close()


def test_a_huge_mesh_is_decimated_below_the_cap(tmp_path) -> None:
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=0.1)  # 81,920 triangles
    assert sphere.faces.shape[0] > MAX_TRIANGLES
    vertices, faces = decimate(sphere.vertices, sphere.faces)
    assert 0.25 * MAX_TRIANGLES < faces.shape[0] <= MAX_TRIANGLES
    radii = np.linalg.norm(vertices[np.unique(faces)], axis=1)
    assert np.abs(radii - 0.1).max() < 0.01  # still the sphere, to 10 % of its radius
    normals = np.cross(
        vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]]
    )
    outward = np.einsum("ij,ij->i", normals, vertices[faces].mean(axis=1))
    assert np.mean(outward > 0) > 0.99  # the winding kept
    with pytest.raises(InvalidParameterError, match="max_faces=0"):
        decimate(sphere.vertices, sphere.faces, 0)
    # Through a URDF: the link's mesh comes out under the cap.
    sphere.export(tmp_path / "ball.stl")
    text = URDF.read_text().replace("meshes/link_5.obj", str(tmp_path / "ball.stl"))
    (tmp_path / "meshes").symlink_to(KUKA / "meshes")
    (tmp_path / "big.urdf").write_text(text)
    big = UrdfGeometry(tmp_path / "big.urdf", BASE, TIP)
    ball = next(mesh for mesh in big.links if mesh.name == "lbr_iiwa_link_5")
    assert ball.faces.shape[0] <= MAX_TRIANGLES


def test_a_urdf_without_visual_meshes_falls_back_to_capsules(tmp_path, server) -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    path = tmp_path / "plain.urdf"
    path.write_text(srsik.to_urdf(arm))
    plain = UrdfGeometry(path)  # the root link and the link after joint 7
    assert (plain.base_link, plain.links) == ("base_link", ())
    q = np.radians([[0, 30, 0, 60, 0, -60, 0]])
    timeline = Timeline(
        arm, np.zeros(1), q, np.zeros((1, 7)), np.ones(1), np.zeros((0, 3)), urdf=plain
    )
    stage = RunStage(server, timeline)
    assert stage.meshes == {} and {"upper_arm", "forearm"} <= set(stage.links)
    assert set(stage.joints) == {"shoulder", "elbow", "wrist"}


def test_bad_sources_are_named_errors(tmp_path, geometry) -> None:
    with pytest.raises(RobotDescriptionError, match="urdf=.*nope.urdf.*does not exist"):
        UrdfGeometry(tmp_path / "nope.urdf", BASE, TIP)
    with pytest.raises(RobotDescriptionError, match="urdf=.*is a directory"):
        UrdfGeometry(tmp_path, BASE, TIP)
    (tmp_path / "junk.urdf").write_text("not xml at all")
    with pytest.raises(RobotDescriptionError, match="urdf=.*not a readable URDF"):
        UrdfGeometry(tmp_path / "junk.urdf", BASE, TIP)
    with pytest.raises(InvalidParameterError, match="urdf=3"):
        UrdfGeometry(3, BASE, TIP)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="tip_link='lbr_iiwa_link_9'"):
        UrdfGeometry(URDF, BASE, "lbr_iiwa_link_9")
    with pytest.raises(InvalidParameterError, match="tip_link='lbr_iiwa_link_5'.*holds 5"):
        UrdfGeometry(URDF, BASE, "lbr_iiwa_link_5")
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copy(URDF, moved / "model.urdf")  # without its meshes/ folder
    with pytest.raises(RobotDescriptionError, match="could not be loaded.*link_0.obj"):
        UrdfGeometry(moved / "model.urdf", BASE, TIP)
    with pytest.raises(InvalidParameterError, match="does not describe the arm"):
        Timeline(
            srsik.SRSArm.kuka_iiwa7(),
            np.zeros(1),
            np.zeros((1, 7)),
            np.zeros((1, 7)),
            np.ones(1),
            np.zeros((0, 3)),
            urdf=geometry,
        )
    with pytest.raises(
        InvalidParameterError, match="urdf='str': must be a srsik.viewer.UrdfGeometry"
    ):
        Timeline(
            srsik.SRSArm.kuka_iiwa7(),
            np.zeros(1),
            np.zeros((1, 7)),
            np.zeros((1, 7)),
            np.ones(1),
            np.zeros((0, 3)),
            urdf="model.urdf",
        )  # type: ignore[arg-type]


def _robot_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "robot"
    shutil.copytree(KUKA, folder, ignore=shutil.ignore_patterns("*.stl", "*.sdf"))
    return folder


def test_a_run_file_records_its_urdf_and_finds_it_again_after_a_move(tmp_path, arm, run) -> None:
    folder = _robot_folder(tmp_path)
    geometry = UrdfGeometry(folder / "model.urdf", BASE, TIP)
    path = save_run(folder / "run.npz", run, arm, urdf=geometry)
    with np.load(path) as data:
        assert '"path": "model.urdf"' in str(data["urdf"][()])  # relative to the run file
    shutil.move(folder, tmp_path / "elsewhere")
    timeline = load_run(tmp_path / "elsewhere" / "run.npz")
    assert timeline.urdf is not None
    assert timeline.urdf.path == (tmp_path / "elsewhere" / "model.urdf").resolve()
    assert np.array_equal(timeline.q, run.q)
    # Without the URDF: capsules, and a warning that says why.
    (tmp_path / "elsewhere" / "model.urdf").unlink()
    with pytest.warns(MissingMeshesWarning, match="capsules instead.*does not exist"):
        assert load_run(tmp_path / "elsewhere" / "run.npz").urdf is None
    # A run without a URDF records none.
    plain = save_run(tmp_path / "plain.npz", run, arm)
    with np.load(plain) as data:
        assert "urdf" not in data.files
    assert load_run(plain).urdf is None


def test_srsik_view_draws_the_meshes_of_the_run_file_or_of_urdf(
    tmp_path, arm, run, monkeypatch, capsys
) -> None:
    import srsik.viewer

    seen = []
    monkeypatch.setattr(
        srsik.viewer, "export_html", lambda timeline, out, fps: seen.append(timeline) or out
    )
    out = tmp_path / "x.html"
    out.write_text("")
    folder = _robot_folder(tmp_path)
    recorded = save_run(folder / "run.npz", run, arm, urdf=UrdfGeometry(folder / "model.urdf"))
    plain = save_run(tmp_path / "plain.npz", run, arm)
    assert main(["view", str(recorded), "--export", str(out)]) == 0
    assert main(["view", str(plain), "--export", str(out), "--urdf", str(URDF)]) == 0
    assert main(["view", str(plain), "--export", str(out)]) == 0
    assert [None if t.urdf is None else t.urdf.path for t in seen] == [
        (folder / "model.urdf").resolve(),
        URDF.resolve(),
        None,
    ]
    assert (
        main(["view", str(plain), "--export", str(out), "--urdf", str(tmp_path / "no.urdf")]) == 2
    )
    assert "does not exist" in capsys.readouterr().err


# ------------------------------------------------------------------ the browser
def _shots(browser, paths: list[Path]) -> tuple[list[np.ndarray], list[str]]:
    from PIL import Image

    images, problems = [], []
    for path in paths:
        page, seen, _ = open_page(browser, path.resolve().as_uri(), settle_ms=2_500)
        png = page.screenshot()
        images.append(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)[:-60])
        problems += seen
        page.close()
    return images, problems


def _blue(image: np.ndarray) -> np.ndarray:
    """The iiwa's light blue links (<material name="Blue"> 0.5 0.7 1.0) under the lights."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 70) & (b > 150) & (b - r > 50) & (g - r > 20) & (b >= g)  # not the path's blue


def test_the_exported_html_shows_the_mesh_arm(tmp_path, geometry, arm, run, browser) -> None:
    meshes = export_html(run, tmp_path / "meshes.html", arm, fps=10, urdf=geometry)
    capsules = export_html(run, tmp_path / "capsules.html", arm, fps=10)
    assert meshes.stat().st_size < capsules.stat().st_size + 1.5e6  # the meshes once
    (mesh_image, capsule_image), problems = _shots(browser, [meshes, capsules])
    assert problems == []
    assert _blue(mesh_image).sum() > 1500 and _blue(capsule_image).sum() < 50
    changed = np.abs(mesh_image - capsule_image).sum(axis=2) > 60
    assert changed.mean() > 0.01
    assert math.isfinite(float(mesh_image.mean()))


def test_no_warning_escapes_loading_the_iiwa(geometry) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = UrdfGeometry(URDF)
    assert (again.base_link, again.tip_link) == (BASE, TIP)
    assert repr(again) == repr(geometry)
