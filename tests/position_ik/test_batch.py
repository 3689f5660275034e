"""ik_batch: row by row the same as ik (also the refusals, as status codes), FK-checked."""

from __future__ import annotations

import numpy as np
import pytest

import srsik
from conftest import MAPPED, random_configurations
from srsik.exceptions import InvalidInputError, UnreachableError
from srsik.position_ik import BRANCHES, arm_angle, branch, ik
from srsik.position_ik.batch import STATUS, ik_batch

TOOL = np.array([[1.0, 0, 0, 0.02], [0, 0, -1, 0.01], [0, 1, 0, 0.1], [0, 0, 0, 1]])
ARMS = {
    "paper": srsik.SRSArm.paper(),
    "iiwa14_tool": srsik.SRSArm.kuka_iiwa14().with_tool(TOOL),
    "mapped_tool": MAPPED.with_tool(TOOL),
}


@pytest.mark.parametrize("name", list(ARMS))
def test_rows_equal_ik(name):
    arm = ARMS[name]
    q = random_configurations(300, seed=41)
    poses = arm.fk_batch(q)
    psi = np.array([arm_angle(arm, row) for row in q])
    for signs in BRANCHES:
        result = ik_batch(arm, poses, psi, signs)
        assert result.ok.all()
        expected = np.array([ik(arm, pose, a, signs) for pose, a in zip(poses, psi, strict=True)])
        assert np.max(np.abs(result.q - expected)) <= 1e-11
        assert np.max(np.abs(arm.fk_batch(result.q) - poses)) <= 1e-10
    own = [branch(arm, row) for row in q]
    for k in range(0, 300, 50):  # the configuration's own branch gives it back (mod 2 pi)
        back = ik_batch(arm, poses[k : k + 1], psi[k], own[k]).q[0]
        assert np.max(np.abs(np.angle(np.exp(1j * (back - q[k]))))) <= 1e-9


def test_unreachable_rows_carry_the_reason_of_ik():
    arm = srsik.SRSArm.paper()
    rows = []
    for xyz in ([0.9, 0.0, 0.4], [0.01, 0.02, 0.0], [0.95, 0.0, 0.0], [0.0, 0.0, 0.6], [0, 0, 0]):
        pose = np.eye(4)
        pose[:3, 3] = np.array(xyz) + [0.0, 0.0, arm.d_wf]
        rows.append(pose)
    singular_q = np.array([0.4, 0.0, 0.3, 1.1, -0.2, 0.7, 0.0])
    rows += [arm.fk(singular_q), arm.fk(random_configurations(1, seed=42)[0])]
    psi = np.array([0.3] * 5 + [arm_angle(arm, singular_q), 0.3])
    result = ik_batch(arm, np.array(rows), psi, (1, 1, 1))
    for k, reason in enumerate(result.reasons()):
        try:
            ik(arm, rows[k], psi[k], (1, 1, 1))
            expected = "ok"
        except UnreachableError as error:
            expected = error.reason
        assert reason == expected
        assert np.isnan(result.q[k]).all() == (reason != "ok")
    assert set(result.reasons()) == set(STATUS) - {"wrist_singular"}


def test_one_arm_angle_for_all_rows_and_bad_inputs():
    arm = srsik.SRSArm.paper()
    poses = arm.fk_batch(random_configurations(5, seed=43))
    assert np.array_equal(
        ik_batch(arm, poses, 0.7, (1, -1, 1)).q, ik_batch(arm, poses, [0.7] * 5, (1, -1, 1)).q
    )
    bad = poses.copy()
    bad[3, 0, 0] = 2.0
    cases = [
        ((poses[0], 0.0, (1, 1, 1)), "poses"),
        ((bad, 0.0, (1, 1, 1)), "poses[3]"),
        ((np.where(np.arange(4) == 2, np.nan, 1.0)[None, None] * poses, 0.0, (1, 1, 1)), "poses"),
        ((poses, [0.0, 1.0], (1, 1, 1)), "arm_angles"),
        ((poses, np.nan, (1, 1, 1)), "arm_angles"),
        ((poses, 0.0, (1, 0, 1)), "branch"),
    ]
    for arguments, name in cases:
        with pytest.raises(InvalidInputError) as info:
            ik_batch(arm, *arguments)
        assert info.value.argument.startswith(name)
