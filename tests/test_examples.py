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
    scale = load("batch_workspace_study").main(count=2_000)
    out = capsys.readouterr().out
    assert "2000 configurations solved" in out and "5 random rows equal single solves" in out
    # |b| <= 1 always; b = 1 outside the singular region on the elbow_sign branch when no limit
    # binds, -1 on the other branch, so both occur among random configurations.
    assert np.abs(scale).max() <= 1.0
    assert (scale == 1.0).any() and (scale == -1.0).any()
