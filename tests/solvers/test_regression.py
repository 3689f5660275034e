"""The paper's arm behaves bit-for-bit as before the real-arm work (issue 4).

``data/paper_arm_before_issue4.npz`` holds joint rates computed by commit 2c6a550, the last
version without joint conventions, frames and limits, for 200 seeded random configurations
(a quarter near S4 = 0, a fifth with S6 = 0) and twists. The current code must reproduce them
exactly: the new mapping is skipped for the default arm.

This holds for the numpy reference implementation (``backend="numpy"``); the compiled kernel
(issue 5) evaluates the same formulas in another order and agrees to round-off: checked here
against the same data, and in ``tests/test_compiled.py`` against the reference.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import srsik

# The stored rates were computed on elbow branch +1 at configurations on both branches.
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")

DATA = np.load(Path(__file__).parents[1] / "data" / "paper_arm_before_issue4.npz")


def test_singularity_consistent_solver_is_unchanged():
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper(), elbow_sign=+1, backend="numpy")
    for q, twist, qdot, scale in zip(
        DATA["q"], DATA["twist"], DATA["sc_qdot"], DATA["sc_scale"], strict=True
    ):
        solution = solver.solve(q, twist)
        assert np.array_equal(solution.qdot, qdot) and solution.scale == scale


def test_the_compiled_solver_agrees_with_the_stored_rates():
    solver = srsik.SingularityConsistentSolver(
        srsik.SRSArm.paper(), elbow_sign=+1, backend="compiled"
    )
    qdot, scale = solver.solve_batch(DATA["q"], DATA["twist"])
    size = np.maximum(1.0, np.abs(DATA["sc_qdot"]).max(axis=1, keepdims=True))
    assert (np.abs(qdot - DATA["sc_qdot"]) / size).max() < 1e-12
    assert np.abs(scale - DATA["sc_scale"]).max() < 1e-13


def test_positioning_and_baseline_solvers_are_unchanged():
    arm = srsik.SRSArm.paper()
    positioning = srsik.PositioningSolver(arm, elbow_sign=+1, backend="numpy")
    dls = srsik.DampedLeastSquaresSolver(arm, backend="numpy")  # bit-for-bit: the reference
    for q, twist, expected_p, expected_d in zip(
        DATA["q"], DATA["twist"], DATA["positioning_qdot"], DATA["dls_qdot"], strict=True
    ):
        assert np.array_equal(positioning.solve(q[:4], twist[:3]).qdot, expected_p)
        assert np.array_equal(dls.solve(q, twist).qdot, expected_d)
