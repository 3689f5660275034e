"""The map figures and the example: what they draw is the map's per-position values, zero
beyond the arm's reach; the refusals."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import srsik
import srsik.maps
from srsik.exceptions import InvalidParameterError
from srsik.viewer.map_figures import map_projection_figure, map_slice_figure, position_values

ARM = srsik.SRSArm.kuka_iiwa14()
GRID = srsik.maps.pose_grid([-1.0, -1.0, -0.4], [1.0, 1.0, 1.4], shape=(9, 9, 9), orientations=6)
MAP = srsik.maps.compute(ARM, GRID, progress=False)


def _image(figure, panel: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.asarray(figure.axes[panel].images[0].get_array()).T


def test_the_slice_shows_the_share_reached_and_nothing_beyond_the_reach() -> None:
    figure = map_slice_figure(MAP, axis="y", value=0.0)
    reach, width = _image(figure, 0), _image(figure, 1)
    assert reach.shape == (9, 9) and width.shape == (9, 9)
    plane = GRID.positions.reshape(9, 9, 9, 3)[:, 4]  # y = 0
    ok = MAP.reachable.any(axis=1).reshape(9, 9, 9, 6)[:, 4]
    np.testing.assert_allclose(reach, ok.mean(axis=2))
    far = np.linalg.norm(plane - ARM.shoulder, axis=2) > ARM.outer_reach + ARM.d_wf
    assert far.any() and (reach[far] == 0).all() and (width[far] == 0).all()
    assert (width <= 2 * np.pi).all() and width.max() > 0.5 and 0 < reach.mean() < 1


def test_the_projection_is_the_maximum_of_the_slices() -> None:
    reach, width = position_values(MAP)
    figure = map_projection_figure(MAP, axis="z")
    np.testing.assert_allclose(_image(figure, 0), reach.max(axis=2))
    np.testing.assert_allclose(_image(figure, 1), width.max(axis=2))
    slices = [_image(map_slice_figure(MAP, axis="z", value=z), 1) for z in GRID.axes[2]]
    np.testing.assert_allclose(np.max(slices, axis=0), _image(figure, 1))


def test_bad_figure_arguments_are_named() -> None:
    with pytest.raises(InvalidParameterError, match="axis"):
        map_slice_figure(MAP, axis="w")
    with pytest.raises(InvalidParameterError, match="value"):
        map_slice_figure(MAP, axis="z", value=3.0)
    explicit = srsik.maps.compute(ARM, GRID.poses(0, 20), progress=False)
    with pytest.raises(InvalidParameterError, match="posemap"):
        map_projection_figure(explicit)
    with pytest.raises(InvalidParameterError, match="posemap"):
        map_slice_figure(np.zeros(3))  # type: ignore[arg-type]


def test_the_example_writes_its_figures(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = Path(__file__).resolve().parents[2] / "examples" / "workspace_map_iiwa14.py"
    spec = importlib.util.spec_from_file_location("workspace_map_iiwa14", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    posemap = module.main(points=5, orientations=3, out=str(tmp_path))
    assert len(posemap) == 375
    assert (tmp_path / "workspace_map_slice_y0.png").stat().st_size > 1000
    assert (tmp_path / "workspace_map_top.png").stat().st_size > 1000
    assert "reached by some branch inside the limits" in capsys.readouterr().out


def test_the_viewer_exports_the_map_and_placement_figures_on_use() -> None:
    import importlib

    import srsik.viewer

    for name in srsik.viewer.__all__:
        assert getattr(srsik.viewer, name) is not None, name  # every public name resolves
    maps = importlib.import_module("srsik.viewer.map_figures")
    placed = importlib.import_module("srsik.viewer.placement_figures")
    assert srsik.viewer.map_slice_figure is maps.map_slice_figure
    assert srsik.viewer.placement_score_figure is placed.placement_score_figure
    with pytest.raises(AttributeError):
        _ = srsik.viewer.no_such_figure
