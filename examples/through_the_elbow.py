"""Drive the paper's arm through the elbow singularity with a constant flange twist.

Experiment A of the paper's section V: from q(0) = [70, 20, 20, 50, 50, 20, 0] deg, command
0.4 m/s along base +y and 0.2 rad/s about base +x, and integrate with RK4 for 10 s. Prints every
time S4 changes sign, the largest directional error, how far the flange strays from the
commanded line (forward kinematics of the integrated joint angles) and the peak joint rate.

Run:  python examples/through_the_elbow.py
"""

from __future__ import annotations

import numpy as np

import srsik


def main(duration: float = 10.0, dt: float = 2e-3) -> srsik.Trajectory:
    arm = srsik.SRSArm.paper()
    solver = srsik.SingularityConsistentSolver(arm, n=2)
    command = srsik.ConstantTwist([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])
    q0 = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])

    run = srsik.simulate(solver, q0, command, duration, dt)

    crossings = srsik.motion.metrics.crossing_times(run)
    errors = srsik.motion.metrics.directional_errors(run)  # linear and angular parts
    worst = max(error.max_against_scaled for error in errors.values())
    position, orientation = srsik.motion.metrics.twist_path_deviation(run, command)
    print("S4 = 0 crossings (s):", ", ".join(f"{t:.3f}" for t in crossings))
    print(f"largest directional error: {worst:.1e} rad (against scale * command)")
    print(
        f"largest distance from the commanded line: {position.max():.1e} m, "
        f"{orientation.max():.1e} rad"
    )
    print(f"peak joint rate: {np.abs(run.qdot).max():.2f} rad/s")
    return run


if __name__ == "__main__":
    main()
