"""Time per call of the position-level IK (srsik.position_ik) on random iiwa 14 poses.

The poses are random reachable ones of the KUKA iiwa 14 with its limits; the baselines, measured
in the same run, are the feasible arm-angle set found by sampling 73 and 2048 arm angles with
srsik's own ``ik`` (one call per sample, a sample kept when every joint is inside its limits).

    python benchmarks/bench_ik.py                  # the table
    python benchmarks/bench_ik.py --poses 64 --blocks 200 --batch 100000 --feasible-batch 10000

Each row is timed in blocks (a block calls the function once per pose of a cycle of poses, or
once on the whole batch); the table gives the median and the 90th percentile of the time per
call over the blocks, and the ratio of the median to that of the 73-sample scan. The machine's
load average (``os.getloadavg``) is printed before and after: the machine is shared, and the
figures move with its load.
"""

from __future__ import annotations

import argparse
import math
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

from srsik import position_ik as ik_module
from srsik._kernels import available


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def reachable_cases(
    arm: srsik.SRSArm, count: int, seed: int
) -> list[tuple[np.ndarray, float, tuple[int, int, int]]]:
    """(pose, arm angle, branch) of random configurations inside the limits."""
    rng = np.random.default_rng(seed)
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    cases = []
    while len(cases) < count:
        q = rng.uniform(lower, upper)
        try:
            cases.append((arm.fk(q), ik_module.arm_angle(arm, q), ik_module.branch(arm, q)))
        except srsik.SrsikError:  # an undefined arm angle or sign: draw again
            continue
    return cases


def sampled_feasible_set(
    arm: srsik.SRSArm, pose: np.ndarray, branch: tuple[int, int, int], samples: int
) -> list[float]:
    """The baseline: the sampled arm angles at which ``ik`` is inside the limits."""
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    kept = []
    for psi in np.linspace(-math.pi, math.pi, samples):
        try:
            q = ik_module.ik(arm, pose, float(psi), branch)
        except srsik.SrsikError:
            continue
        if np.all((q >= lower) & (q <= upper)):
            kept.append(float(psi))
    return kept


def time_blocks(call: Callable[[int], object], calls: int, blocks: int) -> np.ndarray:
    """Seconds per call of each block of ``calls`` calls (call(k) for k = 0 .. calls-1)."""
    call(0)  # warm-up (compilation, caches)
    out = np.empty(blocks)
    for b in range(blocks):
        start = time.perf_counter()
        for k in range(calls):
            call(k)
        out[b] = (time.perf_counter() - start) / calls
    return out


def _backends() -> list[str]:
    return ["numpy", "compiled"] if available() else ["numpy"]


