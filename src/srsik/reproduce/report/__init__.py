"""The paper-reproduction report written by ``srsik reproduce``.

It runs both experiments of section V with srsik and the baselines (same integrator, step and
command), the path-following cases beyond the paper (:mod:`srsik.reproduce.cases`) and the
position-level IK (:mod:`.ik`), reruns srsik and the pseudoinverse at twice the step as a
convergence check, measures every number from the trajectories (:mod:`srsik.motion.metrics`),
and writes into the output folder:

* ``report.md`` and ``report.html`` (figures embedded): the tables "paper vs srsik vs
  baselines" and the explanation of every difference from the paper (:mod:`.narrative`);
* ``metrics.json``: every number of the report, per experiment and method (s, m, rad, rad/s);
* ``figures/``: PNG figures and one animated GIF per experiment, one figure per group of
  path-following cases (:mod:`.following`);
* ``trajectories/``: every run at the report's step as ``.npz`` (``srsik.Trajectory.load``).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import platform
import re
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from tqdm import tqdm

from srsik import __version__
from srsik._validation import check_integer, check_real
from srsik.exceptions import InvalidParameterError
from srsik.motion.simulation import METHODS, Trajectory
from srsik.paths.commands import CircularWristPath, ConstantTwist
from srsik.reproduce import plots
from srsik.reproduce.cases import REPORT_GROUPS
from srsik.reproduce.experiments import (
    COMPILE_SECONDS,
    Experiment,
    Run,
    boundary_contacts,
    evaluate,
    experiment_a,
    experiment_b,
    experiment_iiwa_circle,
    experiment_iiwa_line,
    run_all,
    warm_up,
)
from srsik.reproduce.report import narrative
from srsik.reproduce.report.document import Document
from srsik.reproduce.report.following import run_group
from srsik.reproduce.report.following import section as following_section
from srsik.reproduce.report.ik import run_ik
from srsik.reproduce.report.ik import section as ik_section
from srsik.solvers import PseudoinverseSolver
from srsik.solvers.selfcheck import CheckResult, run_selfcheck

#: The experiments of the paper's section V (the others are the real-arm cases).
PAPER_KEYS = ("A", "B")


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower().replace("=-", "=minus")).strip("-")


#: Rough CPU seconds of each post-simulation task of a full report (measured on a 2-core
#: x86_64 machine; the self-check and the boundary contacts include a worker's first import of
#: the compiled solver and of scipy.optimize). The pool starts the longest first, so that the
#: workers end together, and the progress bar counts finished work in these units.
TASK_COST = {
    "position_ik": 2.0,
    "following_tangent_circles": 2.0,
    "following_tangent_spline": 2.0,
    "following_corner": 1.9,
    "following_exit": 1.3,
    "following_inner_tangent_line": 1.1,
    "animation": 1.4,
    "selfcheck": 0.8,
    "time_series": 0.8,
    "boundary_contacts": 0.7,
    "comparison": 0.6,
    "wrist_paths": 0.3,
    "snapshots": 0.3,
    "measure": 0.2,
}
#: Figures drawn from the main run alone (their tasks are sent only that run).
SINGLE_RUN_FIGURES = ("time_series", "snapshots")


def _figure_kinds(experiment: Experiment, gif: bool) -> list[str]:
    """The figures of one experiment, in the report's order.

    The paper's experiments get the Figs. 5-8 analogues and the animation; every experiment
    gets the comparison with the baselines, and a circle its wrist-path view.
    """
    paper = experiment.key in PAPER_KEYS
    kinds = ["time_series"] if paper else []
    kinds.append("comparison")
    if paper:
        kinds.append("snapshots")
    if isinstance(experiment.command, CircularWristPath):
        kinds.append("wrist_paths")
    if paper and gif:
        kinds.append("animation")
    return kinds


def _figure(
    kind: str, experiment: Experiment, trajectories: dict[str, Trajectory], folder: Path
) -> tuple[Path, str]:
    """Write one figure of ``experiment`` (a kind of :func:`_figure_kinds`); (path, caption).

    The first run of ``trajectories`` is the main one (the only one a single-run figure gets).
    """
    main_name, main = next(iter(trajectories.items()))
    key = experiment.key
    if kind == "time_series":
        series = plots.time_series_figure(
            main, title=f"Experiment {key}: {main_name}", n=experiment.n
        )
        return (
            plots.save_figure(series, folder / f"{key}_time_series.png"),
            f"Experiment {key}, {main_name}: joint angles and rates, speeds along the "
            "commanded direction, directional error, S4 and r_s, applied scale b (analogue "
            "of the paper's " + ("Figs. 5-6" if key == "A" else "Fig. 7") + "). Grey: "
            "singular region |S4| <= eps; dashed: S4 = 0 crossings.",
        )
    if kind == "comparison":
        comparison = plots.comparison_figure(
            trajectories,
            experiment.command,
            title=f"Experiment {key}: srsik and baselines",
            n=experiment.n,
        )
        return (
            plots.save_figure(comparison, folder / f"{key}_comparison.png"),
            f"Experiment {key}: srsik against the baselines, same integrator, step and command "
            f"(grey: {main_name}'s singular region).",
        )
    if kind == "snapshots":
        snapshots = plots.snapshots_figure(
            experiment.arm, main, experiment.command, title=f"Experiment {key}: {main_name}"
        )
        return (
            plots.save_figure(snapshots, folder / f"{key}_snapshots.png"),
            f"Experiment {key}: the arm along the run with the outer workspace boundary "
            "(analogue of Fig. 8).",
        )
    if kind == "wrist_paths":
        if not isinstance(experiment.command, CircularWristPath):
            raise InvalidParameterError(
                "kind", kind, "the wrist-path figure needs a circular wrist path"
            )
        paths = plots.wrist_paths_figure(
            trajectories, experiment.command, title=f"Experiment {key}: wrist paths"
        )
        return (
            plots.save_figure(paths, folder / f"{key}_wrist_paths.png"),
            f"Experiment {key}: every method's wrist path and its signed distance from "
            "the desired circle.",
        )
    if kind == "animation":
        path = plots.animate(
            experiment.arm,
            trajectories,
            experiment.command,
            folder / f"{key}_animation.gif",
            title=f"Experiment {key}",
        )
        return path, f"Experiment {key}: animation of every run (srsik and the baselines)."
    raise InvalidParameterError("kind", kind, "is not a figure kind")


def _measure(
    experiment: Experiment,
    trajectories: dict[str, Trajectory],
    coarse_step: dict[str, Trajectory],
    out: Path,
) -> dict[str, Any]:
    """Metrics and saved trajectories of one experiment (runs in a worker).

    The boundary contacts of a straight line are added by :func:`_boundary_contacts`.
    """
    entry: dict[str, Any] = {
        "title": experiment.title,
        "duration_s": experiment.duration,
        "q0_deg": [math.degrees(x) for x in experiment.q0],
        # What the paper reports, only for the paper's own experiments.
        **({"paper": experiment.paper} if experiment.paper is not None else {}),
        "methods": evaluate(experiment, trajectories),
        "coarse_step": evaluate(experiment, coarse_step),
        "trajectory_files": {},
    }
    for name, trajectory in trajectories.items():
        path = trajectory.save(out / "trajectories" / f"{experiment.key}_{_slug(name)}.npz")
        entry["trajectory_files"][name] = path.relative_to(out).as_posix()
    return entry


def _boundary_contacts(experiments: list[Experiment]) -> dict[str, list[float]]:
    """Experiment key -> the boundary contacts of its path, for the constant twists.

    One task for all of them: their root finding imports scipy.optimize, which costs a worker
    more than the contacts themselves, so only one worker pays for it.
    """
    return {
        e.key: boundary_contacts(e.command, e.arm, e.q0)
        for e in experiments
        if isinstance(e.command, ConstantTwist)
    }


def _analyse(
    experiments: list[Experiment],
    by_step: dict[tuple[str, float], dict[str, Trajectory]],
    dt: float,
    out: Path,
    *,
    jobs: int,
    gif: bool,
    selfcheck_samples: int,
    progress: bool = False,
) -> tuple[
    dict[str, Any],
    dict[str, list[tuple[Path, str]]],
    list[CheckResult],
    dict[str, Any],
    dict[str, Any],
]:
    """Everything after the simulations, spread over ``jobs`` worker processes.

    One task per experiment's metrics, per figure, for the boundary contacts and for the
    self-check, the longest submitted first (``TASK_COST``); with ``progress`` a bar counts the
    finished tasks' costs. Returns the experiments' metric
    entries (in ``experiments`` order), their (figure path, caption) lists (in
    :func:`_figure_kinds` order), the self-check, the following groups and the position-level
    IK section (:func:`.ik.run_ik`).
    """
    tasks: list[tuple[float, tuple[str, ...], Callable[..., Any], tuple[Any, ...]]] = []
    for e in experiments:
        runs = by_step[(e.key, dt)]
        coarse = by_step.get((e.key, 2 * dt), {})
        tasks.append((TASK_COST["measure"], ("measure", e.key), _measure, (e, runs, coarse, out)))
        for kind in _figure_kinds(e, gif):
            given = dict([next(iter(runs.items()))]) if kind in SINGLE_RUN_FIGURES else runs
            args = (kind, e, given, out / "figures")
            tasks.append((TASK_COST[kind], ("figure", e.key, kind), _figure, args))
    boundary = (TASK_COST["boundary_contacts"], ("boundary_contacts",), _boundary_contacts)
    tasks.append((*boundary, (experiments,)))
    for group in REPORT_GROUPS:
        cost = TASK_COST[f"following_{group}"]
        tasks.append((cost, ("following", group), run_group, (group, out / "figures")))
    tasks.append((TASK_COST["selfcheck"], ("selfcheck",), run_selfcheck, (selfcheck_samples,)))
    tasks.append((TASK_COST["position_ik"], ("position_ik",), run_ik, (out / "figures",)))
    tasks.sort(key=lambda task: -task[0])  # stable: equal costs keep the report's order
    with (
        ProcessPoolExecutor(max_workers=jobs) as pool,
        tqdm(
            total=sum(task[0] for task in tasks),
            desc=f"figures and analysis ({len(tasks)} tasks)",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}",
            disable=not progress,
            file=sys.stderr,
            leave=False,
        ) as bar,
    ):
        futures = {name: pool.submit(function, *args) for _, name, function, args in tasks}
        costs = {futures[name]: task_cost for task_cost, name, _, _ in tasks}
        for future in as_completed(futures.values()):
            bar.update(costs[future])  # work counted in each task's cost: an honest estimate
        entries = {e.key: futures[("measure", e.key)].result() for e in experiments}
        for key, contacts in futures[("boundary_contacts",)].result().items():
            entries[key]["boundary_contacts_path_parameter_s"] = contacts
        made = {
            e.key: [futures[("figure", e.key, kind)].result() for kind in _figure_kinds(e, gif)]
            for e in experiments
        }
        checks = futures[("selfcheck",)].result()
        following = {group: futures[("following", group)].result() for group in REPORT_GROUPS}
        position_ik = futures[("position_ik",)].result()
    return entries, made, checks, following, position_ik


def _machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def _prepare(out: Path) -> None:
    """Create the output folders; remove the previous run's figures and trajectories."""
    if out.exists() and not out.is_dir():
        raise InvalidParameterError("out", str(out), "exists and is not a folder")
    for folder, patterns in (
        ("figures", ("*.png", "*.gif")),
        ("trajectories", ("*.npz",)),
        ("viewer", ("*.html",)),
    ):
        (out / folder).mkdir(parents=True, exist_ok=True)
        for pattern in patterns:
            for stale in (out / folder).glob(pattern):
                stale.unlink()


