"""Follow a wrist circle tangent to the outer workspace boundary at full speed (section V.B).

The positioning subchain of the paper's arm starts at q_p(0) = [143.973, -137.310, 0, 88.727]
deg; the wrist centre follows a circle of radius 0.4 m that touches the boundary r_s = d3 + d5
at gamma = 0. The path-factor rule passes the path's own radial speed divided by S4 (eqs.
24-25), so the 1/S4 pole cancels and the wrist crosses the singular configuration tangentially
with no slow-down (scale b = 1) while S4 changes sign.

Run:  python examples/tangent_circle.py
"""

from __future__ import annotations

import numpy as np

import srsik


def main(duration: float = 10.0, dt: float = 2e-3) -> srsik.Trajectory:
    arm = srsik.SRSArm.paper()
    path = srsik.CircularWristPath(arm, radius=0.4, duration=duration, s4_sign=-1)
    solver = srsik.PositioningSolver(arm, rule="path_factor")
    q0 = np.radians([143.973, -137.310, 0.0, 88.727])

    run = srsik.simulate(solver, q0, path, duration, dt)

    deviation = srsik.motion.metrics.wrist_path_deviation(run, path)
    print(
        "S4 = 0 crossings (s):",
        ", ".join(f"{t:.3f}" for t in srsik.motion.metrics.crossing_times(run)),
    )
    print(f"scale b between {run.scale.min():.3f} and {run.scale.max():.3f}")
    print(
        f"wrist speed at the crossing: {srsik.motion.metrics.speed_at_crossings(run)[0]:.5f} m/s "
        f"(commanded {np.linalg.norm(path.velocity(1.0)):.5f} m/s)"
    )
    print(
        f"largest distance from the circle: {deviation.max():.2e} m "
        f"(the printed q_p(0) starts {deviation[0]:.2e} m off it)"
    )
    return run


if __name__ == "__main__":
    main()
