"""``srsik bench``: the harness runs, skips missing peers, and every peer solves the same IK.

The timings are not checked (no wall-clock assertions). What is checked is that each peer's step
is real velocity IK on the benchmark arm: for configurations away from singularities, the
peer's joint rates reproduce the twist through srsik's own Jacobian, ``arm.jacobian(q) @ qdot
~ twist`` ([v; omega] of the flange, world frame), to a tolerance that fits the method. A peer
with the wrong frame, joint order, twist ordering or rate convention fails by O(1).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import srsik
from srsik import bench
from srsik.cli import main

ARM = srsik.SRSArm.kuka_iiwa14()

#: Largest |J qdot - twist| / |twist| per peer, away from singularities and limits.
TOLERANCE = {
    "srsik-compiled": 1e-9,  # exact
    "srsik-compiled-qdot": 1e-9,
    "srsik-numpy": 1e-9,
    # DLS: residual lambda^2 / (sigma_min^2 + lambda^2) <= 4e-4 at sigma_min >= 0.05.
    "pinocchio": 1e-3,
    # Target T exp(xi dt): the QP follows log/jlog of the step, exact to O(|xi| dt) ~ 3e-4.
    "mink": 1e-3,
    "pink": 1e-3,
    "drake": 1e-6,  # J v = alpha V is a constraint, alpha = 1 when no limit binds
}
#: The modules a peer needs (skipped when one does not import).
MODULES = {
    "srsik-compiled": (),
    "srsik-compiled-qdot": (),
    "srsik-numpy": (),
    "pinocchio": ("pinocchio",),
    "mink": ("mink", "daqp", "mujoco"),
    "pink": ("pink", "daqp", "pinocchio"),
    "drake": ("pydrake",),
}


@pytest.fixture(scope="module")
def problems() -> tuple[np.ndarray, np.ndarray]:
    return bench.sample_problems(ARM, 8, seed=5)


def test_the_problems_are_inside_the_limits_and_away_from_singularities(problems):
    q, twists = problems
    assert q.shape == (8, 7) and twists.shape == (8, 6)
    assert np.all(q > ARM.lower_limits) and np.all(q < ARM.upper_limits)
    for row, twist in zip(q, twists, strict=True):
        assert np.linalg.svd(ARM.jacobian(row), compute_uv=False)[-1] >= 0.05
        assert np.linalg.norm(twist[:3]) == pytest.approx(bench.LINEAR_SPEED)
        assert np.linalg.norm(twist[3:]) == pytest.approx(bench.ANGULAR_SPEED)
        assert srsik.singularity_measures(ARM, row).s4 >= 0.5  # the solver's elbow branch


@pytest.mark.parametrize("key", list(TOLERANCE))
def test_each_peer_step_is_ik_on_the_same_arm(key, problems):
    for module in MODULES[key]:
        pytest.importorskip(module)
    peers, skipped = bench.build_peers(ARM, [key])
    assert not skipped and [peer.key for peer in peers] == [key]
    peer = peers[0]
    assert peer.rates is not None
    # Consecutive different problems: a step that reuses stale kinematics fails.
    for q, twist in zip(*problems, strict=True):
        qdot = np.asarray(peer.rates(q, twist), dtype=float)
        assert qdot.shape == (7,)
        assert bench.relative_residual(ARM, q, twist, qdot) <= TOLERANCE[key], (key, q)
    assert peer.tolerance <= TOLERANCE[key]


def test_the_residual_check_catches_a_wrongly_wired_step(problems):
    """The same DLS with Pinocchio's LOCAL frame or reversed joints is far off the twist."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(srsik.model.urdf.to_urdf(ARM))
    data, frame = model.createData(), model.getFrameId("flange")

    def dls(q: np.ndarray, twist: np.ndarray, reference_frame) -> np.ndarray:
        jacobian = pin.computeFrameJacobian(model, data, q, frame, reference_frame)
        return jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-6 * np.eye(6), twist)

    for q, twist in zip(*problems, strict=True):
        local = dls(q, twist, pin.LOCAL)
        reversed_joints = dls(q[::-1].copy(), twist, pin.LOCAL_WORLD_ALIGNED)[::-1]
        assert bench.relative_residual(ARM, q, twist, local) > 1e-2
        assert bench.relative_residual(ARM, q, twist, reversed_joints) > 1e-2


