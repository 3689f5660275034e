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

import srsik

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
        np.zeros(200, dtype=bool),
        [_sensed(p) for p in tcp],
    )
    np.testing.assert_allclose(example.path_error(run), np.abs(drift), atol=1e-15)


def test_angle_and_stall_from_the_site_jacobian_and_qvel():
    """Cycle k's velocity is MuJoCo's Jacobian at its start times the qvel after it: known
    angles (0.3 rad, then 0 at 4 % of the commanded speed: a stall, excluded)."""
    jacobian = np.hstack([np.eye(3), np.zeros((3, 4))])
    qvel = [
        np.zeros(7),
        np.r_[np.cos(0.3), np.sin(0.3), 0, 0, 0, 0, 0],
        np.r_[0.04, 0, 0, 0, 0, 0, 0],
    ]
    sensed = [
        example.Sensed(np.zeros(7), v, np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3), jacobian)
        for v in qvel
    ]
    command = np.tile([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], (2, 1))
    none = np.zeros(2, dtype=bool)
    run = example.Run(
        "synthetic",
        np.array([0.0, 1e-3]),
        command,
        np.zeros((2, 7)),
        np.zeros((3, 7)),
        none,
        none,
        sensed,
    )
    angle, wanted, moving = example.angles_to_command(run)
    assert abs(angle[0] - 0.3) < 1e-15 and wanted.all()
    assert moving.tolist() == [True, False]


SECONDS = 7.0  # outwards, tangential, inwards and 0.5 s of the random segment
SC, DLS, CLIPPED = (
    "srsik Servo, SC solver",
    f"srsik Servo, DLS {example.DAMPING:g}",
    f"DLS {example.DAMPING:g}, per-joint clipping",
)


@pytest.fixture(scope="module")
def runs():
    return example.compare(SECONDS)


def _phase(run, name: str, after_blend: bool = False) -> np.ndarray:
    index = [phase for phase, _ in example.PHASES].index(name)
    mask = example.phase_of(run.time) == index
    if after_blend and index > 0:
        mask &= run.time >= example.PHASES[index - 1][1] + example.BLEND
    return mask


def test_mujoco_tracks_the_position_commands(runs):
    """The simulated arm (actuators plus feed-forward) is where the servo commanded it, and
    MuJoCo's TCP is where srsik's forward kinematics put it."""
    arm = example.iiwa_arm()
    for run, metrics in runs.values():
        assert metrics["max_tracking_error_rad"] < 1e-9
        tcp = np.array([s.tcp for s in run.sensed])
        fk = np.array([arm.fk(q)[:3, 3] for q in run.q_command[::50]])
        np.testing.assert_allclose(tcp[::50], fk, atol=1e-9)


def test_srsik_servo_moves_along_the_command_in_mujoco(runs):
    run, metrics = runs[SC]
    angle, wanted, moving = example.angles_to_command(run)
    exact = moving & ~run.off_direction & (run.reported_error == 0.0)  # not sliding
    assert exact.sum() > 0.5 * len(run)
    assert angle[exact].max() < 1e-9  # MuJoCo's site Jacobian times MuJoCo's qvel
    # The path error is the servo's Euler step q + dt qdot (first order in dt: it halves at
    # dt / 2), not a directional error.
    # With the slide along the hold sphere it also holds the arc's departure from the
    # commanded tangents (v^2 dt^2 / 2r a cycle).
    assert metrics["max_path_error_m"] < 2e-4
    assert metrics["max_orientation_drift_rad"] < 3e-5  # the Euler step too


def test_srsik_servo_keeps_its_limits_in_mujoco(runs):
    run, metrics = runs[SC]
    arm = example.iiwa_arm()
    servo, _ = example.servos(arm)[SC]
    assert np.all(np.abs(run.qdot) <= np.asarray(arm.velocity_limits) * (1 + 1e-12))
    accel = np.diff(np.vstack([np.zeros(7), run.qdot]), axis=0) / example.DT
    assert np.all(np.abs(accel) <= servo.acceleration_limits * (1 + 1e-9))
    qpos = np.array([s.qpos for s in run.sensed])
    assert np.all(qpos >= arm.lower_limits) and np.all(qpos <= arm.upper_limits)
    # The hold keeps the wrist at the hold margin, short of full extension, without chatter.
    r_hold = arm.shoulder_wrist_distance(servo.hold_margin)
    assert metrics["max_wrist_distance_m"] <= r_hold + 1e-9 < arm.outer_reach
    assert metrics["qdot4_flips_push"] == 0 and metrics["elbow_flips"] == 0


def test_srsik_servo_holds_an_outward_push_without_stalling_elsewhere(runs):
    run, metrics = runs[SC]
    assert metrics["held_s"] > 1.0  # pushing on at the hold margin for over a second
    assert metrics["stalled_outwards_s"] < 0.01  # the start from rest only
    # Inwards: the acceleration ramp, and where the blend leaves the slide band the joint-4
    # rate it asks for grows faster than its acceleration limit (one braking cycle, a ramp).
    assert metrics["stalled_inwards_s"] < 0.02


def test_srsik_servo_slides_along_the_hold_when_the_command_turns_tangential(runs):
    """Sideways at the hold (no noise): the arm slides along the hold sphere at the commanded
    speed, within the band's angle of the command, never beyond r_hold."""
    run, metrics = runs[SC]
    servo, _ = example.servos(example.iiwa_arm())[SC]
    assert metrics["stalled_tangential_s"] < 0.05
    assert metrics["tangential_progress"] >= 0.9
    assert metrics["qdot4_flips_tangential"] == 0
    bound = 2.0 * servo.hold_slide_angle
    assert metrics["max_slide_angle_rad"] <= bound and metrics["max_reported_error_rad"] <= bound
    r_hold = example.iiwa_arm().shoulder_wrist_distance(servo.hold_margin)
    assert metrics["max_wrist_distance_m"] <= r_hold + 1e-6


