"""The README section proposed for workspace maps: its snippet runs as it is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

SNIPPET = """
import srsik
import srsik.maps

arm = srsik.SRSArm.kuka_iiwa14()
grid = srsik.maps.pose_grid([-1, -1, -0.4], [1, 1, 1.4], step=0.2, orientations=16)
posemap = srsik.maps.compute(arm, grid, store="iiwa14-map.zarr")   # resumes if killed

posemap.reachable      # (N, 8) bool: per pose and branch, reached inside the limits
posemap.widest         # (N, 8) rad: the widest feasible arm-angle interval
posemap.arm_angle      # (N, 8) rad: its middle, the best arm angle
posemap.sigma_min      # (N, 8): smallest singular value of the Jacobian there
posemap.best_branch    # (N,) index into srsik.position_ik.BRANCHES, -1: unreachable
again = srsik.maps.open("iiwa14-map.zarr")                          # later, or elsewhere
"""


def test_the_maps_snippet_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(SNIPPET, "README.md", "exec"), namespace)
    posemap, again = namespace["posemap"], namespace["again"]
    assert len(posemap) == 11 * 11 * 10 * 16
    assert posemap.reachable.shape == (len(posemap), 8)
    assert np.array_equal(again.best_branch, posemap.best_branch)
    assert 0 < posemap.reachability.mean() < 1
