"""Throughput of workspace maps (srsik.maps) on the KUKA iiwa 14 with its limits.

Rows, all measured in one run (``os.getloadavg`` printed before and after: the machine is
shared and the figures move with its load):

* the full per-pose records (``srsik.maps.pose_records``, eight branches: the exact feasible
  arm-angle sets, the best arm angle, q and sigma_min there) on random reachable poses, with
  the time of each stage (the 8 interval kernels, the IK at the best arm angles, the Jacobians,
  sigma_min);
* the same records from the compiled kernel ``compute`` runs
  (``srsik.maps.compiled.record_fields``, ``srsik._kernels.map_kernels``) on the threads
  ``srsik._kernels.batch_threads`` chooses and on one thread, against ``pose_records`` in the
  same run, and its parts: the kernel alone, the NumPy glue (elbow measures, best branch);
* the baseline: the same records from 73 sampled arm angles per pose and branch
  (``ik_batch`` at each sample, kept where every joint is inside its limits; width = kept
  samples x 2 pi / 73, the best arm angle the middle of the longest run), with its result
  against the exact one;
* ``srsik.maps.compute`` end to end over a grid, in memory, into a Zarr store, and on a Dask
  LocalCluster of 1 and of 2 worker processes (one thread each).

    python benchmarks/bench_maps.py                       # the table
    python benchmarks/bench_maps.py --poses 20000 --grid 25 --orientations 64 --dask
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import srsik
except ImportError:  # run from a checkout without installing: use its src/
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import srsik

import srsik.maps
from srsik._kernels import batch_threads, load_map_kernels
from srsik.maps import records
from srsik.maps.compiled import jacobian_parameters, record_fields
from srsik.position_ik import BRANCHES, feasible_arm_angles_batch, ik_batch
from srsik.position_ik.compiled import parameters

SAMPLES = 73


def reachable_poses(arm: srsik.SRSArm, count: int, seed: int) -> np.ndarray:
    """Poses (count, 4, 4) of random configurations inside the limits."""
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    q = np.random.default_rng(seed).uniform(lower, upper, (count, 7))
    return arm.fk_batch(q)


def timed(function: Callable[[], object], repeats: int) -> tuple[float, object]:
    """The best wall time of ``repeats`` calls, s, and the last result."""
    best, result = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def sampled_records(arm: srsik.SRSArm, poses: np.ndarray) -> dict[str, np.ndarray]:
    """The baseline: width, widest run, best arm angle and sigma_min from 73 samples."""
    count = len(poses)
    spacing = 2.0 * math.pi / SAMPLES
    psi = -math.pi + spacing * (np.arange(SAMPLES) + 0.5)
    repeated, angles = np.repeat(poses, SAMPLES, axis=0), np.tile(psi, count)
    lower, upper = np.array(arm.lower_limits), np.array(arm.upper_limits)
    width, best = np.zeros((count, 8)), np.full((count, 8), np.nan)
    widest = np.zeros((count, 8))
    q = np.full((count, 8, 7), np.nan)
    for k, signs in enumerate(BRANCHES):
        solved = ik_batch(arm, repeated, angles, signs)
        inside = solved.ok & np.all((solved.q >= lower) & (solved.q <= upper), axis=1)
        feasible = inside.reshape(count, SAMPLES)
        width[:, k] = feasible.sum(axis=1) * spacing
        run, length = _longest_run_middles(feasible)
        widest[:, k] = length * spacing
        rows = np.flatnonzero(run >= 0)
        best[rows, k] = psi[run[rows]]
        q[rows, k] = solved.q.reshape(count, SAMPLES, 7)[rows, run[rows]]
    reachable = width > 0
    sigma = np.full((count, 8), np.nan)
    rows, branches = np.nonzero(reachable)
    if len(rows):
        jacobians = arm.jacobian_batch(q[rows, branches])
        sigma[rows, branches] = records.smallest_singular_values(jacobians)
    return {
        "reachable": reachable,
        "width": width,
        "widest": widest,
        "arm_angle": best,
        "sigma_min": sigma,
    }


def _longest_run_middles(feasible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of samples (N, M) bool, the sample in the middle of the longest circular run of
    True (-1 for none) and the run's length."""
    count, samples = feasible.shape
    doubled = np.concatenate([feasible, feasible], axis=1).astype(np.int32)
    runs = np.zeros_like(doubled)
    runs[:, 0] = doubled[:, 0]
    for j in range(1, 2 * samples):
        runs[:, j] = (runs[:, j - 1] + 1) * doubled[:, j]
    runs = np.minimum(runs, samples)
    end = np.argmax(runs, axis=1)
    length = runs[np.arange(count), end]
    middle = (end - length + 1 + (length - 1) // 2) % samples
    return np.where(length > 0, middle, -1), length


def stage_times(arm: srsik.SRSArm, poses: np.ndarray) -> dict[str, float]:
    """Wall time, s, of each stage of ``pose_records`` on ``poses`` (one pass each)."""
    times = {}
    start = time.perf_counter()
    sets = [feasible_arm_angles_batch(arm, poses, signs) for signs in BRANCHES]
    times["8 interval kernels (feasible_arm_angles_batch)"] = time.perf_counter() - start
    start = time.perf_counter()
    summaries = [records.interval_summary(s) for s in sets]
    times["interval summaries (numpy)"] = time.perf_counter() - start
    best = np.stack([s[2] + 0.5 * s[1] for s in summaries], axis=1)
    reachable = np.stack([s[3] > 0 for s in summaries], axis=1)
    start = time.perf_counter()
    q = np.full((len(poses), 8, 7), np.nan)
    for k, signs in enumerate(BRANCHES):
        rows = np.flatnonzero(reachable[:, k])
        q[rows, k] = ik_batch(arm, poses[rows], best[rows, k], signs).q
    times["ik_batch at the best arm angles"] = time.perf_counter() - start
    rows, branches = np.nonzero(reachable)
    start = time.perf_counter()
    jacobians = arm.jacobian_batch(q[rows, branches])
    times["Jacobians (SRSArm.jacobian_batch)"] = time.perf_counter() - start
    start = time.perf_counter()
    records.smallest_singular_values(jacobians)
    times["sigma_min (eigvalsh of J J^T)"] = time.perf_counter() - start
    return times


def compiled_times(arm: srsik.SRSArm, poses: np.ndarray, repeats: int) -> dict[str, float]:
    """Best wall time, s, of the compiled records (chosen threads, one thread) and their parts."""
    chosen = batch_threads(len(poses))
    times = {}
    times[f"record_fields, compiled, {chosen} thread(s) (chosen)"] = timed(
        lambda: record_fields(arm, poses), repeats
    )[0]
    for count in sorted({1, min(2, os.cpu_count() or 1)}):
        times[f"record_fields, compiled, {count} thread(s)"] = timed(
            lambda count=count: record_fields(arm, poses, threads=count), repeats
        )[0]
    found = record_fields(arm, poses)
    module = load_map_kernels()
    q = np.ascontiguousarray(found["q"][found["reachable"]])
    p, jp = parameters(arm), jacobian_parameters(arm)
    jacobians, sigma = np.empty((len(q), 6, 7)), np.empty(len(q))
    module.jacobian_rows(q[:2], p, jp, jacobians[:2])
    module.sigma_rows(q[:2], p, jp, sigma[:2])
    jacobian = timed(lambda: module.jacobian_rows(q, p, jp, jacobians), repeats)[0]
    both = timed(lambda: module.sigma_rows(q, p, jp, sigma), repeats)[0]
    times["part, 1 thread: the Jacobians at the best arm angles (map_kernels)"] = jacobian
    times["part, 1 thread: sigma_min, Jacobi eigenvalue of J J^T (map_kernels)"] = both - jacobian
    times["part: NumPy glue (elbow_measures, best_branch)"] = timed(
        lambda: (
            records.elbow_measures(arm, poses),
            records.best_branch(found["reachable"], found["widest"], found["sigma_min"]),
        ),
        repeats,
    )[0]
    return times


def _print_compiled(count: int, reference: float, times: dict[str, float]) -> None:
    print("\ncompiled records against pose_records (the reference), the same run\n")
    print("| row | s | us per pose | poses/s | speed-up over pose_records |")
    print("| --- | ---: | ---: | ---: | ---: |")
    rows = [("pose_records (NumPy glue + 8 interval kernels)", reference), *times.items()]
    for name, seconds in rows:
        rate, ratio, per_pose = count / seconds, reference / seconds, seconds / count * 1e6
        print(f"| {name} | {seconds:.3g} | {per_pose:.3g} | {rate:.3g} | {ratio:.3g} |")


def compare(exact: records.PoseRecords, sampled: dict[str, np.ndarray]) -> list[str]:
    """The baseline's result against the exact records."""
    reach = exact.reachable
    missed = int((reach & ~sampled["reachable"]).sum())
    both = reach & sampled["reachable"]
    error = np.abs(exact.width[both] - sampled["width"][both])
    return [
        f"reachable pose-branches: exact {int(reach.sum())},"
        f" 73 samples {int(sampled['reachable'].sum())} ({missed} missed,"
        f" {int((~reach & sampled['reachable']).sum())} false)",
        f"width error of the sampled sets: median {np.median(error):.3g} rad,"
        f" max {error.max():.3g} rad (sample spacing {2 * math.pi / SAMPLES:.3g} rad)",
        *_best_lines(exact, sampled),
    ]


def _best_lines(exact: records.PoseRecords, sampled: dict[str, np.ndarray]) -> list[str]:
    """How the baseline's best branch and arm angle compare with the exact ones."""
    chosen = records.best_branch(sampled["reachable"], sampled["widest"], sampled["sigma_min"])
    rows = np.flatnonzero((exact.best_branch >= 0) & (chosen >= 0))
    best = exact.widest[rows, exact.best_branch[rows]]
    loss = best - exact.widest[rows, chosen[rows]]  # 0 for the same branch or an exact tie
    both = exact.reachable & sampled["reachable"]
    gap = np.abs(np.angle(np.exp(1j * (exact.arm_angle[both] - sampled["arm_angle"][both]))))
    return [
        "best branch as good as the exact one (the same, or an exact tie):"
        f" {np.mean(loss == 0):.1%} of the poses; widest interval given up otherwise: median"
        f" {np.median(loss[loss > 0]) if (loss > 0).any() else 0:.3g} rad",
        f"best arm angle off the exact one: median {np.median(gap):.3g} rad,"
        f" 90th percentile {np.quantile(gap, 0.9):.3g} rad",
    ]


def end_to_end(arm: srsik.SRSArm, grid: srsik.maps.PoseGrid, workers: list[int]) -> list[tuple]:
    """(row, seconds) of compute over ``grid``: in memory, into a store, on Dask clusters."""
    rows = []
    seconds, _ = timed(lambda: srsik.maps.compute(arm, grid, progress=False), 1)
    rows.append(("compute, in memory, this process", seconds))
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder) / "map.zarr"
        seconds, _ = timed(lambda: srsik.maps.compute(arm, grid, store=store, progress=False), 1)
    rows.append(("compute into a Zarr store, this process", seconds))
    for count in workers:
        rows.append((f"compute on Dask, {count} worker(s) x 1 thread", _on_dask(arm, grid, count)))
    rows.append(("writing the fields into a Zarr store (the client's share)", _writes(grid)))
    return rows


