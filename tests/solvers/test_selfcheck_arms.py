"""``srsik selfcheck`` on any arm: presets by name, a URDF or MJCF chain, and the S4 = 0 and
S6 = 0 checks at exactly zero model angles whatever the arm's joint convention."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import srsik
from srsik.exceptions import InvalidParameterError
from srsik.solvers import selfcheck
from srsik.solvers.selfcheck import ARM_ALIASES, ARM_PRESETS, resolve_arm, run_selfcheck

#: The paper's arm with a joint convention of its own (signs and zero offsets, rad).
CONVENTION = {
    "joint_signs": (1, -1, 1, -1, 1, -1, 1),
    "joint_offsets": (0.0, 0.1, 0.0, 0.3, 0.0, -0.2, 0.0),
}


def test_every_preset_and_short_name_resolves_to_the_constructor():
    for name in ARM_PRESETS:
        assert resolve_arm(name) == getattr(srsik.SRSArm, name)()
    assert resolve_arm("iiwa14") == srsik.SRSArm.kuka_iiwa14()
    assert set(ARM_ALIASES.values()) == set(ARM_PRESETS) - {"paper"}


@pytest.mark.parametrize(
    ("spec", "base", "tip", "message"),
    [
        ("ur5", None, None, "must be one of"),
        ("robot.urdf", None, "tool0", "give its chain's base and tip"),
        ("robot.xml", "base", None, "give its chain's base and tip"),
    ],
)
def test_a_bad_arm_is_refused_naming_it(spec, base, tip, message):
    with pytest.raises(InvalidParameterError, match=message) as caught:
        resolve_arm(spec, base, tip)
    assert caught.value.args and "arm" in str(caught.value)


def test_the_zero_cases_are_at_model_zero_for_any_joint_convention():
    arm = dataclasses.replace(srsik.SRSArm.paper(), **CONVENTION)
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, 7)
    for joint in (3, 5):
        moved = selfcheck._at_model_zero(arm, q, joint)
        assert arm.to_model(moved)[joint] == pytest.approx(0.0, abs=1e-15)
        assert np.array_equal(np.delete(moved, joint), np.delete(q, joint))
    # S4 = 0 in the arm's own measure (the elbow stretched): r_s is the outer reach.
    stretched = selfcheck._at_model_zero(arm, q, 3)
    reach = np.linalg.norm(arm.wrist_center(stretched) - arm.shoulder)
    assert reach == pytest.approx(arm.outer_reach, abs=1e-12)


def test_samples_stay_inside_the_position_limits():
    arm = srsik.SRSArm.kuka_iiwa14()
    rng = np.random.default_rng(2)
    q = np.array([selfcheck._random_configuration(arm, rng) for _ in range(500)])
    assert np.all(q >= np.asarray(arm.lower_limits)) and np.all(q <= np.asarray(arm.upper_limits))
    assert np.all(np.ptp(q, axis=0) > 0.8 * (np.asarray(arm.upper_limits) - arm.lower_limits))


@pytest.mark.parametrize("arm", ["kuka_iiwa14", "kuka_lwr4", "convention"])
def test_the_checks_pass_and_measure_on_other_arms(arm):
    chosen = (
        dataclasses.replace(srsik.SRSArm.paper(), **CONVENTION)
        if arm == "convention"
        else resolve_arm(arm)
    )
    results = run_selfcheck(samples=30, seed=4, arm=chosen)
    assert all(r.passed for r in results)
    assert all(r.samples >= 20 for r in results)
    assert 0.0 < results[0].worst < 1e-8


def test_a_urdf_chain_is_checked():
    pybullet_data = pytest.importorskip("pybullet_data")
    pytest.importorskip("yourdfpy")
    urdf = f"{pybullet_data.getDataPath()}/kuka_iiwa/model.urdf"
    with pytest.warns(srsik.exceptions.PlaceholderVelocityWarning):
        arm = resolve_arm(urdf, "lbr_iiwa_link_0", "lbr_iiwa_link_7")
    results = run_selfcheck(samples=20, seed=5, arm=arm)
    assert all(r.passed for r in results)


def test_run_selfcheck_refuses_a_non_arm():
    with pytest.raises(InvalidParameterError, match="arm"):
        run_selfcheck(samples=3, arm="iiwa14")  # type: ignore[arg-type]
