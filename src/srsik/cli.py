"""Command-line interface: ``srsik reproduce``, ``srsik selfcheck`` and ``srsik bench``."""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from pathlib import Path

from srsik import __version__, view_cli
from srsik._validation import check_integer
from srsik.bench import PEER_NAMES  # numpy and srsik only: the peers load when a bench runs
from srsik.exceptions import SrsikError
from srsik.solvers.selfcheck import (
    ARM_ALIASES,
    ARM_PRESETS,
    format_results,
    resolve_arm,
    run_selfcheck,
)


def _cmd_selfcheck(args: argparse.Namespace) -> int:
    check_integer(args.samples, "samples", 1, 10**7)  # no samples would pass every check
    arm = resolve_arm(args.arm, args.base, args.tip)
    results = run_selfcheck(samples=args.samples, seed=args.seed, arm=arm)
    print(f"Self-check of {arm.name}, {args.samples} random configurations (seed {args.seed}):")
    print(format_results(results))
    return 0 if all(r.passed for r in results) else 1


def _cmd_bench(args: argparse.Namespace) -> int:
    from srsik.bench import format_report, run_bench

    report = run_bench(
        samples=args.samples,
        repeats=args.repeats,
        rounds=args.rounds,
        seed=args.seed,
        peers=args.peers,
        skip_batch=args.skip_batch,
        busy=args.busy,
    )
    print(format_report(report))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from srsik.reproduce.report import write_report  # imports matplotlib: only when needed

    started = time.perf_counter()
    report = write_report(
        args.out, dt=args.dt, method=args.method, jobs=args.jobs, gif=not args.no_gif
    )
    metrics = json.loads((report.parent / "metrics.json").read_text())
    for key, experiment in metrics["experiments"].items():
        print(f"Experiment {key}: {experiment['title']}")
        for name, m in experiment["methods"].items():
            crossings = ", ".join(f"{t:.3f}" for t in m["crossing_times_s"]) or "none"
            through = "gets through" if m["gets_through"] else "does not get through"
            print(
                f"  {name:32s} {m['status']:9s} {through:20s} crossings [{crossings}] s, "
                f"angle to path {m['max_linear_error_to_line_rad']:.1e} rad, "
                f"path dev. {m['max_path_deviation_m']:.1e} m, "
                f"peak |qdot| {m['peak_joint_rate_rad_s']:.3g} rad/s"
            )
    checks_passed = all(c["worst"] <= c["bound"] for c in metrics["selfcheck"])
    print(f"\nReport written to {report.resolve()} (and report.html, metrics.json)")
    print(f"Finished in {time.perf_counter() - started:.1f} s.")
    return 0 if checks_passed else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="srsik",
        description="Singularity-consistent IK for 7-DOF S-R-S arms.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"srsik {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    # Every subcommand's --help shows the defaults.
    sub.add_parser = functools.partial(  # type: ignore[method-assign]
        sub.add_parser, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    reproduce = sub.add_parser(
        "reproduce", help="reproduce the paper's section V and write a report"
    )
    reproduce.add_argument("--out", type=Path, default=Path("srsik-report"), help="output folder")
    reproduce.add_argument("--dt", type=float, default=2e-3, help="integration step, s")
    reproduce.add_argument("--method", choices=("rk4", "euler"), default="rk4", help="integrator")
    reproduce.add_argument(
        "--jobs", type=int, default=None, help="worker processes (None: the cores, at most 4)"
    )
    reproduce.add_argument("--no-gif", action="store_true", help="skip the animations")
    reproduce.set_defaults(func=_cmd_reproduce)
    selfcheck = sub.add_parser("selfcheck", help="check the solver contract on random poses")
    selfcheck.add_argument(
        "--samples", type=int, default=300, help="random configurations (at least 1)"
    )
    selfcheck.add_argument("--seed", type=int, default=0, help="random seed")
    selfcheck.add_argument(
        "--arm",
        default="paper",
        help="the arm: a preset ("
        + ", ".join(ARM_PRESETS + tuple(ARM_ALIASES))
        + ") or a .urdf / .xml (MJCF) file with --base and --tip",
    )
    selfcheck.add_argument("--base", default=None, help="a description's base link (body)")
    selfcheck.add_argument("--tip", default=None, help="a description's tip link (site, body)")
    selfcheck.set_defaults(func=_cmd_selfcheck)
    bench = sub.add_parser(
        "bench", help="time one IK step of srsik and its peers (Pinocchio, mink, Drake, pink)"
    )
    bench.add_argument("--samples", type=int, default=300, help="random problems (q, twist)")
    bench.add_argument("--repeats", type=int, default=10, help="timed calls per problem, round")
    bench.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    bench.add_argument("--seed", type=int, default=0, help="random seed of the problems")
    bench.add_argument(
        "--peers", nargs="+", choices=PEER_NAMES, default=None, help="rows to run (None: all)"
    )
    bench.add_argument("--skip-batch", action="store_true", help="skip the solve_batch runs")
    bench.add_argument(
        "--busy",
        nargs="*",
        type=int,
        default=[0, 3],
        help="busy-loop processes started for the batch-under-load table, one run each "
        "(none: skip the table)",
    )
    bench.set_defaults(func=_cmd_bench)
    view_cli.register(sub)  # `srsik view`: srsik.view_cli, which loads srsik.viewer on use
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run a command; a bad argument is reported on stderr with exit status 2 (as argparse
    does), a failed check with 1."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except SrsikError as error:
        print(f"srsik {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
