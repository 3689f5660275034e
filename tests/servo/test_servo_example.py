"""The servo example runs (a short version) and prints what it promises; the README section
proposed for the servo runs as written."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_teleoperation_example_prints_its_table(capsys):
    spec = importlib.util.spec_from_file_location(
        "servo_example", EXAMPLES / "servo_teleoperation.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    results = module.main(duration=4.0)
    out = capsys.readouterr().out
    assert "| boundary | direction error (rad) |" in out and "cycles per status" in out
    hold, reflect, passing = results
    for r in results:
        assert r["direction error (rad)"] < 1e-9 and r["inside position limits"]
        assert r["peak |qdot| / limit"] <= 1 + 1e-9 and r["peak |qddot| / limit"] <= 1 + 1e-9
    assert hold["joint-4 sign changes, push"] == 0 and hold["smallest |S4|"] > 0.09
    assert reflect["smallest |S4|"] < 0.01 and passing["smallest |S4|"] < 0.01


def test_the_proposed_readme_snippet_runs():
    import srsik

    arm = srsik.SRSArm.kuka_iiwa14()
    servo = srsik.Servo(srsik.SingularityConsistentSolver(arm), dt=0.001, command_filter=0.02)
    q = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
    for k in range(2000):  # 2 s at 1 kHz
        twist = np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0]) if k < 1500 else None  # m/s, rad/s
        step = servo.step(q, twist)  # None: nothing arrived this cycle
        q = step.q_next  # send q_next (or step.qdot) to the robot
    print(step.status, step.scale, step.abs_s4, step.hold_distance)
    assert srsik.ServoStatus.COMMAND_TIMEOUT in step.status and not step.qdot.any()
