"""The arm angle's gradient (srsik.model.arm_angle) against central differences of the angle
itself, its structure, and the self-motion identity of docs/derivation.md's section "The arm
angle at the velocity level"."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

import srsik
from conftest import MAPPED, _rigid
from srsik.exceptions import InvalidInputError, InvalidParameterError
from srsik.method.decomposition import complete_solution
from srsik.model import arm_angle, arm_angle_feedback, arm_angle_jacobian
from srsik.model.arm_angle import reference_plane_sine
from srsik.model.state import arm_state

TOOL = _rigid(0.4, [0.3, -1.0, 0.2], [0.02, -0.03, 0.11])
ARMS = {
    "paper": srsik.SRSArm.paper(),
    "iiwa14": srsik.SRSArm.kuka_iiwa14(),
    "iiwa7": srsik.SRSArm.kuka_iiwa7(),
    "med7": srsik.SRSArm.kuka_med7(),
    "lwr4": srsik.SRSArm.kuka_lwr4(),
    "mapped_with_tool": MAPPED.with_tool(TOOL),
}
H = 1e-6


def _wrapped(angle: float) -> float:
    return math.remainder(angle, 2.0 * math.pi)


def _difference(arm: srsik.SRSArm, q: np.ndarray, direction: np.ndarray) -> float:
    """Central difference of psi along ``direction`` (rad/s per unit step), wrapped."""
    return _wrapped(arm_angle(arm, q + H * direction) - arm_angle(arm, q - H * direction)) / (2 * H)


def _well_conditioned(arm: srsik.SRSArm, count: int, seed: int) -> list[np.ndarray]:
    """Random configurations where |J_psi| <= 20 (central differences at h = 1e-6 resolve the
    gradient to ~1e-8 there; near the undefined sets it grows without bound)."""
    rng = np.random.default_rng(seed)
    chosen = []
    while len(chosen) < count:
        q = rng.uniform(-math.pi, math.pi, 7)
        try:
            gradient = arm_angle_jacobian(arm, q)
        except InvalidInputError:
            continue
        if np.abs(gradient).max() <= 20.0:
            chosen.append(q)
    return chosen


@pytest.mark.parametrize("name", list(ARMS))
def test_gradient_matches_central_differences(name: str) -> None:
    arm = ARMS[name]
    worst = 0.0
    for q in _well_conditioned(arm, 60, seed=len(name)):
        gradient = arm_angle_jacobian(arm, q)
        for joint in range(7):
            step = np.zeros(7)
            step[joint] = 1.0
            worst = max(worst, abs(gradient[joint] - _difference(arm, q, step)))
    assert worst < 1e-7


@pytest.mark.parametrize("name", list(ARMS))
def test_gradient_along_random_rates(name: str) -> None:
    arm = ARMS[name]
    rng = np.random.default_rng(7)
    for q in _well_conditioned(arm, 40, seed=11):
        qdot = rng.normal(size=7)
        assert arm_angle_jacobian(arm, q) @ qdot == pytest.approx(
            _difference(arm, q, qdot), abs=1e-7 * np.linalg.norm(qdot)
        )


@pytest.mark.parametrize("name", list(ARMS))
def test_joints_1_and_5_to_7_do_not_change_psi(name: str) -> None:
    """Joint 1 turns E, W and the reference plane together; joints 5-7 move neither point. The
    gradient's zeros are exact, the differences show the angle itself does not change."""
    arm = ARMS[name]
    for q in _well_conditioned(arm, 10, seed=3):
        gradient = arm_angle_jacobian(arm, q)
        assert gradient[0] == 0.0 and not gradient[4:].any()
        for joint in (0, 4, 5, 6):
            step = np.zeros(7)
            step[joint] = 0.3
            assert _wrapped(arm_angle(arm, q + step) - arm_angle(arm, q)) == pytest.approx(
                0.0, abs=1e-12
            )


