"""The benchmark scripts run (tiny sizes; what they time is not checked here)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bench_ik_prints_its_table(capsys):
    assert load("bench_ik").main(["--poses", "3", "--blocks", "2", "--batch", "50"]) == 0
    table = capsys.readouterr().out
    assert "baseline: 73-sample arm-angle scan" in table
    assert "ik_batch, per pose" in table and "M poses/s" in table


def test_bench_follow_prints_its_table(capsys):
    arguments = ["--states", "3", "--repeats", "1", "--duration", "0.01"]
    assert load("bench_follow").main(arguments) == 0
    table = capsys.readouterr().out
    assert "load average (1, 5, 15 min) before" in table and "after" in table
    assert table.count("one RK4 step") >= 7 and table.count("whole run, per sample") == 4


def test_bench_servo_prints_its_table(capsys):
    assert load("bench_servo").main(["--cycles", "20", "--blocks", "2"]) == 0
    table = capsys.readouterr().out
    assert "| call | median us | p90 us | median / solve |" in table
    assert "servo.step, world frame" in table and "load average" in table


def test_bench_maps_prints_its_table(capsys):
    arguments = ["--poses", "40", "--grid", "3", "--orientations", "2", "--repeats", "1"]
    assert load("bench_maps").main(arguments) == 0
    table = capsys.readouterr().out
    assert "baseline: 73 sampled arm angles" in table and "pose_records, exact" in table
    assert "compute into a Zarr store" in table and "load average" in table


def test_bench_placement_prints_its_table(capsys):
    arguments = ["--grid", "2", "--yaws", "2", "--samples", "4", "--repeats", "1"]
    assert load("bench_placement").main([*arguments, "--ik-bases", "1", "--narrow", "1"]) == 0
    table = capsys.readouterr().out
    assert "ratio to the srsik.ik loop" in table and "load average" in table
    assert "thin feasible sets" in table
