"""MJCF import (``srsik.from_mjcf``): MuJoCo Menagerie's iiwa 14 against MuJoCo's own
kinematics and the preset, and the refusals.

The file is Menagerie's ``kuka_iiwa_14/iiwa14.xml`` without its meshes (tests/data/menagerie,
Apache-2.0; see the README there).
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import srsik
from srsik.exceptions import (
    IdealisationWarning,
    InvalidParameterError,
    NotSRSError,
    RobotDescriptionError,
)
from srsik.model.mjcf import qpos_addresses

# MJCF has no velocity limits: the importer says so each time (tested below).
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.PlaceholderVelocityWarning")

mujoco = pytest.importorskip("mujoco")

MENAGERIE = Path(__file__).parents[1] / "data" / "menagerie" / "iiwa14_kinematics.xml"
BASE, SITE = "base", "attachment_site"


def menagerie_text() -> str:
    return MENAGERIE.read_text()


@pytest.fixture(scope="module")
def iiwa() -> srsik.SRSArm:
    return srsik.from_mjcf(MENAGERIE, BASE, SITE)


def random_angles(arm, count, seed):
    return np.random.default_rng(seed).uniform(arm.lower_limits, arm.upper_limits, (count, 7))


def mujoco_site(model, data, addresses, q, site=SITE):
    """MuJoCo's own site pose (base body = world here) and site Jacobian [v; omega]."""
    data.qpos[addresses] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, index)
    pose = np.eye(4)
    pose[:3, :3] = data.site_xmat[index].reshape(3, 3)
    pose[:3, 3] = data.site_xpos[index]
    return pose, np.vstack([jacp, jacr])


def test_the_menagerie_iiwa_agrees_with_mujocos_kinematics(iiwa):
    model = mujoco.MjModel.from_xml_path(str(MENAGERIE))
    data = mujoco.MjData(model)
    addresses = qpos_addresses(model, BASE, SITE)
    assert addresses == list(range(7))
    columns = [
        model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"joint{i}")]
        for i in range(1, 8)
    ]
    for q in random_angles(iiwa, 200, seed=1):
        pose, jacobian = mujoco_site(model, data, addresses, q)
        assert np.abs(iiwa.fk(q)[:3, 3] - pose[:3, 3]).max() < 1e-10
        assert np.abs(iiwa.fk(q)[:3, :3] - pose[:3, :3]).max() < 1e-10
        assert np.abs(iiwa.jacobian(q) - jacobian[:, columns]).max() < 1e-10


def test_the_menagerie_iiwa_is_the_preset(iiwa):
    """Menagerie's attachment site is the preset's flange (0.126 m past the wrist centre): the
    same pose for the same angles, no tip rotation; its ranges are the preset's limits written
    to 5-6 digits."""
    preset = srsik.SRSArm.kuka_iiwa14()
    assert (iiwa.d_bs, iiwa.d_se, iiwa.d_ew, iiwa.d_wf) == pytest.approx((0.36, 0.42, 0.40, 0.126))
    assert iiwa.joint_signs == preset.joint_signs
    for q in random_angles(iiwa, 100, seed=2):
        assert np.abs(preset.fk(q) - iiwa.fk(q)).max() < 1e-12
    assert np.allclose(np.array(iiwa.position_limits), np.array(preset.position_limits), atol=1e-5)
    assert iiwa.velocity_limits is None  # MJCF has none; none are made up
    assert iiwa.name == "iiwa14"


def test_a_model_text_and_a_path_give_the_same_arm(iiwa):
    model = mujoco.MjModel.from_xml_path(str(MENAGERIE))
    assert srsik.from_mjcf(model, BASE, SITE) == iiwa
    assert srsik.from_mjcf(menagerie_text(), BASE, SITE) == iiwa
    assert srsik.from_mjcf(str(MENAGERIE), BASE, SITE) == iiwa


def test_a_body_as_tip_and_the_world_as_base(iiwa):
    """link7's frame is 0.045 m before the site; a base at the world frame is the same here
    (the base body sits at the world origin)."""
    arm = srsik.from_mjcf(MENAGERIE, "world", "link7")
    assert arm.d_wf == pytest.approx(0.081)
    q = random_angles(iiwa, 1, seed=3)[0]
    model = mujoco.MjModel.from_xml_path(str(MENAGERIE))
    data = mujoco.MjData(model)
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    assert np.abs(arm.fk(q)[:3, 3] - data.xpos[8]).max() < 1e-12


def test_velocity_limits_can_be_given():
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits
    assert srsik.from_mjcf(MENAGERIE, BASE, SITE, velocity_limits=rates).velocity_limits == rates
    with pytest.raises(InvalidParameterError, match="velocity_limits"):
        srsik.from_mjcf(MENAGERIE, BASE, SITE, velocity_limits=(1.0,) * 6)


def _edit(old: str, new: str) -> str:
    text = menagerie_text()
    assert text.count(old) == 1, old
    return text.replace(old, new)


