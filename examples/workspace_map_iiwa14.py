"""A workspace map of the KUKA iiwa 14 with its joint limits: where it reaches a grid of TCP
positions in 16 near-uniform orientations, with how much arm-angle freedom, and its pictures.

    python examples/workspace_map_iiwa14.py              # writes workspace_map_*.png here
    python examples/workspace_map_iiwa14.py --store map.zarr   # resumable, reopened later

``srsik.maps.compute`` runs the exact feasible arm-angle sets of all eight branches of every
pose (``docs/maps.md``); the figures show per position the share of orientations reached and
the mean widest arm-angle interval of the best branch.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

import numpy as np

import srsik.maps
from srsik.viewer.map_figures import map_projection_figure, map_slice_figure


def main(points: int = 15, orientations: int = 16, out: str = ".", store: str | None = None):
    """Compute the map, print a summary, write the figures; returns the map."""
    arm = srsik.SRSArm.kuka_iiwa14()
    grid = srsik.maps.pose_grid(
        [-1.0, -1.0, -0.4], [1.0, 1.0, 1.4], shape=(points,) * 3, orientations=orientations
    )
    posemap = srsik.maps.compute(arm, grid, store=store, progress=store is not None)
    reached = posemap.reachability
    print(f"{len(posemap)} poses ({grid.shape[:3]} positions x {orientations} orientations)")
    print(f"reached by some branch inside the limits: {reached.mean():.1%}")
    best = posemap.best_branch[reached]
    widest = posemap.widest[np.flatnonzero(reached), best]
    print(f"widest arm-angle interval of the best branch: median {np.median(widest):.2f} rad")
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, figure in (
        ("workspace_map_slice_y0.png", map_slice_figure(posemap, axis="y", value=0.0)),
        ("workspace_map_top.png", map_projection_figure(posemap, axis="z")),
    ):
        figure.savefig(folder / name, dpi=110)
        written.append(folder / name)
    print("figures: " + ", ".join(str(path) for path in written))
    return posemap


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=15, help="grid points per axis")
    parser.add_argument("--orientations", type=int, default=16)
    parser.add_argument("--out", default=".", help="folder of the figures")
    parser.add_argument("--store", default=None, help="a Zarr store to write (and resume)")
    arguments = parser.parse_args()
    main(arguments.points, arguments.orientations, arguments.out, arguments.store)
