"""Where two threads start to pay for ``solve_batch``: threads=2 against threads=1 on idle cores.

Sweeps the batch sizes, timing ``threads=1`` and ``threads=`` numba's pool size (and the
automatic ``threads=None``) back to back, and keeps a sweep only when no other process had a
runnable thread before and after it (:func:`srsik._kernels.busy_elsewhere`); otherwise it waits
and tries again, for at most ``seconds``. Prints the median steps/s of the kept sweeps.

    python benchmarks/batch_crossover.py [seconds]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

from srsik import _kernels as compiled
from srsik.bench import sample_problems

SIZES = (128, 256, 384, 512, 768, 1024, 1536, 2048, 4096, 10_000)


def main(seconds: float = 120.0) -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    solver = srsik.SingularityConsistentSolver(arm, backend="compiled")
    q, twists = sample_problems(arm, 300, 0)
    pool = compiled.pool_size()
    choices: tuple[int | None, ...] = (1, pool, None)
    inputs = {}
    for count in SIZES:
        rows = np.resize(np.arange(len(q)), count)
        inputs[count] = (np.ascontiguousarray(q[rows]), np.ascontiguousarray(twists[rows]))
    solver.solve_batch(*inputs[SIZES[-1]], threads=pool)  # loads the kernels and the pool
    times: dict[tuple[int, int | None], list[float]] = {}
    kept = skipped = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if compiled.busy_elsewhere():
            skipped += 1
            time.sleep(0.05)
            continue
        sweep = {}
        for count, (q_rows, twist_rows) in inputs.items():
            calls = max(1, 4000 // count)
            for choice in choices:
                start = time.perf_counter()
                for _ in range(calls):
                    solver.solve_batch(q_rows, twist_rows, threads=choice)
                sweep[count, choice] = (time.perf_counter() - start) / calls
        if compiled.busy_elsewhere():  # load came meanwhile: not an idle sweep
            skipped += 1
            continue
        kept += 1
        for key, value in sweep.items():
            times.setdefault(key, []).append(value)
    print(f"{kept} idle sweeps kept, {skipped} tries skipped; numba pool {pool} threads")
    if not kept:
        return
    print(
        f"{'N':>7s} {'threads=1':>10s} {f'threads={pool}':>10s} {'ratio':>6s} "
        f"{'auto':>10s} {'ratio':>6s}"
    )
    for count in SIZES:
        one, many, auto = (count / float(np.median(times[count, c])) for c in choices)
        print(
            f"{count:7d} {one:10.3g} {many:10.3g} {many / one:6.2f} {auto:10.3g} {auto / one:6.2f}"
        )


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 120.0)