@pytest.mark.parametrize("name", list(ARMS))
def test_self_motion_swivels_the_elbow_at_the_derived_rate(name: str) -> None:
    """Along the arm's unit self-motion n the flange stays fixed (J n = 0), the elbow turns
    about the shoulder-wrist line (dE = omega u x (E - S), W fixed) and psi changes at omega =
    r_s S2 (n_sm . n_1..4) / D (model convention), the same as J_psi . n."""
    arm = ARMS[name]
    for q in _well_conditioned(arm, 20, seed=5):
        state = arm_state(arm, q)
        rates = complete_solution(state, np.zeros(6), scale=1.0, scale_over_s4=0.0)
        null = arm.rates_from_model(rates.null_vector)
        assert np.linalg.norm(null) == pytest.approx(1.0, abs=1e-12)
        derived = (
            state.r_s
            * state.sin[1]
            * float(state.self_motion @ rates.null_vector[:4])
            / state.self_motion_norm**2
        )
        assert derived >= 0.0  # the elbow swivels positively about the shoulder-wrist line
        assert arm_angle_jacobian(arm, q) @ null == pytest.approx(derived, abs=1e-12)
        assert _difference(arm, q, null) == pytest.approx(derived, abs=1e-7)
        assert np.abs(arm.jacobian(q) @ null).max() < 1e-12
        shoulder, elbow, wrist = arm.shoulder, arm.elbow(q), arm.wrist_center(q)
        u = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        elbow_rate = (arm.elbow(q + H * null) - arm.elbow(q - H * null)) / (2 * H)
        wrist_rate = (arm.wrist_center(q + H * null) - arm.wrist_center(q - H * null)) / (2 * H)
        np.testing.assert_allclose(elbow_rate, derived * np.cross(u, elbow - shoulder), atol=1e-8)
        np.testing.assert_allclose(wrist_rate, 0.0, atol=1e-8)


def test_position_ik_uses_the_model_arm_angle() -> None:
    position_ik_module = importlib.import_module("srsik.position_ik.arm_angle")
    assert position_ik_module.arm_angle is arm_angle
    assert srsik.arm_angle is arm_angle


@pytest.mark.parametrize("name", ["paper", "iiwa14", "mapped_with_tool"])
def test_undefined_arm_angle_is_refused_naming_q(name: str) -> None:
    arm = ARMS[name]
    signs, offsets = np.array(arm.joint_signs), np.array(arm.joint_offsets)

    def robot(model: np.ndarray) -> np.ndarray:
        return (model - offsets) / signs

    straight = robot(np.array([0.2, 0.7, -0.3, 0.0, 0.4, 0.5, 0.6]))  # S4 = 0: E on S-W
    q4 = 1.1  # the wrist centre above the shoulder: q2 = -alpha
    alpha = math.atan2(arm.d_ew * math.sin(q4), arm.d_se + arm.d_ew * math.cos(q4))
    on_axis = robot(np.array([0.2, -alpha, 0.0, q4, 0.4, 0.5, 0.6]))
    for q in (straight, on_axis):
        for function in (arm_angle, arm_angle_jacobian):
            with pytest.raises(InvalidInputError) as caught:
                function(arm, q)
            assert caught.value.argument == "q"
            assert "arm angle is undefined" in str(caught.value)


