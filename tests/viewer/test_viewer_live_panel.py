"""The live viewer's side panel and drive (srsik.viewer.LiveViewer) on loopback, without a
browser: the readout and bars from the first sample on, the fins at an undefined arm angle,
the toggles, the arm-angle slider, the plot gaps, and the real srsik.Servo in real time."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import srsik
from srsik.model.arm_angle import arm_angle
from srsik.viewer import Drive, LiveViewer, Timeline, servo_drive

pytest.importorskip("viser", reason="viser (srsik[view]) is missing")

BENT = np.radians([0, 30, 0, 60, 0, -60, 0])
SWIVELLED = np.radians([10, 40, -20, 70, 10, -50, 30])
STRETCHED = np.radians([40, 0, 30, 0, 20, 10, 0])  # q4 = 0: the arm angle is undefined


@pytest.fixture(scope="module")
def arm():
    return srsik.SRSArm.kuka_iiwa14()


def _timeline(arm: srsik.SRSArm, *q: np.ndarray, qdot: np.ndarray | None = None) -> Timeline:
    n = len(q)
    rates = np.zeros((n, 7)) if qdot is None else qdot
    return Timeline(
        arm, np.arange(n, dtype=float), np.stack(q), rates, np.ones(n), np.zeros((0, 3))
    )


@pytest.fixture
def viewer_of():
    viewers: list[LiveViewer] = []

    def make(timeline: Timeline, drive: Drive | None = None) -> LiveViewer:
        viewers.append(LiveViewer(timeline, port=0, drive=drive))
        return viewers[-1]

    yield make
    for viewer in viewers:
        viewer.close()


def test_the_readout_and_the_bars_show_the_first_sample_at_start(arm, viewer_of) -> None:
    qdot = np.zeros((2, 7))
    qdot[0] = [0.1, 0.0, 0.0, 0.5, 0.0, 0.0, 0.2]
    viewer = viewer_of(_timeline(arm, SWIVELLED, BENT, qdot=qdot))
    text = viewer.text.content
    s4 = math.sin(arm.joint_signs[3] * SWIVELLED[3] + arm.joint_offsets[3])
    assert "t = 0.000 s" in text and f"S4 = {s4:+.4f}" in text
    expected = 100 * np.abs(qdot[0]) / np.array(arm.velocity_limits)
    assert [bar.value for bar in viewer.bars] == pytest.approx(expected)
    assert f"fastest joint: 4 at {expected[3]:.0f} %" in text


def test_the_fins_follow_the_arm_where_the_arm_angle_is_undefined(arm, viewer_of) -> None:
    viewer = viewer_of(_timeline(arm, BENT, STRETCHED))
    viewer.clock = 1.0
    viewer.tick(0.0)
    starts = np.array(viewer.stage.fins.points)[:, 0]
    joints = [arm.shoulder, arm.elbow(STRETCHED), arm.wrist_center(STRETCHED)]
    assert np.allclose(starts, joints, atol=1e-6)
    assert "undefined" in viewer.text.content


def test_unticking_the_branch_fins_hides_them_while_paused_and_while_driving(
    arm, viewer_of
) -> None:
    viewer = viewer_of(_timeline(arm, SWIVELLED), Drive(arm))
    assert viewer.stage.ghost_lines.visible
    viewer.show_ghosts.value = False
    viewer.tick(0.0)  # paused, the same sample
    assert not viewer.stage.ghost_lines.visible
    viewer.show_ghosts.value = True
    viewer.tick(0.0)
    assert viewer.stage.ghost_lines.visible
    viewer.driving.value = True
    viewer.show_ghosts.value = False
    viewer.tick(0.01)
    assert not viewer.stage.ghost_lines.visible


def test_the_panel_follows_the_driven_arm(arm, viewer_of) -> None:
    viewer = viewer_of(_timeline(arm, BENT), Drive(arm))
    viewer.driving.value = True
    viewer.gizmo.position = arm.fk(BENT)[:3, 3] + np.array([0.05, 0.0, 0.0])
    q = viewer.q.copy()
    viewer.tick(0.01)  # one control period of 10 ms
    assert "driving" in viewer.text.content
    expected = 100 * np.abs(viewer.q - q) / 0.01 / np.array(arm.velocity_limits)
    assert max(bar.value for bar in viewer.bars) > 0.0
    assert [bar.value for bar in viewer.bars] == pytest.approx(np.minimum(expected, 100.0))
    s4 = math.sin(arm.joint_signs[3] * viewer.q[3] + arm.joint_offsets[3])
    assert f"S4 = {s4:+.4f}" in viewer.text.content


def test_the_arm_angle_slider_starts_at_the_arm_and_is_reset_when_driving_starts(
    arm, viewer_of
) -> None:
    viewer = viewer_of(_timeline(arm, SWIVELLED, BENT), Drive(arm))
    assert viewer.psi.value == pytest.approx(math.degrees(arm_angle(arm, SWIVELLED)), abs=1e-5)
    viewer.hold_psi.value = True
    viewer.clock = 1.0
    viewer.tick(0.0)  # the second sample shown, then driving starts from it
    viewer.driving.value = True
    assert viewer.psi.value == pytest.approx(math.degrees(arm_angle(arm, BENT)), abs=1e-5)
    for _ in range(30):
        viewer.tick(0.01)  # holding the untouched slider keeps the arm angle
    assert arm_angle(arm, viewer.q) == pytest.approx(arm_angle(arm, BENT), abs=1e-6)


def test_the_arm_angle_plot_has_gaps_where_it_is_undefined(arm, viewer_of) -> None:
    viewer = viewer_of(_timeline(arm, BENT, STRETCHED, SWIVELLED))
    _, psi = viewer.plots["arm angle (deg)"].data
    assert math.isnan(psi[1])
    assert psi[[0, 2]] == pytest.approx(
        np.degrees([arm_angle(arm, BENT), arm_angle(arm, SWIVELLED)])
    )


def test_the_servo_drive_moves_in_real_time_and_reaches_a_50_mm_target_within_1_5_s(
    arm, viewer_of
) -> None:
    drive = servo_drive(arm)
    servo = drive.step.servo
    assert isinstance(servo, srsik.Servo) and drive.dt == servo.dt == 0.001
    viewer = viewer_of(_timeline(arm, BENT), drive)
    viewer.driving.value = True
    target = arm.fk(BENT)[:3, 3] + np.array([0.05, 0.0, 0.0])
    viewer.gizmo.position = target
    for _ in range(45):  # 1.5 s of ticks at 30 Hz
        viewer.tick(1 / 30)
    assert servo.time == pytest.approx(1.5, abs=0.002)  # one 1 ms servo cycle per ms of ticks
    assert np.linalg.norm(arm.fk(viewer.q)[:3, 3] - target) < 1e-3


def test_a_slow_tick_catches_up_on_at_most_the_lag_bound(arm, viewer_of) -> None:
    from srsik.viewer.live import MAX_DRIVE_LAG

    drive = servo_drive(arm)
    viewer = viewer_of(_timeline(arm, BENT), drive)
    viewer.driving.value = True
    viewer.tick(5.0)  # a stall: the drive does not try to run 5 s at once
    assert drive.step.servo.time == pytest.approx(MAX_DRIVE_LAG, abs=0.002)


def test_unlimited_joints_have_no_rate_ratio_and_the_readout_skips_them(arm, viewer_of) -> None:
    limits = list(arm.velocity_limits)
    limits[0] = math.inf
    half = dataclasses.replace(arm, velocity_limits=tuple(limits))
    qdot = np.array([[2.0, 0, 0, 0, 0, 0, 0.1]])
    timeline = _timeline(half, BENT, qdot=qdot)
    ratio = timeline.rate_ratio[0]
    assert math.isnan(ratio[0]) and ratio[6] == pytest.approx(0.1 / limits[6])
    viewer = viewer_of(timeline)
    assert f"fastest joint: 7 at {100 * 0.1 / limits[6]:.0f} %" in viewer.text.content
    assert viewer.bars[0].value == 0.0
    none = dataclasses.replace(arm, velocity_limits=None)
    assert np.isnan(_timeline(none, BENT, qdot=qdot).rate_ratio).all()
    assert "no rate limits" in viewer_of(_timeline(none, BENT, qdot=qdot)).text.content