def rows(arm: srsik.SRSArm, cases: list, args: argparse.Namespace) -> list[tuple[str, np.ndarray]]:
    """(name, seconds per call over the blocks) of every row of the table."""
    n = len(cases)

    def pick(k: int) -> tuple[np.ndarray, float, tuple[int, int, int]]:
        return cases[k % n]

    table = []
    scan_blocks = max(5, args.blocks // 10)
    for samples, blocks in ((73, scan_blocks), (2048, max(3, scan_blocks // 4))):
        seconds = time_blocks(
            lambda k, s=samples: sampled_feasible_set(arm, pick(k)[0], pick(k)[2], s),
            min(n, 8),
            blocks,
        )
        table.append((f"baseline: {samples}-sample arm-angle scan with ik (auto)", seconds))
    for backend in _backends():
        options = {"backend": backend}
        table.append(
            (
                f"ik, one branch ({backend})",
                time_blocks(
                    lambda k, o=options: ik_module.ik(arm, pick(k)[0], pick(k)[1], pick(k)[2], **o),
                    n,
                    args.blocks,
                ),
            )
        )
        table.append(
            (
                f"ik_all, eight branches ({backend})",
                time_blocks(
                    lambda k, o=options: ik_module.ik_all(arm, pick(k)[0], pick(k)[1], **o),
                    n,
                    args.blocks,
                ),
            )
        )
        table.append(
            (
                f"feasible_arm_angles, one branch ({backend})",
                time_blocks(
                    lambda k, o=options: ik_module.feasible_arm_angles(
                        arm, pick(k)[0], pick(k)[2], **o
                    ),
                    n,
                    max(5, args.blocks // 4),
                ),
            )
        )
    batch = [cases[k % n] for k in range(args.batch)]
    poses = np.array([c[0] for c in batch])
    psi = np.array([c[1] for c in batch])
    settings = [("numpy", None)]
    if available():
        settings += [("compiled", 1), ("compiled", 2), ("compiled", None)]
    for backend, threads in settings:
        options = (
            {"backend": backend} if threads is None else {"backend": backend, "threads": threads}
        )
        seconds = time_blocks(
            lambda k, o=options: ik_module.ik_batch(arm, poses, psi, (1, 1, 1), **o),
            1,
            max(5, args.blocks // 20),
        )
        how = backend if backend == "numpy" else f"{backend}, threads {threads or 'auto'}"
        table.append((f"ik_batch, per pose, N = {args.batch} ({how})", seconds / args.batch))
    for backend, threads in settings:
        if threads is None and backend == "compiled":
            continue
        options = {"backend": backend, "threads": threads}
        how = backend if backend == "numpy" else f"{backend}, threads {threads}"
        seconds = time_blocks(
            lambda k, o=options: ik_module.ik_all_batch(arm, poses, psi, **o),
            1,
            max(5, args.blocks // 20),
        )
        table.append((f"ik_all_batch, per pose, N = {args.batch} ({how})", seconds / args.batch))
    few = poses[: args.feasible_batch]
    if len(few) < args.feasible_batch:
        few = np.array([cases[k % n][0] for k in range(args.feasible_batch)])
    for backend, threads in settings:
        if threads is None and backend == "compiled":
            continue
        options = {"backend": backend, "threads": threads}
        how = backend if backend == "numpy" else f"{backend}, threads {threads}"
        seconds = time_blocks(
            lambda k, o=options: ik_module.feasible_arm_angles_batch(arm, few, (1, 1, 1), **o),
            1,
            max(5, args.blocks // 20),
        )
        name = f"feasible_arm_angles_batch, per pose, N = {len(few)} ({how})"
        table.append((name, seconds / len(few)))
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=64, help="random reachable poses")
    parser.add_argument("--blocks", type=int, default=200, help="timed blocks per row")
    parser.add_argument("--batch", type=int, default=100_000, help="poses of the batch rows")
    parser.add_argument(
        "--feasible-batch",
        type=int,
        default=10_000,
        help="poses of the feasible_arm_angles_batch rows",
    )
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    import numpy

    versions = f"Python {platform.python_version()}, NumPy {numpy.__version__}"
    if available():
        import numba

        versions += f", numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads)"
    print(f"srsik {srsik.__version__}; {versions}")
    print(f"{platform.platform()}; {_cpu()}; {os.cpu_count()} CPUs")
    arm = srsik.SRSArm.kuka_iiwa14()
    cases = reachable_cases(arm, args.poses, args.seed)
    before = os.getloadavg()
    table = rows(arm, cases, args)
    after = os.getloadavg()
    print(f"KUKA iiwa 14 with its limits, {len(cases)} random reachable poses")
    print("load average (1, 5, 15 min): before " + ", ".join(f"{x:.2f}" for x in before))
    print("                             after  " + ", ".join(f"{x:.2f}" for x in after))
    reference = float(np.median(table[0][1]))
    print()
    print("| call | median us | p90 us | median / 73-sample scan |")
    print("| --- | ---: | ---: | ---: |")
    for name, seconds in table:
        median, p90 = float(np.median(seconds)), float(np.percentile(seconds, 90))
        print(f"| {name} | {median * 1e6:.3g} | {p90 * 1e6:.3g} | {median / reference:.3g} |")
    for name, seconds in table:
        if "_batch" in name:
            print(f"{name}: {1.0 / float(np.median(seconds)) / 1e6:.3g} M poses/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
