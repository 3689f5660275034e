"""The map in the browser viewer (srsik.viewer.map_view): the points are the grid's positions,
their colours follow the map's values (recomputed here pose by pose from the grid's ordering,
not through the module's arithmetic), an unreachable position is never coloured as reached
and nothing beyond the wrist's outer reach is shown, the cap thins the grid, the exported file
draws in headless Chromium offline, bad input is a named SrsikError, and the snippet of
docs/maps.md runs."""

from __future__ import annotations

import io
import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest

import srsik
import srsik.maps
from conftest import open_page
from srsik.exceptions import InvalidParameterError, SrsikError

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")
from srsik.viewer import export_map_html, map_scene  # noqa: E402
from srsik.viewer.export import start_server, stop_server  # noqa: E402
from srsik.viewer.map_view import UNREACHABLE_COLOR, map_points  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def posemap():
    arm = srsik.SRSArm.kuka_iiwa14()
    grid = srsik.maps.pose_grid(
        [-1.2, -1.2, -0.6], [1.2, 1.2, 1.6], shape=(9, 8, 7), orientations=6
    )
    return srsik.maps.compute(arm, grid, progress=False)


@pytest.fixture(scope="module")
def server():
    server = start_server()
    yield server
    stop_server(server)


def _cells(posemap):
    """Per grid position in pose order (x slowest, z fastest): the position and the rows of
    its K poses, from the grid's axes alone."""
    grid = posemap.grid
    count = len(grid.rotations)
    for cell, position in enumerate(itertools.product(*grid.axes)):
        yield np.array(position), np.arange(cell * count, (cell + 1) * count)


def _viridis(share: float) -> np.ndarray:
    from matplotlib import colormaps

    return np.round(255 * np.array(colormaps["viridis"](share)[:3])).astype(int)


def _by_position(handle) -> dict[tuple, np.ndarray]:
    points = np.asarray(handle.points, dtype=float)
    colors = np.asarray(handle.colors, dtype=int)
    return {tuple(np.round(p, 6)): c for p, c in zip(points, colors, strict=True)}


def test_the_points_are_the_grid_positions_and_grey_marks_the_unreached(posemap, server):
    everything = _by_position(map_scene(server, posemap, unreachable=True, cutaway=False))
    reached = _by_position(map_scene(server, posemap, cutaway=False))
    cells = list(_cells(posemap))
    assert set(everything) == {tuple(np.round(p, 6)) for p, _ in cells}
    hit = {tuple(np.round(p, 6)) for p, rows in cells if posemap.reachable[rows].any()}
    assert 0 < len(hit) < len(cells)
    assert set(reached) == hit
    for position, rows in cells:
        key = tuple(np.round(position, 6))
        share = posemap.reachable[rows].any(axis=1).mean()
        expected = _viridis(share) if share > 0 else np.array(UNREACHABLE_COLOR)
        assert np.abs(everything[key] - expected).max() <= 1, (key, share)


def test_nothing_beyond_the_outer_reach_of_the_wrist_is_shown(posemap, server):
    arm = posemap.arm
    lever = np.linalg.norm(arm.fk(np.zeros(7))[:3, 3] - arm.wrist_center(np.zeros(7)))
    points = np.asarray(
        map_scene(server, posemap, value="width", cutaway=False).points, dtype=float
    )
    distance = np.linalg.norm(points - arm.shoulder, axis=1)
    assert distance.max() <= arm.outer_reach + lever + 1e-6
    everything = np.asarray(
        map_scene(server, posemap, unreachable=True, cutaway=False).points, dtype=float
    )
    assert (np.linalg.norm(everything - arm.shoulder, axis=1) > arm.outer_reach + lever).any()