def _coarse_step_solvers(experiment: Experiment) -> list[Any]:
    """srsik's main solver, and the pseudoinverse where its result is step-sensitive (B)."""
    chosen = [experiment.solvers[0]]
    if isinstance(experiment.command, CircularWristPath):
        chosen += [s for s in experiment.solvers if isinstance(s, PseudoinverseSolver)]
    return chosen


def write_report(
    out: str | Path,
    *,
    dt: float = 2e-3,
    method: str = "rk4",
    jobs: int | None = None,
    gif: bool = True,
    selfcheck_samples: int = 200,
    progress: bool = True,
) -> Path:
    """Run everything and write the report into ``out``; returns the path of report.md.

    Raises:
        InvalidParameterError: bad dt (must be > 0 and at most 1 s), method, jobs or out.
    """
    started = time.perf_counter()
    dt = check_real(dt, "dt", minimum=0.0, maximum=1.0)
    if method not in METHODS:
        raise InvalidParameterError("method", method, f"must be one of {METHODS}")
    jobs = (
        check_integer(jobs, "jobs", 1, 64)
        if jobs is not None
        else max(1, min(os.cpu_count() or 1, 4))
    )
    out = Path(out)
    _prepare(out)

    paper_experiments = [experiment_a(), experiment_b()]
    experiments = paper_experiments + [experiment_iiwa_line(), experiment_iiwa_circle()]
    by_step = _simulate(experiments, paper_experiments, dt, method, jobs, progress)
    simulated = time.perf_counter()
    entries, made, checks, following, position_ik = _analyse(
        experiments,
        by_step,
        dt,
        out,
        jobs=jobs,
        gif=gif,
        selfcheck_samples=selfcheck_samples,
        progress=progress,
    )
    runtime = {
        "simulation": simulated - started,
        "analysis_and_figures": time.perf_counter() - simulated,
    }
    results = _results(dt, method, entries, following, position_ik, checks, runtime, out)
    (out / "metrics.json").write_text(json.dumps(results, indent=2))

    links = write_viewer_pages(experiments, by_step, dt, out)
    document, details = _build_documents(
        experiments, results, made, checks, dt, following, position_ik, links
    )
    report = out / "report.md"
    report.write_text(document.markdown(out))
    (out / "report.html").write_text(document.html("srsik: reproduction of section V"))
    (out / "details.md").write_text(details.markdown(out))
    (out / "details.html").write_text(details.html("srsik: reproduction, details"))
    return report


