"""Time per cycle of the streaming servo (srsik.Servo.step) against the solver's own solve.

The iiwa 14 with its limits runs a scripted teleoperation signal (slow sinusoids on every
twist component) at 1 kHz; the configurations and twists of that run are replayed through
each call. The baseline, measured in the same run, is ``SingularityConsistentSolver.solve``
(compiled) on the same (q, twist) pairs; a servo step includes it, the hold rule, the time
scaling, the braking bounds, the Euler step and the status. The slide row replays a run
sliding along the elbow hold (every cycle an ``ELBOW_SLIDE``: the TCP pose, the cut and a
second solve).

    python benchmarks/bench_servo.py                 # the table
    python benchmarks/bench_servo.py --cycles 2000 --blocks 100

Each row is timed in blocks of ``--cycles`` calls; the table gives the median and the 90th
percentile of the time per call over the blocks and the ratio of the median to the solve's.
The machine's load average (``os.getloadavg``) is printed before and after: the machine is
shared, and the figures move with its load.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

from srsik._kernels import available

ARM = srsik.SRSArm.kuka_iiwa14()
Q0 = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
DT = 0.001


def signal(cycles: int, seed: int) -> np.ndarray:
    """(cycles, 6) twists: slow sinusoids, 0.1-0.8 Hz, up to 0.2 m/s and 0.4 rad/s."""
    rng = np.random.default_rng(seed)
    t = np.arange(cycles)[:, None] * DT
    amplitude = np.array([0.2, 0.2, 0.2, 0.4, 0.4, 0.4])
    return amplitude * np.sin(2 * np.pi * rng.uniform(0.1, 0.8, 6) * t + rng.uniform(0, 6, 6))


def recorded(backend: str, twists: np.ndarray) -> np.ndarray:
    """The configurations (cycles, 7) of a servo run with these twists."""
    servo = srsik.Servo(srsik.SingularityConsistentSolver(ARM, backend=backend), DT)
    q, rows = Q0.copy(), []
    for twist in twists:
        rows.append(q)
        q = servo.step(q, twist).q_next.copy()
    return np.array(rows)


def held_slide(backend: str, cycles: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(q (cycles, 7), twists (cycles, 6)) of a servo run sliding along the elbow hold: pushed
    out to the hold (n = 4, the hold at |q4| = 0.1 rad), then sideways at 0.15 m/s with
    4 mm/s outwards and 1 mm/s of noise, every cycle an ``ELBOW_SLIDE``."""
    servo = srsik.Servo(srsik.SingularityConsistentSolver(ARM, n=4, backend=backend), DT)
    rng = np.random.default_rng(seed)

    def outwards(q: np.ndarray) -> np.ndarray:
        d = ARM.wrist_center(q) - ARM.shoulder
        return d / np.linalg.norm(d)

    q = Q0.copy()
    for _ in range(1500):
        q = servo.step(q, np.r_[0.2 * outwards(q), 0.0, 0.0, 0.0]).q_next.copy()
    qs, twists = [], []
    for _ in range(cycles):
        d = outwards(q)
        side = np.cross([0.0, 0.0, 1.0], d)
        v = 0.15 * side / np.linalg.norm(side) + 0.004 * d + rng.normal(0.0, 1e-3, 3)
        qs.append(q)
        twists.append(np.r_[v, 0.0, 0.0, 0.0])
        q = servo.step(q, twists[-1]).q_next.copy()
    return np.array(qs), np.array(twists)