def _writes(grid: srsik.maps.PoseGrid) -> float:
    """Seconds to write a grid's worth of fields chunk by chunk into a new Zarr store."""
    from srsik.maps.store import FIELDS, ZarrStore

    size = srsik.maps.DEFAULT_CHUNK_SIZE
    metadata = {"format": "srsik.maps/1", "count": len(grid), "chunk_size": size}
    chunk = {
        name: np.zeros((size, 8) if wide else (size,), dtype=dtype)
        for name, (dtype, wide) in FIELDS.items()
    }
    with tempfile.TemporaryDirectory() as folder:
        store = ZarrStore.prepare(Path(folder) / "w.zarr", metadata, None)
        start = time.perf_counter()
        for index in store.pending():
            rows = min(size, len(grid) - index * size)
            store.write(index, {name: value[:rows] for name, value in chunk.items()})
        return time.perf_counter() - start


def projection(grid: srsik.maps.PoseGrid, totals: list[tuple]) -> list[str]:
    """Projected throughput of n Dask workers: min(n r_1, r_write), r_1 the measured rate of
    one worker, r_write that of the client's writes (one writer)."""
    seconds = dict(totals)
    one = seconds.get("compute on Dask, 1 worker(s) x 1 thread")
    if one is None:
        return []
    write = seconds["writing the fields into a Zarr store (the client's share)"]
    r_1, r_write = len(grid) / one, len(grid) / write
    lines = [
        "| workers (1 core each) | poses/s | 10^6 poses | 10^8 poses |",
        "| ---: | ---: | ---: | ---: |",
    ]
    for n in (1, 2, 4, 8, 16, 32, 64, 128):
        rate = min(n * r_1, r_write)
        lines.append(f"| {n} | {rate:.3g} | {1e6 / rate:.3g} s | {1e8 / rate / 60:.3g} min |")
    return lines