def write_viewer_pages(
    experiments: list[Experiment],
    by_step: dict[tuple[str, float], dict[str, Trajectory]],
    dt: float,
    out: Path,
) -> list[tuple[str, Path]]:
    """One self-contained HTML animation per experiment that moves the whole arm
    (:func:`srsik.viewer.export_html` of its srsik run), written into ``out/viewer/``; (link
    text, path relative to ``out``) per page, in experiment order. Empty when the viewer's
    extra (viser) is not installed: the report then lists no views.
    """
    if importlib.util.find_spec("viser") is None:
        return []
    from srsik.viewer import export_html

    (out / "viewer").mkdir(parents=True, exist_ok=True)
    links = []
    for e in experiments:
        arm_runs = [(n, r) for n, r in by_step[(e.key, dt)].items() if r.q.shape[1] == 7]
        if not arm_runs:  # a positioning experiment (four joints): nothing to draw the arm of
            continue
        name, run = arm_runs[0]  # srsik's run comes first
        page = Path("viewer") / f"{e.key}_{_slug(name)}.html"
        export_html(run, out / page, e.arm)
        links.append((f"Experiment {e.key}, {name}: the arm in the browser", page))
    return links


def _say(progress: bool, text: str) -> None:
    """A line on stderr when ``progress`` (through tqdm, so that a bar on screen stays whole)."""
    if progress:
        tqdm.write(text, file=sys.stderr)


