"""The example scripts run (short versions) and print what they promise."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_through_the_elbow_short_run(capsys):
    # 0.6 s is enough for the first S4 = 0 crossing from the paper's q(0).
    load("through_the_elbow").main(duration=0.6, dt=5e-3)
    out = capsys.readouterr().out
    assert "S4 = 0 crossings (s): 0.33" in out
    error = float(out.split("largest directional error: ")[1].split(" rad")[0])
    assert error < 1e-9


def test_tangent_circle_short_run(capsys):
    # 6 s of a 6 s circle: the tangency point is reached at 3 s.
    run = load("tangent_circle").main(duration=6.0, dt=1e-2)
    out = capsys.readouterr().out
    assert "S4 = 0 crossings (s): 3.000" in out
    assert "scale b between 1.000 and 1.000" in out
    assert run.completed


def test_mujoco_iiwa_short_run(capsys):
    """MuJoCo's own kinematics of pybullet's iiwa URDF sees the flange stay on the line."""
    import pytest

    pytest.importorskip("mujoco")
    pytest.importorskip("pybullet_data")
    pytest.importorskip("yourdfpy")
    result = load("mujoco_iiwa_through_singularity").main(duration=1.5, dt=5e-3)
    assert result["crossings"] >= 1  # the elbow passed through S4 = 0
    assert result["max_distance_from_line_m"] < 1e-9
    assert result["srsik_vs_mujoco_m"] < 1e-9
    assert result["max_orientation_drift_rad"] < 1e-9
    assert result["peak_rate_over_limit"] <= 1.0
    assert "MuJoCo measurement" in capsys.readouterr().out


def test_batch_workspace_study_short_run(capsys):
    scale, fixed_scale = load("batch_workspace_study").main(count=2_000)
    out = capsys.readouterr().out
    assert "2000 configurations solved" in out and "5 random rows equal single solves" in out
    # |b| <= 1 always. By default every row moves forwards on its own branch (b >= 0); on a
    # fixed branch b = -1 on the other one, so both signs occur among random configurations.
    assert np.abs(scale).max() <= 1.0 and np.abs(fixed_scale).max() <= 1.0
    assert (scale >= 0.0).all() and (scale == 1.0).any()
    assert (fixed_scale == 1.0).any() and (fixed_scale == -1.0).any()
    assert 0.3 < (fixed_scale < 0.0).mean() < 0.7


def _between(out: str, before: str, after: str) -> list[float]:
    """Every number printed between ``before`` and ``after`` in ``out``."""
    return [float(part.split(after)[0]) for part in out.split(before)[1:]]


def test_follow_tangent_circles_short_run(capsys, tmp_path):
    runs = load("follow_tangent_circles").main(speed=0.3, dt=4e-3, figure=tmp_path / "c.png")
    out = capsys.readouterr().out
    assert (tmp_path / "c.png").stat().st_size > 0
    # Each arc runs 1.4 rad of its circle up to the contact: s = 1.4 r.
    for radius in (0.15, 0.3, 0.45):
        assert f"contact: tangent (outer boundary) at s = {1.4 * radius:.4f} m" in out
    assert out.count("scale b between 1.000000 and 1.000000") == 3
    assert len(runs) == 3
    for run in runs.values():
        assert np.all(run.scale == 1.0)  # full speed through the stretched configuration
        assert run.elbow_index[0] > 0.5 and run.elbow_index[-1] < -0.5  # S4 changed sign
        assert run.position_error.max() < 1e-9 and run.orientation_error.max() < 1e-9
        assert any(event.kind == "tangent" for event in run.events)
        assert run.held_at is None
    assert max(_between(out, "largest pose error: ", " m")) < 1e-9


def test_follow_inner_tangent_line_short_run(capsys):
    run = load("follow_inner_tangent_line").main(speed=0.1, dt=4e-3)
    out = capsys.readouterr().out
    assert "contact: tangent (inner boundary) at s = 0.2500 m" in out
    # The folded arm: the wrist comes to |d3 - d5| = 0.05 m from the shoulder.
    assert abs(_between(out, "distance at the samples: ", " m")[0] - 0.05) < 1e-4
    assert np.all(run.scale == 1.0)
    assert run.elbow_index[0] > 0.4 and run.elbow_index[-1] < -0.4
    assert run.s[-1] == 0.5
    assert run.position_error.max() < 1e-9 and run.orientation_error.max() < 1e-8


def test_follow_tangent_spline_short_run(capsys):
    run = load("follow_tangent_spline").main(speed=0.3, dt=4e-3)
    out = capsys.readouterr().out
    assert "contact: tangent (outer boundary)" in out
    assert _between(out, "equal to ", " m")[0] < 1e-12  # the user's SplinePath is the same
    assert np.all(run.scale == 1.0)
    assert run.elbow_index[0] > 0.5 and run.elbow_index[-1] < -0.5
    assert run.position_error.max() < 1e-9 and run.orientation_error.max() < 1e-9


def test_follow_corner_policies_short_run(capsys):
    runs = load("follow_corner_policies").main(speed=0.3, dt=5e-3, duration=2.5)
    out = capsys.readouterr().out
    corner = _between(out, "contact: turning (outer boundary) at s = ", " m")[0]
    end = _between(out, "(path end ", " m)")[0]
    reflect, hold, passed = runs["reflect"], runs["hold"], runs["pass"]
    assert [event.kind for event in reflect.events] == ["reflect"]
    assert [event.kind for event in hold.events] == ["hold"]
    assert [event.kind for event in passed.events] == ["pass"]
    for run in runs.values():
        assert abs(run.events[0].s - corner) < 1e-3
        assert run.elbow_index[0] > 0.9
        assert run.position_error.max() < 1e-6
    # reflect: back to the start of the path, on the other elbow branch.
    assert reflect.s[-1] == 0.0 and reflect.elbow_index[-1] < -0.9 and reflect.held_at is None
    # hold: stopped at the corner, stretched, with zero joint rates from then on.
    assert hold.held_at is not None and abs(hold.s[-1] - corner) < 1e-3
    assert abs(hold.elbow_index[-1]) < 1e-6
    assert np.all(hold.qdot[hold.time >= hold.held_at] == 0.0)
    assert "largest joint rate after the hold: 0.0e+00 rad/s" in out
    # pass: on along the second segment to the end, on the other elbow branch.
    assert passed.held_at is None and abs(passed.s[-1] - end) < 1e-4
    assert passed.elbow_index[-1] < -0.9


def test_follow_exit_policies_short_run(capsys):
    runs = load("follow_exit_policies").main(speed=0.3, dt=5e-3, duration=1.8)
    out = capsys.readouterr().out
    assert "contact: transversal (outer boundary) at s = 0.2000 m" in out
    reflect = runs["reflect"]
    assert [event.kind for event in reflect.events] == ["reflect"]
    assert reflect.s[-1] == 0.0 and reflect.elbow_index[-1] < -0.9
    # "pass" holds like "hold": no path continues inside beyond a transversal contact.
    for policy in ("hold", "pass"):
        run = runs[policy]
        assert [event.kind for event in run.events] == ["hold"]
        assert run.held_at is not None and abs(run.s[-1] - 0.2) < 1e-3
        assert np.all(run.qdot[run.time >= run.held_at] == 0.0)
    for run in runs.values():
        assert run.position_error.max() < 1e-6 and run.orientation_error.max() < 1e-6


def test_follow_your_own_path_short_run(capsys):
    run = load("follow_your_own_path").main(speed=0.2, dt=5e-3)
    out = capsys.readouterr().out
    assert "boundary contacts: none" in out
    assert np.all(run.scale == 1.0) and not run.events
    assert abs(run.s[-1] - 0.22) < 1e-9  # 0.1 m of line and 0.6 rad of a 0.2 m circle
    assert run.position_error.max() < 1e-8 and run.orientation_error.max() < 1e-8
    assert _between(out, "at most ", "% of")[0] < 100


def test_arm_angle_within_limits(capsys):
    """The default limit policy parks joint 7 on its limit; the interval policy keeps every
    joint clear, and the flange moves exactly in both runs."""
    default, interval = load("arm_angle_within_limits").main()
    out = capsys.readouterr().out
    assert "default limit policy:" in out and "ArmAngleInterval:" in out
    assert default["min_distance"] < 1e-3 and default["time_at_limit"] > 0.5
    assert interval["min_distance"] > 0.2 and interval["time_at_limit"] == 0.0
    for result in (default, interval):
        assert result["completed"] and result["scale"] == (1.0, 1.0)
        assert max(result["linear_error"], result["angular_error"]) < 1e-12