def test_width_and_sigma_min_colours_follow_the_best_branch(posemap, server):
    width = _by_position(map_scene(server, posemap, value="width", cutaway=False))
    sigma = _by_position(map_scene(server, posemap, value="sigma_min", cutaway=False))
    means = {}
    for position, rows in _cells(posemap):
        best = posemap.best_branch[rows]
        if (best < 0).all():
            continue
        key = tuple(np.round(position, 6))
        widest = [posemap.widest[r, b] if b >= 0 else 0.0 for r, b in zip(rows, best, strict=True)]
        expected = _viridis(np.mean(widest) / (2 * math.pi))
        assert np.abs(width[key] - expected).max() <= 1, key
        means[key] = np.mean(
            [posemap.sigma_min[r, b] for r, b in zip(rows, best, strict=True) if b >= 0]
        )
    top = max(means.values())
    for key, mean in means.items():
        assert np.abs(sigma[key] - _viridis(mean / top)).max() <= 1, key


def test_the_cutaway_drops_exactly_the_near_half(posemap, server):
    y = posemap.arm.shoulder[1]
    whole = _by_position(map_scene(server, posemap, cutaway=False))
    cut = _by_position(map_scene(server, posemap))
    assert set(cut) == {key for key in whole if key[1] >= y - 1e-6}
    assert 0 < len(cut) < len(whole)
    assert all(np.array_equal(cut[key], whole[key]) for key in cut)


def test_the_cap_thins_the_grid_by_one_stride(posemap):
    full, _, _, stride = map_points(posemap, unreachable=True)
    assert stride == 1 and len(full) == 9 * 8 * 7
    points, _, _, stride = map_points(posemap, unreachable=True, max_points=100)
    axes = [axis[::stride] for axis in posemap.grid.axes]
    assert len(points) == math.prod(len(a) for a in axes) <= 100
    coarser = [axis[:: stride - 1] for axis in posemap.grid.axes]
    assert math.prod(len(a) for a in coarser) > 100
    for j in range(3):
        assert np.isin(points[:, j], axes[j]).all()


def test_bad_input_is_named(posemap, server, tmp_path):
    explicit = srsik.maps.compute(posemap.arm, posemap.grid.poses(0, 4), progress=False)
    with pytest.raises(InvalidParameterError, match="posemap"):
        map_scene(server, explicit)
    with pytest.raises(InvalidParameterError, match="posemap"):
        export_map_html(explicit, tmp_path / "x.html")
    with pytest.raises(InvalidParameterError, match="value"):
        map_scene(server, posemap, value="manipulability")
    with pytest.raises(InvalidParameterError, match="server_or_scene"):
        map_scene(object(), posemap)
    with pytest.raises(InvalidParameterError, match="cutaway"):
        map_scene(server, posemap, cutaway="yes")
    with pytest.raises(InvalidParameterError, match="max_points"):
        map_scene(server, posemap, max_points=0)
    with pytest.raises(InvalidParameterError, match="point_scale"):
        map_scene(server, posemap, point_scale=-1.0)
    with pytest.raises(SrsikError, match="q: expected shape"):
        map_scene(server, posemap, q=np.zeros(6))
    with pytest.raises(InvalidParameterError, match="path"):
        export_map_html(posemap, tmp_path / "missing" / "x.html")


def test_the_exported_map_draws_offline_in_chromium(posemap, tmp_path, browser):
    from PIL import Image

    path = export_map_html(posemap, tmp_path / "map.html", value="width")
    assert 0.5e6 < path.stat().st_size < 2e6
    page, problems, requests = open_page(browser, path.resolve().as_uri(), settle_ms=2_500)
    shot = page.screenshot()
    page.close()
    image = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).astype(int)[:-60, 40:]
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    # viridis's greens and teals (the reached positions): green above red, blue well present.
    viridis = (g > r + 40) & (b > 60) & (g > 80)
    assert viridis.sum() > 1500, viridis.sum()
    assert problems == []
    assert all(url.startswith(("file:", "data:", "blob:")) for url in requests), requests


def test_the_docs_snippet_runs(tmp_path, monkeypatch):
    text = (ROOT / "docs" / "maps.md").read_text()
    section = text.split("## 7. The map in the 3D viewer")[1]
    snippet = re.findall(r"```python\n(.*?)```", section, flags=re.DOTALL)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(snippet, "docs/maps.md", "exec"), {})
    assert (tmp_path / "iiwa14_map.html").stat().st_size > 0.5e6