def _on_dask(arm: srsik.SRSArm, grid: srsik.maps.PoseGrid, workers: int) -> float:
    from dask.distributed import Client, LocalCluster

    os.environ["PYTHONPATH"] = os.pathsep.join(sys.path)
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster, Client(cluster) as client:
        small = srsik.maps.pose_grid([0, 0, 0.3], [0.1, 0.1, 0.4], shape=(2, 2, 2))
        srsik.maps.compute(arm, small, client=client, progress=False)  # the workers warm up
        seconds, _ = timed(lambda: srsik.maps.compute(arm, grid, client=client, progress=False), 1)
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=20000, help="random reachable poses")
    parser.add_argument("--grid", type=int, default=16, help="grid points per axis")
    parser.add_argument("--orientations", type=int, default=32, help="rotations per point")
    parser.add_argument("--repeats", type=int, default=3, help="best of, per-pose rows")
    parser.add_argument("--dask", action="store_true", help="also time 1 and 2 Dask workers")
    args = parser.parse_args(argv)
    arm = srsik.SRSArm.kuka_iiwa14()
    load_before = os.getloadavg()
    poses = reachable_poses(arm, args.poses, seed=1)
    records.pose_records(arm, poses[:8])  # compile or load the kernels
    sampled_records(arm, poses[:8])
    base, sampled = timed(lambda: sampled_records(arm, poses), args.repeats)
    exact_time, exact = timed(lambda: records.pose_records(arm, poses), args.repeats)
    stages = stage_times(arm, poses)
    record_fields(arm, poses[:8])  # compile or load the map kernel
    compiled = compiled_times(arm, poses, args.repeats)
    reach = 1.3
    shape = (args.grid,) * 3
    box = ([-reach, -reach, -0.6], [reach, reach, 1.6])
    grid = srsik.maps.pose_grid(*box, shape=shape, orientations=args.orientations)
    totals = end_to_end(arm, grid, [1, 2] if args.dask else [])
    load_after = os.getloadavg()
    _print(args, arm, poses, base, exact_time, stages, exact, sampled, grid, totals)
    _print_compiled(len(poses), exact_time, compiled)
    print(f"\nload average (1, 5, 15 min): {_load(load_before)} before, {_load(load_after)} after")
    return 0


