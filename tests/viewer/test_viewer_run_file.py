"""RUN.npz (srsik.viewer.save_run / load_run) and the readouts of a Timeline, checked against
the solver's own measures, the arm's Jacobian and the commanded motion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.model.arm_angle import arm_angle
from srsik.viewer import FORMAT, Timeline, load_run, save_run


@pytest.fixture(scope="module")
def crossing():
    """The iiwa pushed straight out through full extension (S4 = 0) and back."""
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.radians([0, 30, 0, 60, 0, -60, 0])
    out = arm.fk(q)[:3, 3] - arm.shoulder
    twist = np.concatenate([0.3 * out / np.linalg.norm(out), np.zeros(3)])
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    trajectory = srsik.simulate(solver, q, srsik.ConstantTwist(twist), 1.5, 0.01, progress=False)
    return arm, twist, trajectory


@pytest.fixture(scope="module")
def follow():
    arm = srsik.SRSArm.paper()
    q0 = np.array([0.3, 0.8, 0.1, 1.2, 0.2, 0.6, 0.1])
    start = arm.fk(q0)
    end = start.copy()
    end[:3, 3] += [0.05, 0.0, 0.02]
    path = srsik.StraightPath(start, end)
    solver = srsik.SingularityConsistentSolver(arm, backend="numpy")
    run = srsik.PathFollower(solver, path, 0.2).run(q0, 0.2, dt=0.01, progress=False)
    samples = np.array([path.pose(s)[:3, 3] for s in np.linspace(path.s_start, path.s_end, 20)])
    return arm, run, samples, path


def test_a_trajectory_round_trips_with_its_arm(tmp_path, crossing) -> None:
    arm, _, trajectory = crossing
    tool = np.eye(4)
    tool[:3, 3] = [0.0, 0.01, 0.05]
    base = np.eye(4)
    base[:3, 3] = [0.1, -0.2, 0.3]
    arm = dataclasses.replace(arm.with_tool(tool), base_pose=base, name="iiwa on a table")
    written = save_run(tmp_path / "run", trajectory, arm)
    assert written.name == "run.npz"
    loaded = load_run(written)
    assert loaded.arm == arm and loaded.arm.name == "iiwa on a table"
    assert loaded.arm.velocity_limits == arm.velocity_limits  # finite and inf limits alike
    for name in ("time", "q", "qdot", "scale", "commanded"):
        assert np.array_equal(
            getattr(loaded, name), getattr(Timeline.from_run(trajectory, arm), name)
        )
    assert loaded.label == trajectory.solver_name
    with np.load(written) as data:
        assert str(data["format"][()]) == FORMAT


def test_a_follow_run_round_trips_with_its_path(tmp_path, follow) -> None:
    arm, run, samples, path = follow
    loaded = load_run(save_run(tmp_path / "follow.npz", run, arm, commanded=samples))
    assert np.array_equal(loaded.q, run.q) and np.array_equal(loaded.scale, run.scale)
    assert np.array_equal(loaded.commanded, samples)
    assert loaded.label == "path follower"
    # The path itself: samples of its origin, from its start to its end.
    sampled = Timeline.from_run(run, arm, commanded=path).commanded
    assert sampled.shape == (200, 3)
    assert np.allclose(sampled[[0, -1]], samples[[0, -1]], atol=1e-12)
    line = samples[-1] - samples[0]
    off_line = np.cross(sampled - samples[0], line / np.linalg.norm(line))
    assert np.abs(off_line).max() < 1e-12


def test_the_readouts_agree_with_the_solver_and_the_jacobian(crossing) -> None:
    arm, _, trajectory = crossing
    timeline = Timeline.from_run(trajectory, arm)
    assert np.allclose(timeline.s4, trajectory.measures["s4"], atol=1e-12)
    assert timeline.s4.min() < 0 < timeline.s4.max()  # the run crosses the elbow boundary
    for k in range(0, len(timeline), 17):
        q = trajectory.q[k]
        assert timeline.sigma_min[k] == pytest.approx(
            np.linalg.svd(arm.jacobian(q), compute_uv=False).min(), rel=1e-12
        )
        psi = timeline.arm_angle[k]
        assert math.isnan(psi) or psi == pytest.approx(arm_angle(arm, q))
        assert np.allclose(timeline.tcp[k], arm.fk(q)[:3, 3], atol=1e-12)
    limits = np.array(arm.velocity_limits)
    assert np.allclose(timeline.rate_ratio * limits, np.abs(trajectory.qdot))


def test_the_commanded_path_of_a_constant_twist_is_its_straight_line(crossing) -> None:
    arm, twist, trajectory = crossing
    commanded = Timeline.from_run(trajectory, arm).commanded
    expected = arm.fk(trajectory.q[0])[:3, 3] + np.outer(trajectory.time, twist[:3])
    assert np.allclose(commanded, expected, atol=1e-12)


def test_frames_spread_over_the_run(crossing) -> None:
    arm, _, trajectory = crossing
    timeline = Timeline.from_run(trajectory, arm)
    frames = timeline.frames(40)
    assert frames[0] == 0 and frames[-1] == len(timeline) - 1 and len(frames) == 40
    assert np.all(np.diff(frames) > 0)
    assert np.array_equal(timeline.frames(10_000), np.arange(len(timeline)))
    with pytest.raises(InvalidParameterError, match="count"):
        timeline.frames(1)


def test_bad_files_and_arguments_are_refused_by_name(tmp_path, crossing) -> None:
    arm, _, trajectory = crossing
    with pytest.raises(InvalidParameterError, match="arm"):
        save_run(tmp_path / "x.npz", trajectory)
    with pytest.raises(InvalidParameterError, match="run"):
        save_run(tmp_path / "x.npz", np.zeros(3), arm)
    with pytest.raises(InvalidParameterError, match="path"):
        save_run(3, trajectory, arm)
    text = tmp_path / "text.npz"
    text.write_text("not an archive")
    with pytest.raises(InvalidParameterError, match="not an .npz archive"):
        load_run(text)
    partial = tmp_path / "partial.npz"
    np.savez(partial, format=np.array(FORMAT), time=np.zeros(1))
    with pytest.raises(InvalidParameterError, match="missing"):
        load_run(partial)
    other = tmp_path / "other.npz"
    good = load_run(save_run(tmp_path / "good.npz", trajectory, arm))
    np.savez(
        other,
        format=np.array("srsik-run/0"),
        arm="{}",
        label="x",
        time=good.time,
        q=good.q,
        qdot=good.qdot,
        scale=good.scale,
        commanded=good.commanded,
    )
    with pytest.raises(InvalidParameterError, match="format"):
        load_run(other)
    with pytest.raises(InvalidParameterError, match="time"):
        Timeline(arm, good.time[::-1], good.q, good.qdot, good.scale, good.commanded)
    with pytest.raises(InvalidParameterError, match="q"):
        Timeline(arm, good.time, good.q[:, :4], good.qdot, good.scale, good.commanded)
