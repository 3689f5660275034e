"""The integrator, the recorded trajectory, persistence, and early stops."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError, UnsupportedConfigurationError
from srsik.motion.simulation import Trajectory, simulate
from srsik.paths.commands import ConstantTwist

Q_P = np.radians([70.0, 20.0, 20.0, 50.0])
WRIST_VELOCITY = np.array([0.05, -0.1, 0.08])


def straight_line_error(dt: float, method: str) -> float:
    """Final wrist error of a constant wrist velocity: the exact answer is p0 + v T."""
    arm = srsik.SRSArm.paper()
    solver = srsik.PositioningSolver(arm)  # away from the region, b = 1: exact straight line
    run = simulate(solver, Q_P, lambda t, q: WRIST_VELOCITY, 0.8, dt, method, progress=False)
    expected = arm.wrist_center(Q_P) + 0.8 * WRIST_VELOCITY
    assert run.completed and np.all(run.scale == 1.0)
    return float(np.linalg.norm(arm.wrist_center(run.q[-1]) - expected))


def test_rk4_is_fourth_order_and_euler_first_order():
    rk4 = [straight_line_error(dt, "rk4") for dt in (0.08, 0.04)]
    euler = [straight_line_error(dt, "euler") for dt in (0.02, 0.01)]
    assert 12 < rk4[0] / rk4[1] < 20
    assert 1.7 < euler[0] / euler[1] < 2.3


def test_recorded_rows_are_consistent_with_the_arm(paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm)
    q0 = np.radians([70, 20, 20, 50, 50, 20, 0])
    run = simulate(solver, q0, ConstantTwist([0, 0.4, 0, 0.2, 0, 0]), 0.1, 0.01, progress=False)
    assert len(run) == 11 and run.time[-1] == pytest.approx(0.1)
    for k in (0, 5, 10):
        q = run.q[k]
        assert np.allclose(run.achieved[k], paper_arm.jacobian(q) @ run.qdot[k])
        assert np.allclose(run.flange_pose[k], paper_arm.fk(q))
        assert np.allclose(run.wrist_center[k], paper_arm.wrist_center(q))
        assert run.measures["s4"][k] == pytest.approx(np.sin(q[3]))
    assert run.exact.all() and run.status == "completed" and run.message == ""


def test_last_step_is_shortened_to_end_at_the_duration(paper_arm):
    run = simulate(
        srsik.PositioningSolver(paper_arm),
        Q_P,
        lambda t, q: WRIST_VELOCITY,
        0.25,
        0.1,
        progress=False,
    )
    assert np.allclose(run.time, [0.0, 0.1, 0.2, 0.25])


def test_save_load_and_csv_round_trip(tmp_path, paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm)
    q0 = np.radians([70, 20, 20, 50, 50, 20, 0])
    run = simulate(solver, q0, ConstantTwist([0, 0.4, 0, 0.2, 0, 0]), 0.05, 0.01, progress=False)
    path = run.save(tmp_path / "run.npz")
    loaded = Trajectory.load(path)
    for name in ("time", "q", "qdot", "command", "achieved", "scale", "exact", "flange_pose"):
        assert np.array_equal(getattr(loaded, name), getattr(run, name)), name
    assert loaded.measures.keys() == run.measures.keys()
    assert (loaded.solver_name, loaded.method, loaded.dt) == (run.solver_name, "rk4", 0.01)
    with run.to_csv(tmp_path / "run.csv").open() as handle:
        rows = list(csv.reader(handle))
    assert len(rows) == len(run) + 1
    assert rows[0][:2] == ["time_s", "q1_rad"]
    assert float(rows[-1][rows[0].index("q4_rad")]) == run.q[-1, 3]


def test_a_diverging_baseline_stops_with_its_reason(paper_arm):
    run = simulate(
        srsik.PseudoinverseSolver(paper_arm),
        np.radians([70, 20, 20, 50, 50, 20, 0]),
        ConstantTwist([0, 0.4, 0, 0.2, 0, 0]),
        2.0,
        2e-3,
        progress=False,
    )
    assert run.status == "diverged" and not run.completed
    assert "joint rate" in run.message and run.time[-1] < 0.4
    assert np.all(np.isfinite(run.q))


def test_unsupported_configurations(paper_arm):
    solver = srsik.SingularityConsistentSolver(paper_arm)
    with pytest.raises(UnsupportedConfigurationError):
        simulate(solver, np.zeros(7), ConstantTwist([0, 0.1, 0, 0, 0, 0]), 0.1, progress=False)
    # Drive joint 2 and the elbow onto the north pole during the run.
    q0 = np.array([0.2, 0.02, 0.3, 0.02, 0.4, 0.5, 0.1])

    class TowardsThePole(srsik.PositioningSolver):
        def solve(self, q, wrist_velocity, **options):
            solution = super().solve(q, wrist_velocity, **options)
            qdot = solution.qdot.copy()
            qdot[[1, 3]] = -q[[1, 3]] / 0.05  # reaches zero quickly
            return srsik.Solution(
                qdot=qdot,
                scale=1.0,
                command=solution.command,
                measures=solution.measures,
                method="towards",
                arm=self.arm,
                q=q,
            )

    run = simulate(
        TowardsThePole(paper_arm),
        q0[:4],
        lambda t, q: np.zeros(3),
        2.0,
        0.05,
        "euler",
        progress=False,
    )
    assert run.status == "unsupported" and "north_pole" in run.message


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": 2.0}, "dt"),
        ({"duration": -1.0}, "duration"),
        ({"method": "rk45"}, "method"),
        ({"max_joint_rate": 0.0}, "max_joint_rate"),
    ],
)
def test_bad_parameters(paper_arm, kwargs, fragment):
    arguments = {"duration": 1.0, "dt": 0.01, "method": "rk4"} | kwargs
    with pytest.raises(InvalidParameterError, match=fragment):
        simulate(
            srsik.PositioningSolver(paper_arm),
            Q_P,
            lambda t, q: WRIST_VELOCITY,
            arguments.pop("duration"),
            **arguments,
        )


def test_progress_bar_does_not_disturb_the_run(paper_arm, capsys):
    run = simulate(
        srsik.PositioningSolver(paper_arm),
        Q_P,
        lambda t, q: WRIST_VELOCITY,
        0.05,
        0.01,
        progress=True,
    )
    assert run.completed


def test_a_run_diverging_at_once_still_holds_its_first_state(paper_arm):
    run = simulate(
        srsik.PositioningSolver(paper_arm),
        Q_P,
        lambda t, q: WRIST_VELOCITY,
        1.0,
        0.1,
        max_joint_rate=1e-6,
        progress=False,
    )
    assert run.status == "diverged" and len(run) == 1 and run.stop_time == 0.0


# ---------------------------------------------------------------- joint limits inside a step
IIWA = srsik.SRSArm.kuka_iiwa14()
Q_A = np.radians([70.0, 20.0, 20.0, 50.0, 50.0, 20.0, 0.0])  # experiment A's start
TWIST_A = np.array([0.0, 0.4, 0.0, 0.2, 0.0, 0.0])


def _iiwa_solver(reflected: bool) -> srsik.SingularityConsistentSolver:
    """The SC solver on the iiwa 14 (its limits) whose scale at Q_A is -1 (reflected) or +1;
    chosen by that effect, not by the value of elbow_sign."""
    for sign in (1, -1):
        solver = srsik.SingularityConsistentSolver(IIWA, elbow_sign=sign)
        if (solver.solve(Q_A, TWIST_A).scale < 0.0) == reflected:
            return solver
    raise AssertionError("no elbow branch with that scale")


class _Counting:
    """A solver wrapper that counts its solves."""

    def __init__(self, solver: srsik.SingularityConsistentSolver) -> None:
        self.solver, self.arm, self.limits, self.name = solver, solver.arm, solver.limits, "c"
        self.calls = 0

    def solve(self, q, twist):
        self.calls += 1
        return self.solver.solve(q, twist)


@pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")  # on purpose
def test_rk4_keeps_its_order_while_joint_limits_switch():
    """Experiment A's twist on the iiwa 14 for 2.5 s: the joint limits' active set changes
    several times (kappa leaves and reaches 1, the binding pair changes, and at S6 = 0 two
    joint rates jump by 3 rad/s). Against an independent adaptive integrator (DOP853, tolerance
    1e-12) RK4 with the located limit events is fourth order; plain RK4 is not."""
    from scipy.integrate import solve_ivp

    solver = _iiwa_solver(reflected=True)
    reference = solve_ivp(
        lambda t, q: solver.solve(q, TWIST_A).qdot,
        (0.0, 2.5),
        Q_A,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
    ).y[:, -1]
    command = ConstantTwist(TWIST_A)

    def error(dt: float, located: bool) -> float:
        run = simulate(solver, Q_A, command, 2.5, dt, progress=False, limit_events=located)
        assert run.completed
        return float(np.linalg.norm(run.q[-1] - reference))

    run = simulate(solver, Q_A, command, 2.5, 4e-3, progress=False)
    binding = {solver.solve(q, TWIST_A).limits.limiting_joints for q in run.q}
    assert len(binding) >= 4 and run.limit_active.any() and not run.limit_active.all()
    located = [error(dt, True) for dt in (4e-3, 2e-3)]
    assert located[0] < 1e-8 and located[1] < 1e-9
    assert located[0] / located[1] > 8.0  # third order or better
    assert error(2e-3, False) > 100.0 * located[1]


@pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")  # on purpose
def test_limit_events_keep_the_samples_on_the_grid_and_the_rows_the_solver_s():
    solver = _iiwa_solver(reflected=True)
    command = ConstantTwist(TWIST_A)
    run = simulate(solver, Q_A, command, 0.6, 4e-3, progress=False)
    plain = simulate(solver, Q_A, command, 0.6, 4e-3, progress=False, limit_events=False)
    assert np.array_equal(run.time, plain.time)
    assert not np.array_equal(run.q[-1], plain.q[-1])  # kappa leaves 1 at 0.49 s
    for k in (0, 100, 122, 123, 150):
        solution = solver.solve(run.q[k], TWIST_A)
        assert np.array_equal(run.qdot[k], solution.qdot)
        assert run.limit_scale[k] == solution.limits.velocity_scale


class _SlidingLimit:
    """Joint 1 driven towards 0.3 rad from both sides at 0.5 rad/s, "limited" above 0.3 rad:
    the rates switch on the surface q1 = 0.3 and point into it from both sides (the exact
    motion reaches it at 0.6 s and stays)."""

    def __init__(self, arm: srsik.SRSArm) -> None:
        self.arm, self.limits, self.name, self.calls = arm, srsik.LimitPolicy(), "sliding", 0

    def solve(self, q, twist):
        self.calls += 1
        above = q[0] > 0.3
        qdot = np.zeros(7)
        qdot[0] = -0.5 if above else 0.5
        return srsik.Solution(
            qdot=qdot,
            scale=1.0,
            command=np.asarray(twist, dtype=float),
            measures=srsik.singularity_measures(self.arm, q),
            method="sliding",
            arm=self.arm,
            q=q,
            limits=srsik.LimitStatus(0.5 if above else 1.0, (0,) if above else ()),
        )


def test_a_sliding_switching_surface_is_not_chased():
    """A switching surface the rates point into from both sides (a sliding motion no split can
    make smooth): the steps do not chase it (each restart would cross it back at once), a step
    costs what plain RK4 costs plus a few located events, and the state stays within one
    step's motion of the surface."""
    solver = _SlidingLimit(IIWA)
    q0 = np.array([0.0, 0.3, 0.2, -0.5, 0.1, 0.4, 0.0])
    run = simulate(solver, q0, lambda t, q: np.zeros(6), 2.0, 4e-3, progress=False)
    assert run.completed and np.abs(run.q[200:, 0] - 0.3).max() <= 0.5 * 4e-3
    assert solver.calls < 6 * (len(run) - 1)
    plain = _SlidingLimit(IIWA)  # plain RK4: 4 solves a step and the final sample
    simulate(plain, q0, lambda t, q: np.zeros(6), 2.0, 4e-3, progress=False, limit_events=False)
    assert plain.calls == 4 * (len(run) - 1) + 1


@pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")  # the reflected start
@pytest.mark.parametrize("reflected", [False, True], ids=["forwards", "reflected start"])
def test_twenty_seconds_along_a_line_with_the_limits_binding_stay_on_it(reflected):
    """Experiment A's twist on the iiwa 14 with its limits for 20 s at dt = 1 ms: joints reach
    their position limits, kappa falls to 4e-4 and the binding joints change, and the flange
    (its forward kinematics) stays on the commanded line to 1e-6 m (both starts: forwards on
    the start's branch, and the reflected one of a fixed opposite branch)."""
    solver = _iiwa_solver(reflected=reflected)
    run = simulate(solver, Q_A, ConstantTwist(TWIST_A), 20.0, 1e-3, progress=False)
    assert run.completed and run.limit_active.any()
    positions = IIWA.fk_batch(run.q)[:, :3, 3]
    direction = TWIST_A[:3] / np.linalg.norm(TWIST_A[:3])
    offsets = positions - positions[0]
    off_line = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
    assert off_line.max() < 1e-6


def test_a_step_too_long_for_the_position_limits_is_refused():
    """position_gain * dt > 1 lets one explicit step carry a joint past its limit: simulate
    and the follower refuse such a step up front instead of failing mid-run."""
    solver = srsik.SingularityConsistentSolver(IIWA)
    with pytest.raises(InvalidParameterError, match=r"dt=0\.2: must be <= 1 / position_gain"):
        simulate(solver, Q_A, ConstantTwist(TWIST_A), 20.0, 0.2, progress=False)
    gentle = srsik.SingularityConsistentSolver(IIWA, limits=srsik.LimitPolicy(position_gain=4.0))
    run = simulate(gentle, Q_A, ConstantTwist(TWIST_A), 0.4, 0.2, progress=False)
    assert run.completed
    unlimited = srsik.SingularityConsistentSolver(IIWA, limits=None)
    assert simulate(unlimited, Q_A, ConstantTwist(TWIST_A), 0.4, 0.2, progress=False).completed
