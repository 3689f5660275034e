"""The paper's arm: the solvers reproduce stored joint rates of an earlier, independent version.

``data/paper_arm_reference_rates.npz`` holds joint rates computed by the version of srsik before
joint conventions, base and tool frames and limits existed, for 200 seeded random configurations
(a quarter near S4 = 0, a fifth with S6 = 0) and twists. The default arm skips the joint mapping,
so the current solvers must give the same rates. The positioning equations now run as one
function per equation of the paper (docs/derivation.md section 4), which orders the same
floating-point operations differently: the rates agree to round-off (measured 5.7e-14 relative to
the largest rate, the scales exactly), not bit for bit; bit-for-bit agreement would not survive
another CPU or BLAS either (the damped least-squares baseline, unchanged, differs by 8e-14 on
another machine). 1e-12 relative is the bound.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import srsik

# The stored rates were computed on elbow branch +1 at configurations on both branches.
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")

DATA = np.load(Path(__file__).parents[1] / "data" / "paper_arm_reference_rates.npz")


def test_singularity_consistent_solver_is_unchanged():
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper(), elbow_sign=+1, backend="numpy")
    for q, twist, qdot, scale in zip(
        DATA["q"], DATA["twist"], DATA["sc_qdot"], DATA["sc_scale"], strict=True
    ):
        solution = solver.solve(q, twist)
        size = max(1.0, float(np.abs(qdot).max()))
        assert np.abs(solution.qdot - qdot).max() / size < 1e-12
        assert solution.scale == scale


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
    dls = srsik.DampedLeastSquaresSolver(arm, backend="numpy")
    for q, twist, expected_p, expected_d in zip(
        DATA["q"], DATA["twist"], DATA["positioning_qdot"], DATA["dls_qdot"], strict=True
    ):
        rates = positioning.solve(q[:4], twist[:3]).qdot
        size = max(1.0, float(np.abs(expected_p).max()))
        assert np.abs(rates - expected_p).max() / size < 1e-12
        size = max(1.0, float(np.abs(expected_d).max()))
        assert np.abs(dls.solve(q, twist).qdot - expected_d).max() / size < 1e-12
