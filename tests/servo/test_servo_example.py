"""The servo example runs (a short version) and prints what it promises; what the README's
servo snippet promises holds."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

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
    import srsik

    solver = srsik.SingularityConsistentSolver(module.ARM)  # the example's solver (n = 2)
    margin = srsik.Servo(solver, module.DT).hold_margin
    assert margin == pytest.approx(math.pi / 8)
    assert hold["joint-4 sign changes, push"] == 0
    assert math.sin(margin) - 1e-9 <= hold["smallest |S4|"] <= math.sin(margin) + 1e-3
    assert reflect["smallest |S4|"] < 0.01 and passing["smallest |S4|"] < 0.01


def test_a_push_that_stops_arriving_ends_held_and_at_rest():
    """What the README's servo snippet promises: pushed outwards for 2 s, then no packets
    for 1 s: the command times out (COMMAND_TIMEOUT), the wrist stands at the hold
    (hold_distance ~0, never past it) and the rates are zero."""
    import srsik

    arm = srsik.SRSArm.kuka_iiwa14()
    servo = srsik.Servo(srsik.SingularityConsistentSolver(arm, n=4), dt=0.001)
    q = np.radians([10.0, 40.0, 0.0, -60.0, 0.0, 40.0, 0.0])
    r_hold = arm.shoulder_wrist_distance(servo.hold_margin)
    for k in range(3000):
        outwards = arm.wrist_center(q) - arm.shoulder
        push = np.r_[0.2 * outwards / np.linalg.norm(outwards), 0, 0, 0]
        step = servo.step(q, push if k < 2000 else None)
        q = step.q_next
        assert np.linalg.norm(arm.wrist_center(q) - arm.shoulder) <= r_hold + 1e-9
    assert step.status == srsik.ServoStatus.COMMAND_TIMEOUT
    assert abs(step.hold_distance) < 1e-4 and not step.qdot.any()