def test_dls_under_the_same_limits_leaves_the_commanded_direction(runs):
    """srsik.Servo with a DLS solver: the same hold, time scaling and limits, but the damped
    step is not along the command near full extension."""
    run, metrics = runs[DLS]
    sc = runs[SC][1]
    assert metrics["max_angle_rad"] > 0.1
    assert metrics["max_path_error_m"] > 20 * sc["max_path_error_m"]
    assert metrics["max_orientation_drift_rad"] > 100 * sc["max_orientation_drift_rad"]
    angle, _, moving = example.angles_to_command(run)
    pulled = moving & _phase(run, "inwards", after_blend=True)
    assert angle[pulled].max() > 1e-3  # off the line also when pulled back in


def test_clipped_dls_stalls_at_full_extension(runs):
    """The usual DLS servo (per-joint clipping) runs into the stretched arm, stalls there
    while pushed, stalls again when pulled back in, and drifts off the line; sliding along
    the reach sphere it does at full speed."""
    run, metrics = runs[CLIPPED]
    arm = example.iiwa_arm()
    assert metrics["max_wrist_distance_m"] > arm.outer_reach - 1e-4  # stretched out
    assert metrics["stalled_outwards_s"] > 0.5
    assert metrics["stalled_inwards_s"] > 0.2
    assert metrics["stalled_tangential_s"] < 0.1
    assert metrics["max_path_error_m"] > 1e-3 and metrics["max_angle_rad"] > 1.0


def test_example_prints_the_tables(capsys):
    results = example.main(seconds=0.3)
    out = capsys.readouterr().out
    assert "| servo | max path error (m) |" in out and "| stalled: outwards (s) |" in out
    assert set(results) == {SC, DLS, CLIPPED}
    assert all(f"| {name} |" in out for name in results)


def test_an_outward_push_played_in_mujoco_stays_on_its_line(monkeypatch):
    """The servo's position commands played kinematically in MuJoCo: 2.5 s of an outward
    push stops at the hold (ELBOW_HOLD), short of full extension by the hold margin, and the
    site never leaves the commanded line (MuJoCo's own forward kinematics)."""
    import mujoco

    monkeypatch.chdir(EXAMPLE.parents[1])
    menagerie = "tests/data/menagerie/iiwa14_kinematics.xml"
    arm = srsik.from_mjcf(
        menagerie,
        "base",
        "attachment_site",
        velocity_limits=srsik.SRSArm.kuka_iiwa14().velocity_limits,
    )
    model = mujoco.MjModel.from_xml_path(menagerie)
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "attachment_site")
    servo = srsik.Servo(srsik.SingularityConsistentSolver(arm, n=4), dt=0.001)
    q = np.radians([10, 40, 0, -70, 0, 60, 0])
    outwards = arm.wrist_center(q) - arm.shoulder
    push = np.concatenate([0.15 * outwards / np.linalg.norm(outwards), np.zeros(3)])
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    tcp = [data.site_xpos[site].copy()]
    for _ in range(2500):
        step = servo.step(q, push)
        q = step.q_next
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        tcp.append(data.site_xpos[site].copy())
    moved = np.array(tcp) - tcp[0]
    along = moved @ push[:3] / 0.15
    off_line = np.linalg.norm(moved - np.outer(along, push[:3] / 0.15), axis=1)
    r_hold = arm.shoulder_wrist_distance(servo.hold_margin)
    assert srsik.ServoStatus.ELBOW_HOLD in step.status
    assert abs(step.wrist_distance - r_hold) < 1e-6
    assert along[-1] > 0.05 and off_line.max() < 1e-5


def test_srsik_servo_slides_along_the_hold_under_command_noise():
    """1 mm/s of white noise on the sideways command at the hold: the slide band takes the
    noise's radial part off (both signs), so joint 4 does not chatter and the servo does not
    brake off the command (304 sign flips and 1.07 s of braking with the exact hold)."""
    arm = example.iiwa_arm()
    servo, flags = example.servos(arm)[SC]
    run = example.run_loop(SC, servo, 4.5, flags, noise=1e-3)
    metrics = example.measure(run, servo.acceleration_limits)
    assert metrics["tangential_progress"] >= 0.8
    assert metrics["qdot4_flips_tangential"] <= 30  # at least 10x fewer than 304
    assert metrics["braking_tangential_s"] <= 0.005  # a few cycles at most
    bound = 2.0 * servo.hold_slide_angle
    assert metrics["max_slide_angle_rad"] <= bound and metrics["max_reported_error_rad"] <= bound
    r_hold = arm.shoulder_wrist_distance(servo.hold_margin)
    assert metrics["max_wrist_distance_m"] <= r_hold + 1e-6


def test_the_exact_hold_still_stops_the_sideways_slide_under_noise():
    """hold_slide_angle=0, the exact stop/go hold: the same noisy slide crawls and joint 4
    chatters (the discontinuity the band removes)."""
    arm = example.iiwa_arm()
    solver = srsik.SingularityConsistentSolver(arm, n=example.SC_ORDER)
    servo = srsik.Servo(solver, example.DT, hold_slide_angle=0.0)
    run = example.run_loop(SC, servo, 4.5, example._srsik_flags, noise=1e-3)
    metrics = example.measure(run, servo.acceleration_limits)
    assert metrics["max_reported_error_rad"] == 0.0  # never off the command
    assert metrics["qdot4_flips_tangential"] > 100 and metrics["tangential_progress"] < 0.5