def _results(
    dt: float,
    method: str,
    entries: dict[str, Any],
    following: dict[str, Any],
    position_ik: dict[str, Any],
    checks: list[CheckResult],
    runtime: dict[str, float],
    out: Path,
) -> dict[str, Any]:
    """The content of ``metrics.json`` (figure paths relative to ``out``)."""
    return {
        "srsik_version": __version__,
        "dt_s": dt,
        "integrator": method,
        "machine": _machine(),
        "experiments": entries,
        "path_following": {
            group: {
                "cases": result["cases"],
                "figure": Path(result["figure"]).relative_to(out).as_posix(),
            }
            for group, result in following.items()
        },
        "position_ik": {
            **position_ik,
            "figure": {
                **position_ik["figure"],
                "figure": Path(position_ik["figure"]["figure"]).relative_to(out).as_posix(),
            },
            "policy": {
                **position_ik["policy"],
                "figure": Path(position_ik["policy"]["figure"]).relative_to(out).as_posix(),
            },
        },
        "selfcheck": [
            {"check": c.name, "worst": c.worst, "bound": c.bound, "samples": c.samples}
            for c in checks
        ],
        "runtime_s": runtime,
    }


def _simulate(
    experiments: list[Experiment],
    paper_experiments: list[Experiment],
    dt: float,
    method: str,
    jobs: int,
    progress: bool,
) -> dict[tuple[str, float], dict[str, Trajectory]]:
    """Every solver of every experiment at ``dt`` (s), and the paper experiments' convergence
    solvers at 2 dt; the trajectories by (experiment key, step) and solver name.

    With ``progress``: a note before the kernels are compiled (or loaded), one bar in this
    process counting integration steps of finished runs (the workers draw none), and each
    experiment's headline (:func:`.narrative.headline`) as soon as its runs at ``dt`` are done.
    """
    runs = [Run(e, s, dt, method) for e in experiments for s in e.solvers]
    runs += [Run(e, s, 2 * dt, method) for e in paper_experiments for s in _coarse_step_solvers(e)]
    _say(
        progress,
        f"Loading srsik's compiled kernels (a first run compiles them once: about "
        f"{COMPILE_SECONDS} s; later runs read numba's cache) ...",
    )
    _say(progress, f"Kernels ready in {warm_up(experiments, dt, method):.1f} s.")
    by_step: dict[tuple[str, float], dict[str, Trajectory]] = {}
    pending = {e.key: len(e.solvers) for e in experiments}
    bar = tqdm(
        total=sum(run.steps for run in runs),
        desc=f"simulating {len(runs)} runs",
        unit="step",
        unit_scale=True,
        disable=not progress,
        file=sys.stderr,
        leave=False,
    )

    def finished(run: Run, trajectory: Trajectory) -> None:
        bar.update(run.steps)
        by_step.setdefault((run.experiment.key, run.dt), {})[run.solver.name] = trajectory
        if run.dt != dt:
            return
        pending[run.experiment.key] -= 1
        if pending[run.experiment.key] == 0 and progress:
            e = run.experiment
            done = by_step[(e.key, dt)]
            ordered = {s.name: done[s.name] for s in e.solvers}
            _say(progress, narrative.headline(e, evaluate(e, ordered)))

    with bar:
        trajectories = run_all(runs, jobs=jobs, progress=False, on_done=finished)
    by_step = {}
    for run, trajectory in zip(runs, trajectories, strict=True):
        by_step.setdefault((run.experiment.key, run.dt), {})[run.solver.name] = trajectory
    return by_step


