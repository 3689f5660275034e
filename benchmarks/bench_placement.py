"""Base placement, exact against sampled: result and cost on one task, in one run.

The KUKA iiwa 14 with its limits places its base for a task (a line across a table and an arc
back, the tool down) over a grid of x, y and yaw. Three ways of finding each task sample's
feasible arm angles, timed per candidate base on the same grid:

* exact: the feasible arm-angle sets of ``srsik.maps.records.pose_records`` (what ``place``
  uses), chained on one branch;
* sampled, batched: the closed form at 73 arm angles per pose and branch through
  ``srsik.position_ik.ik_batch`` (equal to ``srsik.ik`` row by row), chained the same way;
* sampled, one ``srsik.ik`` call per arm angle, pose and branch (the baseline of the ratios;
  on a few bases only, and the feasibility masks only: its chaining would add the same as the
  batched one's).

Then the results: each method's best base on the grid and after refinement, the bases each finds
executable, those where the 73 samples miss a feasible chain or bridge an infeasible gap; and
tasks with thin feasible sets (narrow joint boxes around in-limit paths) that sampling misses.
The machine's load average (``os.getloadavg``) is printed before and after.

    python benchmarks/bench_placement.py
    python benchmarks/bench_placement.py --grid 7 --samples 40 --repeats 3 --ik-bases 2 --narrow 20
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

from srsik.maps.placement import BASELINE_SAMPLES, base_grid, place, score_bases
from srsik.maps.task import task_poses
from srsik.paths.flange import ArcPath, CompositePath, StraightPath
from srsik.position_ik import BRANCHES


def task() -> CompositePath:
    """A line across the table and an arc back, the tool pointing down (task frame, m)."""
    down = np.diag([1.0, -1.0, -1.0, 1.0])
    start, end = down.copy(), down.copy()
    start[:3, 3] = [0.55, -0.2, 0.35]
    end[:3, 3] = [0.55, 0.2, 0.35]
    arc = ArcPath(end, center=[0.55, 0.0, 0.35], axis=[0.0, 0.0, 1.0], angle=math.pi)
    return CompositePath([StraightPath(start, end), arc])


def timed(call, repeats: int) -> tuple[float, object]:
    """The median wall time (s) of ``repeats`` calls and the last call's result."""
    times, result = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - began)
    return float(np.median(times)), result


def ik_loop_masks(arm: srsik.SRSArm, local: np.ndarray) -> int:
    """The baseline's feasibility masks by one srsik.ik call per arm angle, pose and branch;
    returns the feasible count."""
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    psi = -math.pi + 2.0 * math.pi * np.arange(BASELINE_SAMPLES) / BASELINE_SAMPLES
    feasible = 0
    for pose in local:
        for signs in BRANCHES:
            for angle in psi.tolist():
                try:
                    q = srsik.ik(arm, pose, angle, signs)
                except srsik.exceptions.UnreachableError:
                    continue
                feasible += bool(np.all((q >= lower) & (q <= upper)))
    return feasible


def narrow_tasks(count: int, samples: int, seed: int) -> tuple[int, int, int]:
    """Tasks with thin feasible sets: an in-limit iiwa 14 path moved 5 mm, its arm with joint
    limits 2 mrad around the path. Returns (tasks, exact executable, sampled executable)."""
    rng = np.random.default_rng(seed)
    arm = srsik.SRSArm.kuka_iiwa14()
    limits = np.array(arm.position_limits)
    done = exact_ok = sampled_ok = 0
    while done < count:
        q0 = rng.uniform(0.8 * limits[:, 0], 0.8 * limits[:, 1])
        if np.min(np.abs(np.sin(q0[[1, 3, 5]]))) < 0.2:
            continue
        start = arm.fk(q0)
        end = start.copy()
        end[:3, 3] += rng.normal(size=3) * 0.003
        poses = task_poses(StraightPath(start, end), samples)
        signs, psi = srsik.branch(arm, q0), srsik.arm_angle(arm, q0)
        q = np.array([srsik.ik(arm, pose, psi, signs) for pose in poses])
        box = tuple(zip(q.min(axis=0) - 2e-3, q.max(axis=0) + 2e-3, strict=True))
        narrow = srsik.SRSArm.kuka_iiwa14(position_limits=box)
        exact = place(narrow, poses, np.eye(4), refine=False, criterion="width")
        sampled = place(narrow, poses, np.eye(4), refine=False, criterion="width", sampled=73)
        done += 1
        exact_ok += exact.executable
        sampled_ok += sampled.executable
    return done, exact_ok, sampled_ok


