"""A self-check of the solver that a user can run on any machine (``srsik selfcheck``).

It measures, on seeded random configurations of the paper's arm, the things the library
promises: the Jacobian against central finite differences of the forward kinematics, and the
solver contract J(q) qdot = scale * twist, including at S4 = 0 exactly and S6 = 0 exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srsik._validation import check_integer
from srsik.exceptions import UnsupportedConfigurationError
from srsik.model.arm import SRSArm
from srsik.solvers import SingularityConsistentSolver


@dataclass(frozen=True)
class CheckResult:
    """One line of the self-check: what was measured, the worst value and the bound."""

    name: str
    worst: float
    bound: float
    samples: int

    @property
    def passed(self) -> bool:
        return self.worst <= self.bound


def _finite_difference_jacobian(arm: SRSArm, q: np.ndarray, step: float = 1e-6) -> np.ndarray:
    jac = np.empty((6, 7))
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = step
        plus, minus = arm.fk(q + dq), arm.fk(q - dq)
        jac[:3, i] = (plus[:3, 3] - minus[:3, 3]) / (2 * step)
        skew = (plus[:3, :3] - minus[:3, :3]) / (2 * step) @ arm.fk(q)[:3, :3].T
        jac[3:, i] = [skew[2, 1], skew[0, 2], skew[1, 0]]
    return jac


def run_selfcheck(samples: int = 500, seed: int = 0) -> list[CheckResult]:
    """Run the checks on ``samples`` random configurations; return one result per check.

    Raises:
        InvalidParameterError: ``samples`` not an integer in [1, 1e7] or ``seed`` not a
            non-negative integer.
    """
    check_integer(samples, "samples", 1, 10**7)
    check_integer(seed, "seed", 0, 2**63 - 1)
    arm = SRSArm.paper()
    solver = SingularityConsistentSolver(arm, n=2)
    rng = np.random.default_rng(seed)
    worst = {"jacobian": 0.0, "regular": 0.0, "s4_zero": 0.0, "s6_zero": 0.0}
    counts = dict.fromkeys(worst, 0)
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, 7)
        twist = rng.normal(size=6)
        jac = arm.jacobian(q)
        worst["jacobian"] = max(
            worst["jacobian"], float(np.abs(jac - _finite_difference_jacobian(arm, q)).max())
        )
        counts["jacobian"] += 1
        for case in ("regular", "s4_zero", "s6_zero"):
            q_case = q.copy()
            if case == "s4_zero":
                q_case[3] = 0.0
            elif case == "s6_zero":
                q_case[5] = 0.0
            try:
                solver.start(q_case)  # each configuration is a motion of its own
                solution = solver.solve(q_case, twist)
            except UnsupportedConfigurationError:
                continue
            if not solution.exact:  # near a rank loss of derivation section 9: reported, inexact
                continue
            relative = float(np.linalg.norm(solution.residual) / np.linalg.norm(twist))
            worst[case] = max(worst[case], relative)
            counts[case] += 1
    return [
        CheckResult(
            "Jacobian vs central finite differences (abs)",
            worst["jacobian"],
            1e-8,
            counts["jacobian"],
        ),
        CheckResult("J qdot = b twist, random q (rel)", worst["regular"], 1e-9, counts["regular"]),
        CheckResult(
            "J qdot = b twist, S4 = 0 exactly (rel)", worst["s4_zero"], 1e-9, counts["s4_zero"]
        ),
        CheckResult(
            "J qdot = b twist, S6 = 0 exactly (rel)", worst["s6_zero"], 1e-9, counts["s6_zero"]
        ),
    ]


def format_results(results: list[CheckResult]) -> str:
    """A Markdown table of the results."""
    lines = ["| check | samples | worst | bound | result |", "|---|---:|---:|---:|---|"]
    for r in results:
        verdict = "pass" if r.passed else "FAIL"
        lines.append(f"| {r.name} | {r.samples} | {r.worst:.2e} | {r.bound:.0e} | {verdict} |")
    return "\n".join(lines)
