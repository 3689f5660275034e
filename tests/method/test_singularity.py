"""Singularity measures and classification."""

from __future__ import annotations

import math

import numpy as np
import pytest

import srsik
from srsik import SingularityKind as Kind


@pytest.fixture
def arm():
    return srsik.SRSArm.paper()


def test_measures_against_geometry(arm):
    q = np.array([0.3, 0.8, -0.4, 0.6, 0.2, 0.9, 0.1])
    m = srsik.singularity_measures(arm, q)
    r_s = np.linalg.norm(arm.wrist_center(q) - arm.shoulder)
    assert m.r_s == pytest.approx(r_s)
    assert m.boundary_distance == pytest.approx(0.95 - r_s)
    assert m.inner_boundary_distance == pytest.approx(r_s - 0.05)
    assert (m.s4, m.s6, m.s2, m.c3, m.c5) == pytest.approx(
        (math.sin(0.6), math.sin(0.9), math.sin(0.8), math.cos(-0.4), math.cos(0.2))
    )
    assert srsik.elbow_singularity_index(arm, q) == pytest.approx(
        (m.s4, m.r_s, m.boundary_distance)
    )
    assert srsik.wrist_singularity_index(arm, q) == pytest.approx(m.s6)
    assert srsik.internal_singularity_index(arm, q) == pytest.approx((m.s2, m.c3))


def test_boundary_distance_is_zero_at_full_extension(arm):
    m = srsik.singularity_measures(arm, [0.3, 0.8, -0.4, 0.0, 0.2, 0.9, 0.1])
    assert m.boundary_distance == pytest.approx(0.0, abs=1e-15)
    assert m.s4 == 0.0


@pytest.mark.parametrize(
    "q, kind, kinds",
    [
        ([0.3, 0.8, -0.4, 1.2, 0.2, 0.9, 0.1], Kind.REGULAR, {Kind.REGULAR}),
        ([0.3, 0.8, -0.4, 0.2, 0.2, 0.9, 0.1], Kind.ELBOW_REGION, {Kind.ELBOW_REGION}),
        ([0.3, 0.8, -0.4, 1.2, 0.2, 0.0, 0.1], Kind.WRIST, {Kind.WRIST}),
        ([0.3, 0.8, -0.4, 0.2, 0.2, 0.0, 0.1], Kind.WRIST, {Kind.WRIST, Kind.ELBOW_REGION}),
        ([0.3, 0.0, math.pi / 2, 1.2, 0.2, 0.9, 0.1], Kind.INTERNAL, {Kind.INTERNAL}),
        ([0.3, 0.0, 0.4, 0.0, 0.2, 0.9, 0.1], Kind.DOUBLE, {Kind.DOUBLE, Kind.ELBOW_REGION}),
        (
            [0.3, 0.8, -0.4, 1.2, math.pi / 2, 0.0, 0.1],
            Kind.DOUBLE,
            {Kind.DOUBLE, Kind.WRIST},
        ),
    ],
)
def test_classify(arm, q, kind, kinds):
    report = srsik.classify(arm, q)
    assert report.kind == kind
    assert report.kinds == kinds
    assert report.region_threshold == pytest.approx(math.sin(math.pi / 8))


def test_classify_region_depends_on_n(arm):
    q = [0.3, 0.8, -0.4, 0.3, 0.2, 0.9, 0.1]
    assert srsik.classify(arm, q, n=2).kind == Kind.ELBOW_REGION
    assert srsik.classify(arm, q, n=4).kind == Kind.REGULAR


def test_classify_positioning_only(arm):
    report = srsik.classify(arm, [0.3, 0.8, -0.4, 1.2])
    assert report.kind == Kind.REGULAR and report.measures.s6 is None
