"""Singularity measures and the classification of a configuration.

* elbow (eq. 16): S4 = sin q4 and r_s; the wrist centre is on the outer workspace boundary at
  S4 = 0, q4 = 0 (r_s = d3 + d5) and on the inner one at q4 = pi (r_s = |d3 - d5|);
* wrist (section II.B): S6 = sin q6, the wrist axes 5 and 7 align at S6 = 0;
* internal shoulder condition (section II.A): S2 = 0 and C3 = 0, where J_v loses rank;
* the sets the paper does not name (``docs/derivation.md`` section 9): n_sm = 0 at the north
  pole S2 = S4 = 0, and J-bar_omega loses rank at S6 = 0 together with S2 = 0, C5 = 0 or S4 = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike

from srsik._validation import as_vector, check_real
from srsik.method.scaling import check_region_order, region_threshold
from srsik.model.arm import SRSArm, check_arm, triangle_legs
from srsik.model.state import ArmState, self_motion_terms


class SingularityKind(str, Enum):
    """Kinds of configuration, from the least to the most severe."""

    REGULAR = "regular"
    ELBOW_REGION = "elbow_region"  # |S4| <= eps: the SC scaling acts
    WRIST = "wrist"  # S6 ~ 0: handled exactly by the self-motion column (eq. 21)
    INTERNAL = "internal"  # S2 ~ 0 and C3 ~ 0: J_v loses rank
    DOUBLE = "double"  # the sets of derivation section 9: no exact bounded solution


@dataclass(frozen=True)
class SingularityMeasures:
    """Distances of one configuration to the singular sets (dimensionless unless stated).

    Attributes:
        s4: Elbow index S4 = sin q4 (eq. 16).
        r_s: Shoulder-wrist distance, metres (the paper's alternative elbow index).
        boundary_distance: d3 + d5 - r_s, metres: distance to the outer workspace boundary.
        inner_boundary_distance: r_s - |d3 - d5|, metres: distance to the inner boundary.
        s2, c3: Internal shoulder condition, singular at S2 = C3 = 0.
        shoulder_index: |n_sm| / r_s, zero at the north pole and the internal singularity.
        s6: Wrist index S6 = sin q6 (None for a positioning-only configuration).
        c5: cos q5 (J-bar_omega loses rank at S6 = C5 = 0); None for positioning only.
    """

    s4: float
    r_s: float
    boundary_distance: float
    inner_boundary_distance: float
    s2: float
    c3: float
    shoulder_index: float
    s6: float | None
    c5: float | None

    @classmethod
    def from_state(cls, state: ArmState) -> SingularityMeasures:
        """Measures of an already evaluated :class:`~srsik.model.state.ArmState`."""
        return cls._build(state.arm, state.sin, state.cos, state.r_s, state.self_motion_norm)

    @classmethod
    def _build(
        cls, arm: SRSArm, sin: np.ndarray, cos: np.ndarray, r_s: float, self_motion_norm: float
    ) -> SingularityMeasures:
        full = sin.shape[0] == 7
        return cls(
            s4=float(sin[3]),
            r_s=r_s,
            boundary_distance=arm.outer_reach - r_s,
            inner_boundary_distance=r_s - arm.inner_reach,
            s2=float(sin[1]),
            c3=float(cos[2]),
            # 0 where the wrist centre is at the shoulder (n_sm vanishes with r_s there).
            shoulder_index=self_motion_norm / r_s if r_s > 0.0 else 0.0,
            s6=float(sin[5]) if full else None,
            c5=float(cos[4]) if full else None,
        )


def singularity_measures(arm: SRSArm, q: ArrayLike) -> SingularityMeasures:
    """All singularity measures of ``arm`` at robot angles ``q`` ((7,) or (4,), radians).

    They are those of the model angles (S4 = sin of the model q4, and so on). Unlike
    :func:`~srsik.model.state.arm_state` this never refuses a configuration (also defined with the
    wrist centre at the shoulder), so the baselines can report it anywhere.
    """
    check_arm(arm)
    q = arm.to_model(as_vector(q, "q", (7, 4)))
    sin, cos = np.sin(q), np.cos(q)
    radial, lateral = triangle_legs(arm, float(q[3]))
    gram = self_motion_terms(arm, sin, cos, radial)[2]
    return SingularityMeasures._build(arm, sin, cos, math.hypot(radial, lateral), math.sqrt(gram))


def elbow_singularity_index(arm: SRSArm, q: ArrayLike) -> tuple[float, float, float]:
    """(S4, r_s in m, distance to the outer boundary d3 + d5 - r_s in m)."""
    m = singularity_measures(arm, q)
    return m.s4, m.r_s, m.boundary_distance


def wrist_singularity_index(arm: SRSArm, q: ArrayLike) -> float:
    """S6 = sin of the model q6 for a 7-joint q (zero when wrist axes 5 and 7 align)."""
    s6 = singularity_measures(arm, as_vector(q, "q", (7,))).s6
    assert s6 is not None
    return s6


def internal_singularity_index(arm: SRSArm, q: ArrayLike) -> tuple[float, float]:
    """(S2, C3) of the model angles: the internal singularity is S2 = 0 and C3 = 0."""
    measures = singularity_measures(arm, q)
    return measures.s2, measures.c3


@dataclass(frozen=True)
class SingularityReport:
    """Result of :func:`classify`.

    Attributes:
        kind: The most severe kind that applies.
        kinds: Every kind that applies (e.g. elbow region and wrist together).
        measures: The distances, see :class:`SingularityMeasures`.
        region_threshold: eps of the elbow region used (eq. 18, corrected).
    """

    kind: SingularityKind
    kinds: frozenset[SingularityKind]
    measures: SingularityMeasures
    region_threshold: float


def classify(
    arm: SRSArm, q: ArrayLike, *, n: int = 2, tolerance: float = 1e-3
) -> SingularityReport:
    """Classify a configuration: regular, elbow region, wrist, internal or double.

    The geometric test uses the raw indices S2, C3, S4, S6, C5 against ``tolerance``; it is not
    the solver's test (``Solution.regularized`` says whether a bounded inverse acted, based on
    the normalised measures of :class:`~srsik.Regularization`).

    Args:
        n: order of the SC region (eq. 17); the elbow region is |S4| <= sin(pi / 2^(n+1)).
        tolerance: how close to zero S2, C3, S4, S6, C5 must be to count as "at" a set, in
            (0, 1].
    """
    check_region_order(n)
    tolerance = check_real(tolerance, "tolerance", minimum=0.0, maximum=1.0)
    measures = singularity_measures(arm, q)
    eps = region_threshold(n)
    near = lambda value: value is not None and abs(value) <= tolerance  # noqa: E731
    kinds = set()
    if abs(measures.s4) <= eps:
        kinds.add(SingularityKind.ELBOW_REGION)
    if near(measures.s6):
        kinds.add(SingularityKind.WRIST)
    if near(measures.s2) and near(measures.c3):
        kinds.add(SingularityKind.INTERNAL)
    north_pole = near(measures.s2) and near(measures.s4)
    wrist_rank_loss = near(measures.s6) and (
        near(measures.s2) or near(measures.c5) or near(measures.s4)
    )
    if north_pole or wrist_rank_loss:
        kinds.add(SingularityKind.DOUBLE)
    order = list(SingularityKind)
    kind = max(kinds, key=order.index) if kinds else SingularityKind.REGULAR
    return SingularityReport(
        kind=kind,
        kinds=frozenset(kinds) or frozenset({SingularityKind.REGULAR}),
        measures=measures,
        region_threshold=eps,
    )
