"""A self-check of the solver that a user can run on any machine (``srsik selfcheck``).

It measures, on seeded random configurations of an arm (the paper's by default, a preset of
:data:`ARM_PRESETS`, or a URDF/MJCF chain: :func:`resolve_arm`), the things the library
promises: the Jacobian against central finite differences of the forward kinematics, and the
solver contract J(q) qdot = scale * twist, including at S4 = 0 exactly and S6 = 0 exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srsik._validation import check_integer
from srsik.exceptions import InvalidParameterError, UnsupportedConfigurationError
from srsik.model.arm import SRSArm
from srsik.solvers import SingularityConsistentSolver

#: The arm presets the self-check takes by name: the paper's arm and the SRSArm constructors.
ARM_PRESETS = ("paper", "kuka_iiwa7", "kuka_iiwa14", "kuka_med7", "kuka_med14", "kuka_lwr4")
#: Short names of the presets (``iiwa14`` for ``kuka_iiwa14``).
ARM_ALIASES = {name.removeprefix("kuka_"): name for name in ARM_PRESETS if name != "paper"}


def resolve_arm(spec: str, base: str | None = None, tip: str | None = None) -> SRSArm:
    """The arm named by ``spec``: a preset of :data:`ARM_PRESETS` (or its short name of
    :data:`ARM_ALIASES`), or a URDF (``.urdf``) or MJCF (``.xml``) file with the chain's
    ``base`` link (body) and ``tip`` link (site or body).

    Raises:
        InvalidParameterError: an unknown preset, a file without ``base`` and ``tip``.
        RobotDescriptionError, NotSRSError: as :func:`srsik.from_urdf` and
            :func:`srsik.from_mjcf`.
    """
    name = ARM_ALIASES.get(spec, spec)
    if name in ARM_PRESETS:
        arm: SRSArm = getattr(SRSArm, name)()
        return arm
    if not spec.lower().endswith((".urdf", ".xml")):
        raise InvalidParameterError(
            "arm",
            spec,
            f"must be one of {ARM_PRESETS + tuple(ARM_ALIASES)} or a .urdf or .xml (MJCF) file",
        )
    if base is None or tip is None:
        raise InvalidParameterError(
            "arm", spec, "is a robot description: give its chain's base and tip (--base, --tip)"
        )
    if spec.lower().endswith(".urdf"):
        from srsik.model.urdf import from_urdf

        return from_urdf(spec, base, tip)
    from srsik.model.mjcf import from_mjcf

    return from_mjcf(spec, base, tip, velocity_limits=np.full(7, np.inf))


def _random_configuration(arm: SRSArm, rng: np.random.Generator) -> np.ndarray:
    """Joint angles uniform inside the arm's position limits ([-pi, pi] where it has none)."""
    low, high = np.full(7, -np.pi), np.full(7, np.pi)
    if arm.lower_limits is not None and arm.upper_limits is not None:
        low = np.maximum(low, np.asarray(arm.lower_limits))
        high = np.minimum(high, np.asarray(arm.upper_limits))
    return rng.uniform(low, high)


def _at_model_zero(arm: SRSArm, q: np.ndarray, joint: int) -> np.ndarray:
    """``q`` with model joint ``joint`` (0-based) at exactly 0: S4 = 0 for joint 3, S6 = 0 for 5
    (the robot's angle is sign * (0 - offset))."""
    out = q.copy()
    out[joint] = -arm.joint_offsets[joint] * arm.joint_signs[joint]
    return out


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


def run_selfcheck(
    samples: int = 500, seed: int = 0, arm: SRSArm | None = None
) -> list[CheckResult]:
    """Run the checks on ``samples`` random configurations of ``arm`` (default: the paper's;
    inside its position limits where it has them); return one result per check.

    Raises:
        InvalidParameterError: ``samples`` not an integer in [1, 1e7], ``seed`` not a
            non-negative integer, or ``arm`` not an :class:`SRSArm`.
    """
    check_integer(samples, "samples", 1, 10**7)
    check_integer(seed, "seed", 0, 2**63 - 1)
    if arm is None:
        arm = SRSArm.paper()
    elif not isinstance(arm, SRSArm):
        raise InvalidParameterError("arm", arm, "must be an SRSArm")
    solver = SingularityConsistentSolver(arm, n=2)
    rng = np.random.default_rng(seed)
    worst = {"jacobian": 0.0, "regular": 0.0, "s4_zero": 0.0, "s6_zero": 0.0}
    counts = dict.fromkeys(worst, 0)
    for _ in range(samples):
        q = _random_configuration(arm, rng)
        twist = rng.normal(size=6)
        jac = arm.jacobian(q)
        worst["jacobian"] = max(
            worst["jacobian"], float(np.abs(jac - _finite_difference_jacobian(arm, q)).max())
        )
        counts["jacobian"] += 1
        for case in ("regular", "s4_zero", "s6_zero"):
            q_case = q.copy()
            if case == "s4_zero":
                q_case = _at_model_zero(arm, q, 3)
            elif case == "s6_zero":
                q_case = _at_model_zero(arm, q, 5)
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
