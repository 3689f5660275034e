"""Bad inputs of the viewer's functions are refused by name (an SrsikError), never reshaped,
passed on as NaN or ignored; and load_run reads the trajectory files srsik reproduce writes,
checked against the arm's own wrist centres."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.viewer import Drive, Timeline, export_html, load_run, pose_twist, servo_step

START = np.radians([20, 50, -10, -70, 30, 60, 0])


@pytest.fixture(scope="module")
def arm():
    return srsik.SRSArm.kuka_iiwa14()


@pytest.fixture(scope="module")
def trajectory(arm):
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    twist = np.array([0.05, 0.0, 0.05, 0.0, 0.0, 0.2])
    return srsik.simulate(solver, START, srsik.ConstantTwist(twist), 0.3, 0.01, progress=False)


def test_a_commanded_path_of_another_shape_or_with_nan_is_refused(arm, trajectory) -> None:
    for bad in (np.zeros((6, 2)), np.zeros((5, 2)), np.zeros(3)):
        with pytest.raises(InvalidParameterError, match="commanded"):
            Timeline.from_run(trajectory, arm, bad)
    with pytest.raises(InvalidParameterError, match="commanded"):
        Timeline.from_run(trajectory, arm, np.full((4, 3), np.nan))


def test_non_finite_rates_and_scales_are_refused_by_name(arm, trajectory) -> None:
    timeline = Timeline.from_run(trajectory, arm)
    fields = dict(time=timeline.time, q=timeline.q, qdot=timeline.qdot, scale=timeline.scale)
    for name in ("qdot", "scale"):
        bad = dict(fields, **{name: np.full_like(fields[name], np.nan)})
        with pytest.raises(InvalidParameterError, match=name):
            Timeline(arm, commanded=timeline.commanded, **bad)


def test_pose_twist_refuses_a_nan_gain_and_negative_caps() -> None:
    target = np.eye(4)
    target[:3, 3] = [0.1, 0.0, 0.0]
    with pytest.raises(InvalidParameterError, match="gain"):
        pose_twist(np.eye(4), target, math.nan, 0.3, 1.0)
    for name, caps in (("max_speed", (-0.3, 1.0)), ("max_turn", (0.3, math.nan))):
        with pytest.raises(InvalidParameterError, match=name):
            pose_twist(np.eye(4), target, 4.0, *caps)
    assert pose_twist(np.eye(4), target, 4.0, math.inf, math.inf)[:3] == pytest.approx(
        [0.4, 0.0, 0.0]
    )


def test_a_step_function_that_returns_a_bad_configuration_is_refused(arm) -> None:
    with pytest.raises(InvalidInputError, match="step"):
        Drive(arm, step=lambda q, twist: np.zeros(4)).update(START)
    with pytest.raises(InvalidInputError, match="step"):
        Drive(arm, step=lambda q, twist: np.full(7, np.nan)).update(START)
    with pytest.raises(InvalidParameterError, match="elbow"):
        Drive(arm).set_arm_angle(0.0, elbow=5)
    with pytest.raises(InvalidParameterError, match="max_speed"):
        Drive(arm, max_speed=-1.0)


def test_the_drive_takes_the_servos_control_period(arm) -> None:
    servo = srsik.Servo(srsik.SingularityConsistentSolver(arm, n=4), dt=0.002)
    assert Drive(arm, servo_step(servo)).dt == 0.002
    with pytest.raises(InvalidParameterError, match="dt"):
        Drive(arm, servo_step(servo), dt=0.01)


def test_export_refuses_an_arm_or_a_path_beside_a_timeline_and_a_non_bool_ghosts(
    arm, trajectory, tmp_path
) -> None:
    pytest.importorskip("viser", reason="viser (srsik[view]) is missing")
    timeline = Timeline.from_run(trajectory, arm)
    out = tmp_path / "run.html"
    with pytest.raises(InvalidParameterError, match="arm"):
        export_html(timeline, out, srsik.SRSArm.paper())
    with pytest.raises(InvalidParameterError, match="commanded"):
        export_html(timeline, out, commanded=np.zeros((2, 3)))
    with pytest.raises(InvalidParameterError, match="ghosts"):
        export_html(timeline, out, ghosts="no")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="directory"):
        export_html(timeline, tmp_path)
    assert not out.exists()


def test_load_run_reads_a_trajectory_file_with_the_arm_that_made_it(
    arm, trajectory, tmp_path
) -> None:
    path = trajectory.save(tmp_path / "C_run.npz")
    with pytest.raises(InvalidParameterError, match="--arm"):
        load_run(path)  # the file keeps no arm: say how to give one
    timeline = load_run(path, arm)
    assert np.array_equal(timeline.q, trajectory.q) and np.array_equal(
        timeline.time, trajectory.time
    )
    # The commanded line starts at the TCP and runs along the twist's linear part.
    assert timeline.commanded[0] == pytest.approx(arm.fk(START)[:3, 3])
    assert timeline.commanded[-1] - timeline.commanded[0] == pytest.approx(
        [0.05 * 0.3, 0.0, 0.05 * 0.3]
    )
    with pytest.raises(InvalidParameterError, match="did not make"):
        load_run(path, srsik.SRSArm.paper())


def test_load_run_gives_its_own_reason_for_a_file_that_is_no_archive(tmp_path) -> None:
    page = tmp_path / "page.html"
    page.write_text("<!doctype html>")
    with pytest.raises(InvalidParameterError, match="not an .npz archive") as caught:
        load_run(page)
    assert "pickle" not in str(caught.value)