def _load(load: tuple[float, float, float]) -> str:
    return ", ".join(f"{x:.2f}" for x in load)


def _print(args, arm, poses, base, exact_time, stages, exact, sampled, grid, totals) -> None:  # type: ignore[no-untyped-def]  # noqa: E501
    count = len(poses)
    print(f"srsik {srsik.__version__}, {arm.name} with its limits, {os.cpu_count()} CPUs")
    print(f"\nper-pose records, {count} random reachable poses, 8 branches", end="")
    print(f" (best of {args.repeats})\n")
    print("| row | s | us per pose | poses/s | ratio to the 73-sample baseline |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, seconds in (
        ("baseline: 73 sampled arm angles per pose-branch (ik_batch)", base),
        ("pose_records, exact intervals", exact_time),
    ):
        per_pose, rate, ratio = seconds / count * 1e6, count / seconds, seconds / base
        print(f"| {name} | {seconds:.3g} | {per_pose:.3g} | {rate:.3g} | {ratio:.3g} |")
    for name, seconds in stages.items():
        per_pose, ratio = seconds / count * 1e6, seconds / base
        print(f"| stage: {name} | {seconds:.3g} | {per_pose:.3g} | | {ratio:.3g} |")
    print("\nresult of the baseline against the exact records:")
    for line in compare(exact, sampled):
        print(f"* {line}")
    print(f"\nend to end, a grid of {grid.shape[:3]} points x {grid.shape[3]} rotations", end="")
    print(f" = {len(grid)} poses\n")
    print("| row | wall s | poses/s | ratio to in memory |")
    print("| --- | ---: | ---: | ---: |")
    first = totals[0][1]
    for name, seconds in totals:
        print(f"| {name} | {seconds:.3g} | {len(grid) / seconds:.3g} | {seconds / first:.3g} |")
    lines = projection(grid, totals)
    if lines:
        print(
            "\nprojected for larger clusters: min(n x the 1-worker rate, the client's write rate)\n"
        )
        print("\n".join(lines))


if __name__ == "__main__":
    raise SystemExit(main())
