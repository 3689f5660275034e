"""Time per RK4 step of srsik.PathFollower: its compiled step against its Python path.

One RK4 step is the rates at the sample (k1) and the step's three further stages, each the
path's pose and tangent, the flange pose, the pose error, the command and the solve. Both are
timed in the same run on the same follower (the Python path: the compiled rates switched off),
at states sampled from a run along each shipped kind of flange path (a line, an arc, a spline,
two joined lines), outside and inside the tangent windows; then whole runs, per sample.
The ratio is Python / compiled (higher: the compiled step is faster). Prints the machine's
load (os.getloadavg) before and after: on a shared machine the times vary with it.

    python benchmarks/bench_follow.py                    # 200 states, best of 5
    python benchmarks/bench_follow.py --states 20 --repeats 2 --duration 0.05
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import srsik  # noqa: F401
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from srsik.motion.following import PathFollower
from srsik.motion.modes import FollowMode, Phase
from srsik.reproduce.cases import report_cases

#: The report's cases timed, one per kind of shipped path.
CASES = {
    "line (StraightPath)": "inner_tangent_line",
    "arc (ArcPath)": "tangent_circle_2",
    "spline (SplinePath)": "tangent_spline",
    "two lines (CompositePath)": "corner_pass",
}


def states(follower: PathFollower, q0: np.ndarray, duration: float, dt: float, count: int):
    """(x, mode) pairs from a run: up to ``count`` samples outside the windows (the SC rule)
    and up to ``count`` inside them (the path factor)."""
    run = follower.run(q0, duration, dt, progress=False)
    branch = 1 if run.elbow_index[0] > 0.0 else -1  # the start's, which a window keeps
    outside, inside = [], []
    for q, s, s4, factor, b in zip(
        run.q, run.s, run.elbow_index, run.path_factor, run.scale, strict=True
    ):
        x = np.append(q, s)
        if not factor and b > 0.0:  # forwards on the branch the arm is on
            outside.append((x, FollowMode(branch=1 if s4 > 0.0 else -1)))

        window = next((w for w in follower.windows if w.contains(s)), None)
        if factor and window is not None:
            sigma = window.sign_after(s, s4, branch)
            inside.append((x, FollowMode(branch, Phase.TANGENT, window, sigma=sigma)))
    pick = [
        [group[i] for i in np.linspace(0, len(group) - 1, min(count, len(group))).astype(int)]
        for group in (outside, inside)
    ]
    return pick[0] if len(outside) else [], pick[1] if len(inside) else []


def per_step(follower: PathFollower, pairs, h: float, repeats: int) -> float:
    """Best-of-``repeats`` mean time (us) of one RK4 step (k1, then the step) over ``pairs``."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for x, mode in pairs:
            follower._rk4(x, h, follower._derivative(x, mode), mode)
        best = min(best, (time.perf_counter() - start) / len(pairs))
    return best * 1e6


def both(follower: PathFollower, measure: Callable[[], float]) -> tuple[float, float]:
    """(Python path, compiled) of ``measure`` on the same follower."""
    compiled = measure()
    kept, follower._compiled = follower._compiled, None
    try:
        python = measure()
    finally:
        follower._compiled = kept
    return python, compiled


def measure(label: str, case, args: argparse.Namespace) -> list[tuple[str, float, float]]:
    """The table's rows of one case: one RK4 step on each rule, and a whole run per sample."""
    follower, rows = case.follower(), []
    outside, inside = states(follower, case.q0, case.duration, case.dt, args.states)
    for rule, pairs in (("SC rule", outside), ("window", inside)):
        if pairs:
            timing = both(follower, lambda p=pairs: per_step(follower, p, case.dt, args.repeats))
            rows.append((f"{label}, {rule}, one RK4 step", *timing))
    duration = case.duration if args.duration is None else args.duration
    samples = int(round(duration / case.dt)) + 1

    def whole_run() -> float:
        start = time.perf_counter()
        follower.run(case.q0, duration, case.dt, progress=False)
        return (time.perf_counter() - start) / samples * 1e6

    rows.append((f"{label}, whole run, per sample", *both(follower, whole_run)))
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=200, help="states per case and rule")
    parser.add_argument("--repeats", type=int, default=5, help="best of this many passes")
    parser.add_argument("--duration", type=float, default=None, help="whole runs' length, s")
    args = parser.parse_args(argv)
    cases = {c.key: c for c in report_cases()}
    before = os.getloadavg()
    rows = []
    for label, key in CASES.items():
        rows += measure(label, cases[key], args)
    after = os.getloadavg()
    print("PathFollower: time per RK4 step (all four stages), compiled against the Python path")
    print(f"load average (1, 5, 15 min) before: {before[0]:.2f} {before[1]:.2f} {before[2]:.2f}")
    print(f"{'what':<52} {'Python us':>10} {'compiled us':>12} {'ratio':>7}")
    for what, python, compiled in rows:
        print(f"{what:<52} {python:>10.1f} {compiled:>12.1f} {python / compiled:>6.1f}x")
    print(f"load average (1, 5, 15 min) after: {after[0]:.2f} {after[1]:.2f} {after[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
