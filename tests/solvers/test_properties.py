"""Property tests (hypothesis) of the solver contracts over random configurations.

The configurations include |S4| from 1e-12 to 0.5 near both S4 = 0 points (q4 ~ 0 and
q4 ~ +-pi), S4 = 0 and S6 = 0 exactly, angles beyond (-pi, pi], every region order n = 1..5 and
both elbow branches. Two joint-rate bounds are checked:

* everywhere, an envelope: over 1e5 seeded random samples per geometry of a similar distribution
  the largest |qdot| / |twist| was 7.1e3 (paper arm) and 1.1e4 (offset arm), next to the internal
  shoulder singularity where the exact solution itself is large (docs/derivation.md section 9);
* away from the other singular sets (|n_sm| / r_s >= 0.2 and sigma_min(J-bar_omega) >= 0.2), a
  tight bound: the largest ratio over 3.8e4 samples per geometry with |S4| down to 1e-12 was 60
  for n = 2. At S4 = 0 the elbow rate is (b_z / S4) r_s |p_z| / (d3 d5) with b_z / S4 = 2^n, so
  the bound scales as 2^n: 40 * 2^n.

A leaking 1/S4 pole would exceed both by orders of magnitude at |S4| = 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import srsik
from conftest import GEOMETRIES
from srsik.exceptions import UnsupportedConfigurationError

# These tests solve at random configurations on a fixed elbow branch, on purpose.
pytestmark = pytest.mark.filterwarnings("ignore::srsik.exceptions.ReversalWarning")

RATE_ENVELOPE = 5e4
CONTRACT_TOLERANCE = 1e-9

angle = st.floats(-math.pi, math.pi, allow_nan=False)
small_s4 = st.one_of(
    st.just(0.0),
    st.builds(
        lambda sign, exponent: sign * 10.0**exponent,
        st.sampled_from([-1.0, 1.0]),
        st.floats(-12.0, math.log10(0.5)),
    ),
)


@st.composite
def configurations(draw):
    q = np.array(draw(st.lists(angle, min_size=7, max_size=7)))
    if draw(st.booleans()):
        # Near the stretched (q4 ~ 0) or the folded (q4 ~ pi) arm, possibly a few turns away.
        near = math.asin(draw(small_s4))
        q[3] = near + draw(st.sampled_from([0.0, math.pi, -math.pi, 4 * math.pi, -6 * math.pi]))
    if draw(st.booleans()):
        q[5] = 0.0
    return q


twists = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=6, max_size=6).map(np.array)
velocities = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=3, max_size=3).map(np.array)
geometries = st.sampled_from(sorted(GEOMETRIES))
SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def solve_or_refuse(solver, q, command, **options):
    try:
        return solver.solve(q, command, **options)
    except UnsupportedConfigurationError:
        # Only the documented degenerate sets may be refused.
        state = srsik.arm_state(solver.arm, q)
        assert state.self_motion_norm <= 1e-9 * state.r_s
        return None


def norm(x: np.ndarray) -> float:
    """Euclidean norm without underflow (numpy's squares vanish below ~1e-154)."""
    return math.hypot(*np.ravel(x))


def relative(residual: np.ndarray, reference: np.ndarray) -> float:
    return norm(residual) / max(norm(reference), 1e-300)


@SETTINGS
@given(
    q=configurations(),
    twist=twists,
    geometry=geometries,
    n=st.integers(1, 5),
    elbow_sign=st.sampled_from([1, -1]),
)
def test_full_solver_contract(q, twist, geometry, n, elbow_sign):
    arm = GEOMETRIES[geometry]
    solution = solve_or_refuse(srsik.SingularityConsistentSolver(arm, n, elbow_sign), q, twist)
    if solution is None:
        return
    twist_norm = norm(twist)
    assert np.all(np.isfinite(solution.qdot))
    assert abs(solution.scale) <= 1.0
    assert norm(solution.qdot) <= RATE_ENVELOPE * max(twist_norm, 1e-300)
    if solution.measures.shoulder_index >= 0.2 and solution.wrist_sigma_min >= 0.2:
        assert norm(solution.qdot) <= 40.0 * 2**n * twist_norm
    jac = arm.jacobian(q)
    if solution.exact:
        residual = jac @ solution.qdot - solution.scale * twist
        assert relative(residual, twist) <= CONTRACT_TOLERANCE
    if not {"shoulder", "planar"} & set(solution.regularized):
        # The positioning part stays exact when only the wrist filter acts: the wrist centre
        # moves with scale times the wrist velocity of the command.
        state = srsik.arm_state(arm, q)
        lever = state.flange_position - state.wrist_center
        wrist_command = twist[:3] - np.cross(twist[3:], lever)
        wrist_achieved = arm.position_jacobian(q) @ solution.qdot[:4]
        assert relative(wrist_achieved - solution.scale * wrist_command, twist) <= 1e-9
    if not srsik.method.scaling.in_singular_region(q[3], n):
        assert solution.scale == elbow_sign * math.copysign(1.0, math.sin(q[3]))


@SETTINGS
@given(q=configurations(), n=st.integers(1, 5))
def test_scale_is_continuous_in_q4_for_any_order(q, n):
    """b(q4) from eq. (17) with the corrected eps: no jump anywhere, for n = 1..5."""
    solver = srsik.SingularityConsistentSolver(srsik.SRSArm.paper(), n=n)
    b1, _ = solver.scale(float(q[3]))
    b2, _ = solver.scale(float(q[3]) + 1e-9)
    assert abs(b1 - b2) <= 2.0**n * 2e-9


@SETTINGS
@given(
    q=configurations(),
    velocity=velocities,
    geometry=geometries,
    elbow_sign=st.sampled_from([1, -1]),
)
def test_positioning_solver_contract(q, velocity, geometry, elbow_sign):
    arm = GEOMETRIES[geometry]
    solver = srsik.PositioningSolver(arm, elbow_sign=elbow_sign)
    solution = solve_or_refuse(solver, q[:4], velocity)
    if solution is None:
        return
    assert np.all(np.isfinite(solution.qdot))
    assert norm(solution.qdot) <= RATE_ENVELOPE * max(norm(velocity), 1e-300)
    if solution.exact:
        residual = arm.position_jacobian(q) @ solution.qdot - solution.scale * velocity
        assert relative(residual, velocity) <= CONTRACT_TOLERANCE


@SETTINGS
@given(q=configurations(), velocity=velocities, ratio=st.floats(-1.0, 1.0), geometry=geometries)
def test_path_factor_contract(q, velocity, ratio, geometry):
    """b = 1; the wrist follows the tangential command plus S4 * ratio along e_z."""
    arm = GEOMETRIES[geometry]
    solver = srsik.PositioningSolver(arm, rule="path_factor")
    solution = solve_or_refuse(solver, q[:4], velocity, radial_velocity_over_s4=ratio)
    if solution is None:
        return
    assert solution.scale == 1.0 and np.all(np.isfinite(solution.qdot))
    state = srsik.arm_state(arm, q[:4])
    e_z = state.singular_direction
    expected = velocity - (velocity @ e_z) * e_z + math.sin(q[3]) * ratio * e_z
    assert np.allclose(solution.command, expected, rtol=0.0, atol=1e-14)
    if solution.exact:
        residual = arm.position_jacobian(q) @ solution.qdot - expected
        assert relative(residual, np.r_[velocity, ratio]) <= CONTRACT_TOLERANCE
