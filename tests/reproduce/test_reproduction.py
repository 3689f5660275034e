"""The section V experiments, checked against physics and independent geometry.

Nothing here compares with stored outputs of the same code: the flange path comes from the
forward kinematics of the integrated joint angles, the boundary contact from the closed-form
pose along a constant twist, and the circle from its own geometry. Runs use dt = 4 ms (RK4) to
keep the suite fast; the report uses 2 ms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from srsik import LimitStatus, SingularityConsistentSolver
from srsik.method.decomposition import complete_solution
from srsik.motion import metrics
from srsik.motion.simulation import simulate
from srsik.reproduce.experiments import (
    boundary_contacts,
    evaluate,
    experiment_a,
    experiment_b,
    experiment_iiwa_circle,
    experiment_iiwa_line,
    run_experiment,
)

DT = 4e-3


@pytest.fixture(scope="module")
def a_runs():
    experiment = experiment_a()
    return experiment, run_experiment(experiment, DT, progress=False)


@pytest.fixture(scope="module")
def b_runs():
    experiment = experiment_b()
    return experiment, run_experiment(experiment, DT, progress=False)


def test_a_flange_follows_the_commanded_curve(a_runs):
    """Independent FK of the integrated q stays on p0 + v s, exp(omega s) R0, for any speed."""
    experiment, runs = a_runs
    run = runs["srsik SC (n=2)"]
    assert run.completed
    start = experiment.arm.fk(run.q[0])
    worst_position = worst_orientation = 0.0
    for q in run.q[::25]:
        position, orientation = experiment.command.deviation(start, experiment.arm.fk(q))
        worst_position, worst_orientation = (
            max(worst_position, position),
            max(worst_orientation, orientation),
        )
    assert worst_position < 1e-8 and worst_orientation < 1e-8
    errors = metrics.directional_errors(run)
    assert errors["linear"].max_against_scaled < 1e-10
    assert errors["angular"].max_against_scaled < 1e-10
    # Like for like: on the commanded line, but backwards after the first reflection.
    assert errors["linear"].max_to_line < 1e-10
    assert 0.3 < errors["linear"].backwards_fraction < 0.8


def test_a_crossings_happen_at_the_solver_independent_boundary_contacts(a_runs):
    """At each S4 = 0 crossing the flange is where the commanded wrist path meets the boundary."""
    experiment, runs = a_runs
    run = runs["srsik SC (n=2)"]
    contacts = boundary_contacts(experiment.command, experiment.arm, experiment.q0)
    assert len(contacts) == 2
    start = experiment.arm.fk(run.q[0])
    crossings = metrics.crossing_times(run)
    assert len(crossings) == 3
    positions = run.flange_pose[:, :3, 3]
    for t in crossings:
        point = np.array([np.interp(t, run.time, positions[:, i]) for i in range(3)])
        s = experiment.command.path_parameter(start, point)
        assert min(abs(s - c) for c in contacts) < 1e-3
    # Forward contact first, then the backward one, then forward again (reflection).
    s_values = [
        experiment.command.path_parameter(
            start, np.array([np.interp(t, run.time, positions[:, i]) for i in range(3)])
        )
        for t in crossings
    ]
    assert s_values[0] > 0 > s_values[1] and s_values[2] > 0


def test_a_crossing_times_agree_across_time_steps(a_runs):
    experiment, runs = a_runs
    solver = experiment.solvers[0]
    half = simulate(
        solver, experiment.q0, experiment.command, experiment.duration, DT / 2, progress=False
    )
    coarse, fine = metrics.crossing_times(runs[solver.name]), metrics.crossing_times(half)
    assert len(coarse) == len(fine) == 3
    assert np.allclose(coarse, fine, atol=1e-5)


def test_a_baselines_fail_where_srsik_passes(a_runs):
    experiment, runs = a_runs
    pinv = runs["pseudoinverse"]
    # The pseudoinverse exceeds the joint-rate limit next to the outer boundary. (When it
    # happens is step-sensitive: at fine steps at the first contact, t = 0.31 s; at 4 ms it
    # slips through, chatters across S4 = 0 and diverges at the boundary later.)
    assert pinv.status == "diverged" and pinv.stop_joint_rate > 1e3
    assert pinv.measures["boundary_distance"][-1] < 5e-3
    for name in ("DLS fixed (lambda=0.05)", "DLS adaptive (lambda=0.05)"):
        dls = runs[name]
        assert dls.completed
        assert metrics.directional_errors(dls)["linear"].max_to_line > 0.1
        assert metrics.twist_path_deviation(dls, experiment.command)[0].max() > 0.05


def test_a_reflection_runs_back_along_the_path(a_runs):
    _, runs = a_runs
    run = runs["srsik SC (n=2)"]
    assert run.scale[0] == 1.0 and run.scale.min() == -1.0
    # After the first crossing the flange moves along -y (the twist reversed), exactly.
    k = np.searchsorted(run.time, 1.0)
    assert run.achieved[k, 1] == pytest.approx(-0.4, rel=1e-9)


def test_b_path_factor_follows_the_circle_tangentially_at_full_speed(b_runs):
    experiment, runs = b_runs
    run = runs["srsik path factor (positioning)"]
    path = experiment.command
    assert run.completed and np.all(run.scale == 1.0)
    # Deviation bound: the printed q_p(0) is 5.3e-6 m off the circle; the run adds < 1e-8 m.
    deviation = np.array([path.deviation(experiment.arm.wrist_center(q)) for q in run.q])
    assert deviation[0] == pytest.approx(5.31e-6, abs=2e-8)
    assert deviation.max() < deviation[0] + 1e-8
    crossings = metrics.crossing_times(run)
    assert len(crossings) == 1 and crossings[0] == pytest.approx(5.0, abs=1e-4)
    assert run.measures["s4"][0] > 0.9 and run.measures["s4"][-1] < -0.9
    speed = metrics.speed_at_crossings(run)[0]
    assert speed == pytest.approx(0.4 * math.pi / 10, rel=1e-6)


def test_b_sc_rule_cuts_the_circle(b_runs):
    """With b_z active the wrist falls behind and cuts the circle by centimetres
    (docs/derivation.md, section 10)."""
    experiment, runs = b_runs
    run = runs["srsik SC (positioning, n=2)"]
    deviation = metrics.wrist_path_deviation(run, experiment.command)
    assert deviation.max() > 0.01
    assert metrics.crossing_times(run) == []


def test_evaluate_reports_plain_json_numbers(b_runs):
    import json

    experiment, runs = b_runs
    results = evaluate(experiment, runs)
    text = json.dumps(results)  # plain JSON types only
    assert "NaN" not in text and "Infinity" not in text
    entry = results["srsik path factor (positioning)"]
    assert entry["gets_through"] is True and entry["changes_elbow_branch"] is True
    assert entry["max_angular_error_to_line_rad"] is None  # no angular command in B
    # The direction is measured against the path's own velocity, not the solver's command.
    assert 1e-8 < entry["max_linear_error_to_line_rad"] < 1e-4
    assert results["srsik SC (positioning, n=2)"]["gets_through"] is False


class _Eq20Solver(SingularityConsistentSolver):
    """Eq. (23) with eq. (20)'s radial reference sgn(S4) p_z^des on top of b_z
    (docs/derivation.md, section 10)."""

    def solve(self, q, twist, **options):
        state = self._state(q, (7,))
        twist = np.asarray(twist, dtype=float)
        b, b_over_s4 = self._scale(state.sin[3], state.cos[3])
        sign = math.copysign(1.0, state.sin[3]) if state.sin[3] else 1.0
        rates = complete_solution(
            state,
            twist,
            scale=b,
            scale_over_s4=sign * b_over_s4,
            regularization=self.regularization,
        )
        return self._solution(state, rates.qdot, b, twist, rates.regularized, LimitStatus())


def test_eq20_sign_rule_sticks_at_the_boundary():
    """With eq. (20) the arm never passes S4 = 0; with Euler q4 chatters (docs/derivation.md,
    section 10)."""
    experiment = experiment_a()
    solver = _Eq20Solver(experiment.arm)
    runs = {
        method: simulate(
            solver, experiment.q0, experiment.command, 1.5, 2e-3, method, progress=False
        )
        for method in ("rk4", "euler")
    }
    late = {m: run.time > 0.8 for m, run in runs.items()}
    rk4, euler = runs["rk4"], runs["euler"]
    assert metrics.crossing_times(rk4) == []  # stuck on the first branch...
    assert rk4.measures["boundary_distance"][-1] < 1e-5  # ...at the boundary
    flips = np.sum(np.diff(np.sign(euler.qdot[late["euler"], 3])) != 0)
    assert flips > 0.9 * late["euler"].sum()  # q4's rate changes sign at nearly every step
    speed = np.linalg.norm(euler.achieved[late["euler"], :3], axis=1)
    assert speed.max() < 0.05  # and the flange hardly moves (0.4 m/s commanded)


@pytest.fixture(scope="module")
def iiwa_runs():
    runs = {}
    for experiment in (experiment_iiwa_line(), experiment_iiwa_circle()):
        runs[experiment.key] = (experiment, run_experiment(experiment, DT, progress=False))
    return runs


@pytest.mark.parametrize("key", ["C", "D"])
def test_iiwa_srsik_respects_every_limit_and_keeps_the_direction(iiwa_runs, key):
    experiment, runs = iiwa_runs[key]
    arm = experiment.arm
    run = runs[experiment.solvers[0].name]
    assert run.completed
    assert np.all(np.abs(run.qdot) <= arm.max_joint_rates * (1 + 1e-9))
    assert np.all(run.q <= arm.upper_limits + 1e-9) and np.all(run.q >= arm.lower_limits - 1e-9)
    assert metrics.crossing_times(run)  # the elbow passes through S4 = 0
    linear = metrics.directional_errors(run)["linear"]
    assert linear.max_against_scaled < 1e-6
    assert metrics.rate_sign_flips_per_second(run) == 0.0  # no chatter


def test_iiwa_line_baselines_leave_the_line(iiwa_runs):
    experiment, runs = iiwa_runs["C"]
    stiff = runs["DLS fixed (lambda=1e-06)"]
    assert metrics.directional_errors(stiff)["linear"].max_to_line > 1.0  # rad
    assert metrics.twist_path_deviation(stiff, experiment.command)[0].max() > 0.1  # m


def test_iiwa_circle_is_followed_tangentially_at_full_speed(iiwa_runs):
    experiment, runs = iiwa_runs["D"]
    run = runs[experiment.solvers[0].name]
    assert np.all(run.scale == 1.0) and metrics.changes_elbow_branch(run)
    assert metrics.wrist_path_deviation(run, experiment.command).max() < 1e-6
    for name in ("DLS fixed (lambda=1e-06)", "DLS fixed (lambda=0.05)"):
        assert not metrics.changes_elbow_branch(runs[name])