def test_the_harness_returns_rows_batches_and_skips(monkeypatch):
    pytest.importorskip("pinocchio")
    monkeypatch.setitem(sys.modules, "pink", None)  # as if pin-pink were not installed
    report = bench.run_bench(
        samples=3,
        repeats=2,
        peers=["srsik-compiled", "srsik-numpy", "pinocchio", "pinocchio-jacobian", "pink"],
        batch_sizes=(64,),
        numpy_batch_size=4,
        batch_runs=1,
        busy=(),
    )
    rows = {row.name: row for row in report.steps}
    assert list(rows) == ["srsik-compiled", "srsik-numpy", "pinocchio", "pinocchio-jacobian"]
    assert rows["srsik-compiled"].ratio == 1.0
    for row in report.steps:
        assert math.isfinite(row.median_us) and 0.0 < row.median_us <= row.p90_us
        assert row.ratio == pytest.approx(row.median_us / rows["srsik-compiled"].median_us)
    assert rows["pinocchio"].residual <= 1e-3 and rows["srsik-numpy"].residual <= 1e-9
    assert math.isnan(rows["pinocchio-jacobian"].residual)  # not a step: no joint rates
    assert report.batch_loads == ()  # busy=(): no batch-under-load table
    assert [(b.name, b.count) for b in report.batches] == [
        ("srsik compiled", 64),
        ("srsik numpy reference", 4),
    ]
    assert all(b.steps_per_second > 0 and b.ratio > 0 for b in report.batches)
    assert [s.name for s in report.skipped] == ["pink"]
    assert "pip install pin-pink" in report.skipped[0].reason
    text = bench.format_report(report)
    assert "skipped pink: " in text and "Pinocchio DLS" in text and "steps/s" in text
    for key in ("machine", "cpus", "python", "numba", "pin", "drake", "mink"):
        assert key in report.machine


def test_every_installed_peer_runs_in_the_harness():
    report = bench.run_bench(samples=2, repeats=1, skip_batch=True)
    ran = {row.name for row in report.steps} | {s.name for s in report.skipped}
    assert {"srsik-compiled", "srsik-numpy"} <= ran
    for row in report.steps:
        if row.name in TOLERANCE:
            assert row.residual <= TOLERANCE[row.name], row
    assert report.batches == ()


def test_the_cli_prints_the_table(capsys):
    pytest.importorskip("pinocchio")
    argv = ["bench", "--samples", "2", "--repeats", "1", "--skip-batch"]
    assert main([*argv, "--peers", "srsik-compiled", "pinocchio"]) == 0
    out = capsys.readouterr().out
    assert "median us" in out and "srsik compiled" in out and "Pinocchio DLS" in out
    assert "machine: " in out and "a timed step:" in out


def test_importing_srsik_and_its_cli_imports_no_peer():
    code = (
        "import sys, srsik, srsik.bench, srsik.cli; srsik.cli.build_parser(); "
        "print(sorted({m.split('.')[0] for m in sys.modules} & "
        "{'pinocchio', 'mink', 'pydrake', 'pink', 'mujoco', 'daqp', 'numba'}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_unknown_peers_are_refused():
    with pytest.raises(srsik.exceptions.InvalidParameterError, match="unknown peers"):
        bench.build_peers(ARM, ["nope"])


@pytest.mark.parametrize("parameter", ["samples", "repeats", "rounds"])
def test_the_run_counts_are_checked(parameter):
    with pytest.raises(srsik.exceptions.InvalidParameterError, match=rf"{parameter}=0: must be"):
        bench.run_bench(ARM, **{parameter: 0})


def test_the_batch_under_load_table(monkeypatch):
    """Every (busy, N) row is there, measured with its busy loops running (they are runnable
    threads elsewhere at the measurement) and gone afterwards; the table prints."""
    started = []
    busy_loops = bench._busy_loops

    def recording(count):
        loops = busy_loops(count)
        started.extend(loops)
        return loops

    monkeypatch.setattr(bench, "_busy_loops", recording)
    monkeypatch.setattr(bench, "_ROUND_SECONDS", 0.001)
    results = bench.batch_under_load(sizes=(64, 600), busy=(0, 2), rounds=1)
    assert [(r.busy, r.count) for r in results] == [(0, 64), (0, 600), (2, 64), (2, 600)]
    assert len(started) == 2 and all(loop.poll() is not None for loop in started)
    for r in results:
        assert r.elsewhere >= r.busy and 1 <= r.threads <= r.pool
        assert r.threads == 1  # below SERIAL_ROWS: the calling thread
        for rate in (r.serial, r.automatic, r.all_threads):
            assert math.isfinite(rate) and rate > 0
        assert r.automatic_ratio == pytest.approx(r.automatic / r.serial)
    text = "\n".join(bench.format_batch_loads(results))
    assert "batch under load" in text and "x serial" in text and "threads=1" in text


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rounds": 0}, r"rounds=0: must be in \[1, "),
        ({"sizes": (10, 0)}, r"sizes=0: must be in \[1, "),
        ({"busy": (-1,)}, r"busy=-1: must be in \[0, 64\]"),
        ({"busy": (1.5,)}, r"busy=1.5: must be an integer"),
    ],
)
def test_the_batch_under_load_arguments_are_checked(options, match):
    with pytest.raises(srsik.exceptions.InvalidParameterError, match=match):
        bench.batch_under_load(**options)


def test_the_cli_busy_option():
    from srsik.cli import build_parser

    assert build_parser().parse_args(["bench"]).busy == [0, 3]
    assert build_parser().parse_args(["bench", "--busy"]).busy == []  # no table
    assert build_parser().parse_args(["bench", "--busy", "2"]).busy == [2]
