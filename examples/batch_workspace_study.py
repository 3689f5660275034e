"""Many configurations at once: how often does a radial flange motion run at full speed?

Samples configurations of the KUKA iiwa 14 inside its joint limits, commands at each the same
speed radially away from the shoulder (the motion that meets the elbow singularity), and solves
them all with one ``solve_batch`` call. It reports how the applied scale b is distributed (1:
full speed; |b| < 1: inside the singular region or slowed by a joint limit; b < 0: reflected)
and checks a few rows against single ``solve`` calls. Every row is a start, so by default
(``elbow_sign=None``) each row moves forwards on the elbow branch it is on; a solver fixed to one
branch (``elbow_sign=+1``) runs about half of them reflected, the motion that a fixed branch
would give a robot that starts on the other one.

Run: ``python examples/batch_workspace_study.py [count]``.
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

import srsik


def main(count: int = 100_000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Returns the scales of every row by default and on a fixed branch (+1)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    solver = srsik.SingularityConsistentSolver(arm, n=2)
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.9 * arm.lower_limits, 0.9 * arm.upper_limits, (count, 7))
    # 0.1 m/s of the flange away from the shoulder, no rotation (world frame).
    radial = arm.fk_batch(q)[:, :3, 3] - arm.shoulder
    twists = np.zeros((count, 6))
    twists[:, :3] = 0.1 * radial / np.linalg.norm(radial, axis=1)[:, None]

    solver.solve_batch(q[:10], twists[:10])  # loads (or compiles) the kernel
    started = time.perf_counter()
    qdot, scale = solver.solve_batch(q, twists)
    seconds = time.perf_counter() - started

    print(f"{count} configurations solved in {seconds * 1e3:.1f} ms ({count / seconds:.3g} per s)")
    full = np.isclose(scale, 1.0, rtol=0.0, atol=1e-12)
    print(f"full speed (b = 1): {full.mean():.1%}")
    print(f"slowed (0 <= b < 1): {((scale >= 0.0) & ~full).mean():.1%}")
    print(f"reflected (b < 0): {(scale < 0.0).mean():.1%}")
    print(f"largest joint rate: {np.abs(qdot).max():.3g} rad/s")
    for i in rng.choice(count, 5, replace=False):  # the batch is solve(), row by row
        solver.start(q[i])  # each row is a start
        single = solver.solve(q[i], twists[i])
        assert np.array_equal(single.qdot, qdot[i]) and single.scale == scale[i]
    print("5 random rows equal single solves")

    fixed = srsik.SingularityConsistentSolver(arm, n=2, elbow_sign=+1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", srsik.exceptions.ReversalWarning)  # expected here
        _, fixed_scale = fixed.solve_batch(q, twists)
    print(f"with elbow_sign=+1 for every row: reflected (b < 0) {(fixed_scale < 0.0).mean():.1%}")
    return scale, fixed_scale


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