def time_rows(
    calls: list[tuple[str, Callable[[int], object], int]], count: int, blocks: int
) -> list[tuple[str, np.ndarray]]:
    """Seconds per call of each row, per block of ``count`` calls (call(k), k < count). The
    rows take turns block by block, so that a change of the machine's load reaches them all;
    a row with a ``stride`` s > 1 is timed only in every s-th round (the slow ones)."""
    for _, call, _ in calls:
        call(0)  # warm-up: compilation or cache load outside the timing
    seconds: list[list[float]] = [[] for _ in calls]
    for b in range(blocks):
        for row, (_, call, stride) in enumerate(calls):
            if b % stride:
                continue
            start = time.perf_counter()
            for k in range(count):
                call(k)
            seconds[row].append((time.perf_counter() - start) / count)
    return [(name, np.array(s)) for (name, _, _), s in zip(calls, seconds, strict=True)]


def rows(args: argparse.Namespace) -> list[tuple[str, np.ndarray]]:
    backend = "compiled" if available() else "numpy"
    twists = signal(args.cycles, args.seed)
    qs = recorded(backend, twists)
    solver = srsik.SingularityConsistentSolver(ARM, backend=backend)

    def make(**options) -> srsik.Servo:
        return srsik.Servo(srsik.SingularityConsistentSolver(ARM, backend=backend), DT, **options)

    world, tool = make(), make(frame="tool", reference_point=[0.0, 0.0, 0.1])
    kept, held = make(timeout=1e9), make()
    kept.step(Q0, twists[0])
    dls = srsik.Servo(srsik.DampedLeastSquaresSolver(ARM, backend=backend), DT)
    reference = srsik.Servo(srsik.SingularityConsistentSolver(ARM, backend="numpy"), DT)
    slide_q, slide_twists = held_slide(backend, args.cycles, args.seed)
    slider = srsik.Servo(srsik.SingularityConsistentSolver(ARM, n=4, backend=backend), DT)
    calls = [
        (f"solver.solve ({backend}, baseline)", lambda k: solver.solve(qs[k], twists[k]), 1),
        (f"servo.step, world frame ({backend})", lambda k: world.step(qs[k], twists[k]), 1),
        (
            f"servo.step, tool frame, offset point ({backend})",
            lambda k: tool.step(qs[k], twists[k]),
            1,
        ),
        (f"servo.step(q, None), command kept ({backend})", lambda k: kept.step(qs[k], None), 1),
        (f"servo.step, DLS baseline solver ({backend})", lambda k: dls.step(qs[k], twists[k]), 1),
        (
            f"servo.step, sliding along the hold, ELBOW_SLIDE ({backend})",
            lambda k: slider.step(slide_q[k], slide_twists[k]),
            1,
        ),
        (
            f"servo.step, arm_angle_rate=0 ({backend} servo, numpy arm-angle solve)",
            lambda k: held.step(qs[k], twists[k], arm_angle_rate=0.0),
            10,
        ),
        ("servo.step, numpy reference", lambda k: reference.step(qs[k], twists[k]), 10),
    ]
    return time_rows(calls, args.cycles, args.blocks)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=1000, help="calls per timed block")
    parser.add_argument("--blocks", type=int, default=50, help="timed blocks per row")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    versions = f"Python {platform.python_version()}, NumPy {np.__version__}"
    if available():
        import numba

        versions += f", numba {numba.__version__}"
    print(f"srsik {srsik.__version__}; {versions}; {platform.platform()}; {os.cpu_count()} CPUs")
    before = os.getloadavg()
    table = rows(args)
    after = os.getloadavg()
    print(f"KUKA iiwa 14 with its limits, 1 kHz, {args.cycles} cycles per block")
    print("load average (1, 5, 15 min): before " + ", ".join(f"{x:.2f}" for x in before))
    print("                             after  " + ", ".join(f"{x:.2f}" for x in after))
    baseline = float(np.median(table[0][1]))
    print()
    print("| call | median us | p90 us | median / solve |")
    print("| --- | ---: | ---: | ---: |")
    for name, seconds in table:
        median, p90 = float(np.median(seconds)), float(np.percentile(seconds, 90))
        print(f"| {name} | {median * 1e6:.3g} | {p90 * 1e6:.3g} | {median / baseline:.3g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
