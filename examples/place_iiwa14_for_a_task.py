"""Place a KUKA iiwa 14 on the floor for a task: where to put its base (x, y, yaw) so that one
branch runs the whole task with the widest margins.

The task is a flange path in the task frame (a straight line 0.4 m across a table at
z = 0.35 m, the tool pointing down, then an arc back). The candidate bases are a grid over x, y
and yaw; `srsik.maps.placement.place` scores each on the exact feasible arm-angle sets of
every task sample, chained on one branch, then refines the best with Nelder-Mead. The 73-sample
baseline (the closed form at 73 arm angles per pose and branch) runs on the same grid.

Prints the chosen base, its margins and both methods' best scores and times; writes
`placement_margins.png` (the margins along the task) and `placement_scores.png` (the score over
the grid) to the folder given by --out.

Run:  python examples/place_iiwa14_for_a_task.py --out placement-figures
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

import srsik
from srsik.maps.placement import BASELINE_SAMPLES, base_grid, place
from srsik.paths.flange import ArcPath, CompositePath, StraightPath
from srsik.viewer.placement_figures import placement_margins_figure, placement_score_figure


def task() -> CompositePath:
    """A line across the table and an arc back, the tool pointing down (task frame, m)."""
    down = np.diag([1.0, -1.0, -1.0, 1.0])
    start, end = down.copy(), down.copy()
    start[:3, 3] = [0.55, -0.2, 0.35]
    end[:3, 3] = [0.55, 0.2, 0.35]
    line = StraightPath(start, end)
    arc = ArcPath(end, center=[0.55, 0.0, 0.35], axis=[0.0, 0.0, 1.0], angle=math.pi)
    return CompositePath([line, arc])


def main(argv: list[str] | None = None) -> srsik.maps.placement.Placement:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("placement-figures"))
    parser.add_argument("--grid", type=int, default=7, help="grid points along x and y")
    parser.add_argument("--samples", type=int, default=40, help="task samples")
    options = parser.parse_args(argv)
    arm = srsik.SRSArm.kuka_iiwa14()
    n = options.grid
    grid = base_grid(
        np.linspace(-0.3, 0.3, n), np.linspace(-0.3, 0.3, n), np.radians(range(0, 360, 45))
    )
    began = time.perf_counter()
    chosen = place(arm, task(), grid, samples=options.samples)
    exact_time = time.perf_counter() - began
    began = time.perf_counter()
    baseline = place(
        arm, task(), grid, samples=options.samples, sampled=BASELINE_SAMPLES, refine=False
    )
    sampled_time = time.perf_counter() - began
    yaw = math.atan2(chosen.base[1, 0], chosen.base[0, 0])
    print(f"{len(grid)} candidate bases, {options.samples} task samples")
    print(
        f"chosen base x {chosen.base[0, 3]:.3f} m, y {chosen.base[1, 3]:.3f} m, yaw {yaw:.3f} rad,"
        f" branch {chosen.branch}, score {chosen.score:.3f} (refined: {chosen.refined})"
    )
    if chosen.margins is not None:
        m = chosen.margins
        print(
            f"worst arc width {m.width.min():.3f} rad, elbow |S4| {m.elbow.min():.3f},"
            f" limit margin {m.limits.min():.3f}"
        )
    print(
        f"exact grid best {chosen.table.scores.max():.3f} + refinement in {exact_time:.2f} s;"
        f" {BASELINE_SAMPLES}-sample grid best {baseline.score:.3f} in {sampled_time:.2f} s"
    )
    options.out.mkdir(parents=True, exist_ok=True)
    placement_margins_figure(chosen, title="iiwa 14 for a line and an arc").savefig(
        options.out / "placement_margins.png", dpi=100
    )
    placement_score_figure(chosen).savefig(options.out / "placement_scores.png", dpi=100)
    print(f"figures in {options.out}")
    return chosen


if __name__ == "__main__":
    main()