def test_the_srs_checks_and_tolerances_are_the_urdf_importers():
    shifted = _edit(
        '<body name="link3" pos="0 0.2045 0"', '<body name="link3" pos="0.0003 0.2045 0"'
    )
    with pytest.raises(NotSRSError, match="shoulder axes 1-3 meet in one point"):
        srsik.from_mjcf(shifted, BASE, SITE)
    with pytest.warns(IdealisationWarning) as record:
        arm = srsik.from_mjcf(shifted, BASE, SITE, length_tolerance=1e-3, angle_tolerance=1e-3)
    (report,) = [w for w in record if w.category is IdealisationWarning]
    assert report.filename == __file__
    # MuJoCo's own kinematics of the shifted model, over other random angles.
    model = mujoco.MjModel.from_xml_string(shifted)
    data = mujoco.MjData(model)
    worst = 0.0
    for q in random_angles(arm, 300, seed=4):
        pose, _ = mujoco_site(model, data, list(range(7)), q)
        worst = max(worst, float(np.linalg.norm(arm.fk(q)[:3, 3] - pose[:3, 3])))
    assert 2e-4 < worst < 1e-3
    assert report.message.position_error == pytest.approx(worst, rel=0.2)


@pytest.mark.parametrize(
    "old, new, error, fragment",
    [
        (
            '<joint name="joint4" class="joint2" />',
            '<joint name="joint4" type="slide" />',
            RobotDescriptionError,
            "'joint4' is a slide joint",
        ),
        (
            '<joint name="joint4" class="joint2" />',
            '<joint name="joint4" type="ball" />',
            RobotDescriptionError,
            "'joint4' is a ball joint",
        ),
        (
            "<contact>",
            '<equality><joint name="couple" joint1="joint6" joint2="joint5"/></equality><contact>',
            RobotDescriptionError,
            "'couple' couples joint",
        ),
        (
            "<contact>",
            '<equality><weld name="tie" body1="link5"/></equality><contact>',
            RobotDescriptionError,
            "'tie' ties a body of the chain",
        ),
        (
            '<body name="link2" pos="0 0 0.2025"',
            '<body name="link2" pos="0 0 nan"',
            RobotDescriptionError,
            "kinematics at qpos = 0 are not finite",
        ),
        ('axis="0 0 1"', 'axis="0 0 0"', RobotDescriptionError, "not a model MuJoCo compiles"),
        ("</worldbody>", "", RobotDescriptionError, "not well-formed XML"),
    ],
)
def test_malformed_models_are_refused(old, new, error, fragment, tmp_path, monkeypatch):
    text = _edit(old, new)
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warnings (a NaN) to MUJOCO_LOG.TXT here
    with pytest.raises(error, match=fragment):
        srsik.from_mjcf(text, BASE, SITE)


@pytest.mark.parametrize(
    "source, base, tip, error, fragment",
    [
        ("/no/such/file.xml", BASE, SITE, RobotDescriptionError, "no such MJCF file"),
        (MENAGERIE.parent / "<mujoco>.xml", BASE, SITE, RobotDescriptionError, "no such MJCF"),
        ("<robot name='x'/>", BASE, SITE, RobotDescriptionError, "root element is <robot>"),
        (3.5, BASE, SITE, RobotDescriptionError, "must be a MJCF file path"),
        (MENAGERIE, "nobody", SITE, InvalidParameterError, "base_body='nobody': not a body"),
        (MENAGERIE, BASE, "nosite", InvalidParameterError, "neither a site"),
        (MENAGERIE, BASE, None, InvalidParameterError, "must be a body or site name"),
        (MENAGERIE, "link7", "link1", InvalidParameterError, "not below the base body 'link7'"),
        (MENAGERIE, BASE, BASE, InvalidParameterError, "holds 0 hinge joints"),
        (MENAGERIE, BASE, "link6", InvalidParameterError, "holds 6 hinge joints"),
    ],
)
def test_bad_sources_and_names_are_refused(source, base, tip, error, fragment):
    with pytest.raises(error, match=fragment):
        srsik.from_mjcf(source, base, tip)


def test_a_joint_without_range_has_no_limits():
    text = re.sub(
        r'<joint name="joint7" class="joint3" />', '<joint name="joint7" />', menagerie_text()
    )
    text = text.replace(
        '<default class="joint3">\n        <joint range="-3.05433 3.05433" />',
        '<default class="joint3">',
    )
    arm = srsik.from_mjcf(text, BASE, SITE)
    assert arm.position_limits[6] == (-math.inf, math.inf)
    assert arm.position_limits[0] == pytest.approx((-2.96706, 2.96706))


@pytest.mark.filterwarnings("error::srsik.exceptions.PlaceholderVelocityWarning")
def test_an_arm_without_velocity_limits_is_announced():
    with pytest.warns(srsik.exceptions.PlaceholderVelocityWarning, match="MJCF carries no"):
        arm = srsik.from_mjcf(MENAGERIE, BASE, SITE)
    assert arm.velocity_limits is None
    rates = srsik.SRSArm.kuka_iiwa14().velocity_limits
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # given: nothing to say
        assert (
            srsik.from_mjcf(MENAGERIE, BASE, SITE, velocity_limits=rates).velocity_limits == rates
        )