def test_gradient_stays_bounded_as_the_elbow_straightens() -> None:
    """psi is undefined at S4 = 0 but has a one-sided limit there (the elbow's offset from the
    shoulder-wrist line points along a direction fixed by q1..q3 and the sign of S4), so
    J_psi tends to a finite limit as S4 -> 0 from one side; the differences agree on the way
    (psi's round-off grows as eps / S4, so the step shrinks with S4)."""
    arm = ARMS["iiwa14"]
    step = np.array([0.0, 0.3, -0.5, 0.2, 0.0, 0.0, 0.0])
    sizes = []
    for s4 in (1e-1, 1e-2, 1e-4, 1e-6):
        q = np.array([0.2, 0.7, -0.3, math.asin(s4), 0.4, 0.5, 0.6])
        gradient = arm_angle_jacobian(arm, q)
        if s4 >= 1e-2:
            h = 1e-5 * s4
            difference = _wrapped(arm_angle(arm, q + h * step) - arm_angle(arm, q - h * step))
            assert gradient @ step == pytest.approx(difference / (2 * h), rel=1e-6)
        sizes.append(float(np.linalg.norm(gradient)))
    assert max(sizes[1:]) / min(sizes[1:]) < 1.05
    assert max(sizes) < 2.0


def test_feedback_holds_the_target_the_short_way_round() -> None:
    arm = ARMS["iiwa14"]
    q = np.array([0.2, 0.7, -0.3, 1.0, 0.4, 0.5, 0.6])
    psi = arm_angle(arm, q)
    elbow = arm.elbow_branch(q)
    assert arm_angle_feedback(arm, q, psi + 0.25, 2.0, target_elbow=elbow) == pytest.approx(
        0.5, abs=1e-14
    )
    assert arm_angle_feedback(
        arm, q, psi + 2 * math.pi - 0.1, 3.0, target_elbow=arm.elbow_branch(q)
    ) == pytest.approx(-0.3, abs=1e-12)
    assert arm_angle_feedback(arm, q, psi, 5.0, target_elbow=arm.elbow_branch(q)) == 0.0


@pytest.mark.parametrize(
    ("target", "gain", "parameter"),
    [
        (math.nan, 1.0, "target"),
        (math.inf, 1.0, "target"),
        ("0.1", 1.0, "target"),
        (0.0, -1.0, "gain"),
        (0.0, math.nan, "gain"),
        (0.0, True, "gain"),
    ],
)
def test_feedback_refuses_bad_parameters(target: object, gain: object, parameter: str) -> None:
    arm = ARMS["paper"]
    q = np.array([0.2, 0.7, -0.3, 1.0, 0.4, 0.5, 0.6])
    with pytest.raises(InvalidParameterError) as caught:
        arm_angle_feedback(arm, q, target, gain, target_elbow=1)  # type: ignore[arg-type]
    assert caught.value.parameter == parameter


def test_reference_plane_sine_is_the_angle_to_the_joint_1_axis() -> None:
    """|u x z| against the angle between the world shoulder-wrist line and the base z axis
    (the presets' base frame is the model's)."""
    arm = srsik.SRSArm.kuka_iiwa14()
    rng = np.random.default_rng(4)
    shoulder = np.array([0.0, 0.0, arm.d_bs])
    for q in rng.uniform(-1.5, 1.5, (20, 7)):
        line = arm.wrist_center(q) - shoulder
        angle = math.acos(line[2] / np.linalg.norm(line))
        assert reference_plane_sine(arm, q) == pytest.approx(math.sin(angle), abs=1e-14)


def test_the_hold_target_is_turned_by_pi_on_the_other_elbow_branch() -> None:
    arm = srsik.SRSArm.kuka_iiwa14()
    q = np.array([0.2, 0.7, -0.3, 1.0, 0.4, 0.5, 0.6])
    psi, elbow = arm_angle(arm, q), arm.elbow_branch(q)
    assert arm_angle_feedback(arm, q, psi, 2.0, target_elbow=elbow) == 0.0
    other = arm_angle_feedback(arm, q, psi - math.pi + 0.1, 2.0, target_elbow=-elbow)
    assert other == pytest.approx(0.2, abs=1e-13)
    for bad in (0, 2, True, 1.5, np.ones(2), None):
        with pytest.raises(InvalidParameterError, match="target_elbow"):
            arm_angle_feedback(arm, q, psi, 2.0, target_elbow=bad)  # type: ignore[arg-type]
