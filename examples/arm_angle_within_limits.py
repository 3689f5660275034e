"""Keep the KUKA iiwa 14's arm angle inside its feasible interval while the flange moves.

From q0, command a constant flange twist (0.1 m/s and 0.2 rad/s) for 3 s with the
SingularityConsistentSolver and the iiwa 14's real joint limits, twice:

* with the default joint-limit policy (a self-motion gradient away from the limits, the rates
  bounded towards them): joint 7 runs onto its limit and stays there;
* with ``srsik.position_ik.ArmAngleInterval``: at every step the exact feasible arm-angle
  intervals of the current pose (``srsik.feasible_arm_angles``) give the target, psi at least
  ``margin`` inside its interval, and the solver swivels the elbow at the requested rate
  (``solve(q, twist, arm_angle_rate=...)``), the flange still moving exactly.

Prints, for both runs, the smallest distance of any joint from its limits, the time spent within
1e-3 rad of a limit, the directional errors of the flange motion, its distance from the
commanded curve and the arm angle over time.

Run:  python examples/arm_angle_within_limits.py
"""

from __future__ import annotations

import numpy as np

import srsik
from srsik.motion.metrics import directional_errors, twist_path_deviation
from srsik.position_ik import ArmAngleInterval

#: A start and a twist found by a seeded search over the iiwa 14 (docs/derivation.md, section
#: "Keeping the arm angle inside its feasible interval").
Q0 = np.array([1.526, 0.387, 1.289, -0.464, 0.181, -0.891, 2.122])
TWIST = np.array([0.093, -0.006, -0.036, 0.033, -0.043, 0.193])
#: Within this of a limit (rad) a joint counts as at it.
AT_LIMIT = 1e-3


def figures(arm: srsik.SRSArm, run: srsik.Trajectory, command: srsik.ConstantTwist) -> dict:
    """What the run did: limit distances, time at a limit, flange errors, psi over time."""
    distance = np.minimum(run.q - arm.lower_limits, arm.upper_limits - run.q)
    nearest = distance.min(axis=1)
    errors = directional_errors(run)
    position, orientation = twist_path_deviation(run, command)
    return {
        "completed": run.completed,
        "min_distance": float(nearest.min()),
        "joint": int(np.argmin(distance.min(axis=0))) + 1,
        "time_at_limit": float(np.diff(run.time)[nearest[:-1] < AT_LIMIT].sum()),
        "linear_error": errors["linear"].max_against_scaled,
        "angular_error": errors["angular"].max_against_scaled,
        "position_deviation": float(position.max()),
        "orientation_deviation": float(orientation.max()),
        "scale": (float(run.scale.min()), float(run.scale.max())),
        "psi": np.unwrap([srsik.arm_angle(arm, q) for q in run.q]),
    }


def runs(duration: float = 3.0, dt: float = 5e-3) -> tuple[dict, dict]:
    """Both runs' :func:`figures`: the default policy, then the interval policy."""
    arm = srsik.SRSArm.kuka_iiwa14()
    command = srsik.ConstantTwist(TWIST)
    policy = ArmAngleInterval(arm, margin=0.5, gain=10.0)
    results = []
    for commanded in (command, policy.command(command)):
        solver = srsik.SingularityConsistentSolver(arm)  # its default LimitPolicy
        run = srsik.simulate(solver, Q0, commanded, duration, dt, progress=False)
        results.append(figures(arm, run, command))
    return results[0], results[1]


def main(duration: float = 3.0, dt: float = 5e-3) -> tuple[dict, dict]:
    default, interval = runs(duration, dt)
    step = max(1, round(0.5 / dt))
    for name, result in (("default limit policy", default), ("ArmAngleInterval", interval)):
        print(f"{name}:")
        print(
            f"  closest to a limit: {result['min_distance']:.2e} rad (joint {result['joint']}), "
            f"{result['time_at_limit']:.3f} s within {AT_LIMIT:g} rad of a limit"
        )
        print(
            f"  directional error: linear {result['linear_error']:.1e} rad, angular "
            f"{result['angular_error']:.1e} rad; off the commanded curve "
            f"{result['position_deviation']:.1e} m, {result['orientation_deviation']:.1e} rad; "
            f"scale b in [{result['scale'][0]:.3f}, {result['scale'][1]:.3f}]"
        )
        psi = ", ".join(f"{x:.3f}" for x in result["psi"][::step])
        print(f"  psi every 0.5 s (rad): {psi}")
    return default, interval


if __name__ == "__main__":
    main()