def _build_documents(
    experiments: list[Experiment],
    results: dict[str, Any],
    made: dict[str, list[tuple[Path, str]]],
    checks: list[CheckResult],
    dt: float,
    following: dict[str, Any],
    position_ik: dict[str, Any],
    viewer_links: list[tuple[str, Path]],
) -> tuple[Document, Document]:
    """(the report, the details page): the result first, then the paper's section V, then
    what goes beyond the paper; the detail tables and the further figures on the details page."""
    doc, details = Document(), Document()
    narrative.preamble(doc, results)
    narrative.summary(doc, experiments, results)
    details.heading(1, "srsik reproduction: detail tables and further figures")
    details.paragraph("The tables and figures behind [the report](report.md), section by section.")
    a, b, line, circle = experiments
    doc.heading(2, "The paper's section V")
    narrative.experiment_a_section(doc, details, a, results["experiments"]["A"], made["A"], dt)
    narrative.experiment_b_section(doc, details, b, results["experiments"]["B"], made["B"], dt)
    doc.heading(2, "Beyond the paper")
    doc.paragraph(
        "Nothing below is in the paper: the same two kinds of passage on a real arm with its "
        "joint limits, geometric path following through the elbow boundary, and the "
        "position-level IK."
    )
    narrative.iiwa_preamble(doc, line)
    for experiment in (line, circle):
        key = experiment.key
        narrative.iiwa_section(doc, details, experiment, results["experiments"][key], made[key])
    following_section(doc, details, following)
    ik_section(doc, details, position_ik)
    doc.heading(3, "Interactive views")
    if viewer_links:
        doc.bullets([f"[{label}]({path.as_posix()})" for label, path in viewer_links])
    else:
        doc.paragraph(
            "Not written: the 3D pages need the viewer's extra (`pip install -e '.[view]'`, "
            "viser); `srsik reproduce` then writes one self-contained page per experiment."
        )
    narrative.closing(doc, details, checks)
    return doc, details