def _describe(name: str, result) -> str:
    base = result.base
    yaw = math.atan2(base[1, 0], base[0, 0])
    return (
        f"| {name} | {base[0, 3]:.3f} | {base[1, 3]:.3f} | {yaw:.3f} | {result.branch} |"
        f" {result.score:.4f} |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=7, help="grid points along x and y")
    parser.add_argument("--yaws", type=int, default=8, help="grid yaws")
    parser.add_argument("--samples", type=int, default=40, help="task samples")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats per row")
    parser.add_argument("--ik-bases", type=int, default=2, help="bases of the srsik.ik loop")
    parser.add_argument("--narrow", type=int, default=20, help="thin-set tasks")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    print(f"srsik {srsik.__version__}; Python {platform.python_version()}; {os.cpu_count()} CPUs")
    arm = srsik.SRSArm.kuka_iiwa14()
    n = args.grid
    yaws = np.linspace(0.0, 2.0 * math.pi, args.yaws, endpoint=False)
    grid = base_grid(np.linspace(-0.3, 0.3, n), np.linspace(-0.3, 0.3, n), yaws)
    poses = task_poses(task(), args.samples)
    score_bases(arm, poses, grid[:1], "combined")  # compile / load the kernels once
    before = os.getloadavg()
    exact_time, (exact, _) = timed(lambda: score_bases(arm, poses, grid, "width"), args.repeats)
    sampled_time, (sampled, _) = timed(
        lambda: score_bases(arm, poses, grid, "width", BASELINE_SAMPLES), args.repeats
    )
    few = grid[: args.ik_bases]
    local = [np.linalg.inv(base) @ poses for base in few]
    loop_time, _ = timed(lambda: [ik_loop_masks(arm, one) for one in local], 1)
    loop_per_base = loop_time / len(few)
    chosen_time, chosen = timed(lambda: place(arm, poses, grid), 1)
    baseline_time, baseline = timed(lambda: place(arm, poses, grid, sampled=73), 1)
    thin = narrow_tasks(args.narrow, 8, args.seed)
    after = os.getloadavg()
    print(f"KUKA iiwa 14, a line and an arc, {len(poses)} task samples, {len(grid)} bases")
    print("load average (1, 5, 15 min): before " + ", ".join(f"{x:.2f}" for x in before))
    print("                             after  " + ", ".join(f"{x:.2f}" for x in after))
    print()
    print("| scoring every base (criterion width) | ms per base | ratio to the srsik.ik loop |")
    print("| --- | ---: | ---: |")
    for name, seconds in (
        ("exact arm-angle sets (pose_records), chained", exact_time / len(grid)),
        (f"{BASELINE_SAMPLES} sampled arm angles, ik_batch, chained", sampled_time / len(grid)),
        (
            f"{BASELINE_SAMPLES} sampled arm angles, one srsik.ik call each (masks only)",
            loop_per_base,
        ),
    ):
        print(f"| {name} | {seconds * 1e3:.3g} | {seconds / loop_per_base:.3g} |")
    print()
    over = int(np.count_nonzero(sampled.scores > exact.scores + 1e-12))
    missed = int(np.count_nonzero(exact.executable & ~sampled.executable))
    print(
        f"executable bases: exact {int(exact.executable.sum())}, sampled"
        f" {int(sampled.executable.sum())}; sampled misses {missed}; sampled scores above the"
        f" exact width at {over} (a run of its samples bridging an infeasible gap)"
    )
    print(
        f"grid best width: exact {exact.scores.max():.4f} rad,"
        f" sampled {sampled.scores.max():.4f} rad"
    )
    print()
    print("| place (criterion combined, refined) | x m | y m | yaw rad | branch | score |")
    print("| --- | ---: | ---: | ---: | --- | ---: |")
    print(_describe(f"exact ({chosen_time:.2f} s)", chosen))
    print(_describe(f"sampled ({baseline_time:.2f} s)", baseline))
    check, _ = score_bases(arm, poses, baseline.base[None], "combined")
    print(f"the sampled choice scored exactly: {check.scores[0]:.4f}")
    print(
        f"thin feasible sets (2 mrad joint boxes): {thin[0]} tasks, exact executable {thin[1]},"
        f" sampled executable {thin[2]}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
