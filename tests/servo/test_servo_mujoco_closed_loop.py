"""The streaming servo in a MuJoCo closed loop (examples/servo_mujoco_teleoperation.py).

Menagerie's iiwa 14 simulated at 1 kHz with its position actuators, teleoperated through full
extension; every figure is measured in MuJoCo's kinematics (site pose, site Jacobian, qvel),
not in srsik's.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "servo_mujoco_teleoperation.py"


def _load():
    spec = importlib.util.spec_from_file_location("servo_mujoco_teleoperation", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


example = _load()


def _sensed(tcp: np.ndarray) -> object:
    zero = np.zeros(7)
    return example.Sensed(zero, zero, tcp, np.eye(3), tcp, np.zeros(3), np.zeros((3, 7)))


def test_path_error_is_the_distance_from_the_commanded_line():
    """A TCP that runs along x while drifting along y by a known amount, commanded along x."""
    time = np.arange(200) * 1e-3
    drift = 0.02 * np.sin(np.linspace(0.0, 3.0, 201))
    tcp = np.column_stack([np.linspace(0.0, 0.1, 201), drift, np.zeros(201)])
    command = np.tile([0.5, 0.0, 0.0, 0.0, 0.0, 0.0], (200, 1))
    run = example.Run(
        "synthetic",
        time,
        command,
        np.zeros((200, 7)),
        np.zeros((201, 7)),
        np.zeros(200, dtype=bool),
        [_sensed(p) for p in tcp],
    )
    np.testing.assert_allclose(example.path_error(run), np.abs(drift), atol=1e-15)
